// VIEW: (azimuth, elevation) float32 degrees per view (its size was checked against the header).
// VSET (optional): the views' layout when it is octahedral, u32 layout + u32 side.
#include "PackSections.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/StringCat.h"
#include "eigenpack/player/ViewBlend.h"

#include <cmath>

namespace eigenpack::pack_sections {

void decodeViewSection(std::span<const std::byte> bytes, const PackLayout& layout,
                       const PackSections& sections, PackModel& model, const std::string& sourceName) {
    const PackHeader& h = layout.header;
    const PackSectionEntry& view = *sections.view;
    const std::byte* viewBytes = bytes.data() + view.offset;
    model.viewAzEl.resize(h.viewCount);
    for (uint32_t v = 0; v < h.viewCount; ++v)
        model.viewAzEl[v] = {loadLeF32(viewBytes + 8 * uint64_t(v)),
                             loadLeF32(viewBytes + 8 * uint64_t(v) + 4)};
    for (uint32_t v = 0; v < h.viewCount; ++v)
        if (!std::isfinite(model.viewAzEl[v][0]) || !std::isfinite(model.viewAzEl[v][1]))
            fail(sourceName, cat("section VIEW: view ", v, ": direction (", model.viewAzEl[v][0], ", ",
                                 model.viewAzEl[v][1], ") is not finite"));

    // VSET is optional (older readers skip it); readPackLayout has checked its place and CRC.
    const PackSectionEntry* set = layout.find(kSectionViewSet);
    if (!set) return;
    if (set->size != kPackViewSetSize)
        fail(sourceName, cat("section VSET: ", set->size, " bytes, expected ", kPackViewSetSize));
    const uint32_t kind = loadLe32(bytes.data() + set->offset);
    const uint32_t side = loadLe32(bytes.data() + set->offset + 4);
    if (kind != uint32_t(ViewLayout::Octahedral) && kind != uint32_t(ViewLayout::HemiOctahedral))
        fail(sourceName,
             cat("section VSET: unknown view layout ", kind, " (1 octahedral, 2 hemi-octahedral)"));
    model.viewLayout = ViewLayout(kind);
    model.viewLayoutSide = side;
    // validatePackModel (checkViewLayout) checks the side and the directions against the layout.
}

void checkViewLayout(const PackModel& model, const std::string& sourceName) {
    if (model.viewLayout == ViewLayout::AzimuthElevation) {
        if (model.viewLayoutSide != 0)
            fail(sourceName,
                 cat("section VSET: side ", model.viewLayoutSide, " without an octahedral layout"));
        return;
    }
    const char* name = model.viewLayout == ViewLayout::Octahedral       ? "octahedral"
                       : model.viewLayout == ViewLayout::HemiOctahedral ? "hemi-octahedral"
                                                                        : nullptr;
    if (!name) fail(sourceName, cat("section VSET: unknown view layout ", uint32_t(model.viewLayout)));
    const uint32_t side = model.viewLayoutSide;
    if (side < uint32_t(minOctahedralSide(model.viewLayout)) || side > uint32_t(kMaxOctahedralSide))
        fail(sourceName, cat("section VSET: ", name, " side ", side, " outside [",
                             minOctahedralSide(model.viewLayout), ", ", kMaxOctahedralSide, "]"));
    if (uint64_t(side) * side != model.viewAzEl.size())
        fail(sourceName, cat("section VSET: a ", name, " ", side, " x ", side, " grid has ",
                             uint64_t(side) * side, " views, the pack ", model.viewAzEl.size()));
    const int64_t off = firstViewOffOctahedralGrid(model.viewAzEl, model.viewLayout, int(side));
    if (off >= 0)
        fail(sourceName,
             cat("section VIEW: view ", off, ": direction (", model.viewAzEl[size_t(off)][0], ", ",
                 model.viewAzEl[size_t(off)][1], ") is not the ", name, " grid's (section VSET)"));
}

} // namespace eigenpack::pack_sections
