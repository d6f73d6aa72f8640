// VIEW: (azimuth, elevation) float32 degrees per view (its size was checked against the header).
#include "PackSections.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/StringCat.h"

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
}

} // namespace eigenpack::pack_sections
