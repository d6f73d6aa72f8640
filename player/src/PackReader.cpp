// Pack reader (formats v1, v2 and v3, docs/pack-format.md). Standard library only: this file and the
// PackSection*.cpp decoders it calls (PackSections.h says in which order) are vendorable.
//
// Order of checks: the cheapest and most telling first (size, magic, version), then integrity
// (header CRC, file size, table CRC, section placement, padding, section CRCs), then structure
// (section sizes against header counts, block records against sections), then the model's own
// consistency (validatePackModel). Anything that passes the CRCs but is inconsistent was written
// by a buggy or hostile writer; those checks use 64-bit arithmetic on values whose ranges were
// checked first, or explicit overflow tests where the operands are unbounded.
#include "eigenpack/player/PackReader.h"

#include "PackSections.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <limits>
#include <type_traits>

namespace eigenpack {

namespace {

using pack_sections::fail;
using pack_sections::kindName;
using pack_sections::rangeInside;

std::string sectionLabel(uint32_t id) {
    return cat("section ", packFourCcName(id));
}

bool allZero(std::span<const std::byte> bytes) {
    return std::all_of(bytes.begin(), bytes.end(), [](std::byte b) { return b == std::byte{0}; });
}

} // namespace

const PackSectionEntry* PackLayout::find(uint32_t id) const {
    for (const PackSectionEntry& e : sections)
        if (e.id == id) return &e;
    return nullptr;
}

PackLayout readPackLayout(std::span<const std::byte> bytes, const std::string& sourceName) {
    const uint64_t n = bytes.size();
    if (n < kPackHeaderSize)
        fail(sourceName,
             cat("truncated: ", n, " bytes, but a pack header alone is ", kPackHeaderSize, " bytes"));
    for (size_t i = 0; i < kPackMagic.size(); ++i)
        if (bytes[i] != std::byte(kPackMagic[i]))
            fail(sourceName, "header: wrong magic (not an Eigenpack pack; expected \"EPCK\")");

    PackLayout layout;
    PackHeader& h = layout.header;
    h = decodePackHeader(bytes.data());
    if (std::find(kPackSupportedVersions.begin(), kPackSupportedVersions.end(), h.version) ==
        kPackSupportedVersions.end()) {
        std::string supported;
        for (uint32_t v : kPackSupportedVersions)
            supported.append(supported.empty() ? "" : ", ").append(std::to_string(v));
        fail(sourceName, cat("header: unsupported format version ", h.version,
                             " (this reader supports version ", supported, ")"));
    }
    if (crc32(bytes.first(kPackHeaderCrcOffset)) != h.headerCrc)
        fail(sourceName, "header: checksum mismatch");
    if (h.fileSize > n)
        fail(sourceName, cat("truncated: the header says the pack is ", h.fileSize, " bytes, but only ", n,
                             " bytes are there"));
    if (h.fileSize < n)
        fail(sourceName, cat("size mismatch: the header says the pack is ", h.fileSize,
                             " bytes, but there are ", n, " (trailing data)"));

    // The table: sectionCount is at most 2^32 - 1, so tableEnd cannot overflow.
    const uint64_t tableEnd = kPackHeaderSize + uint64_t(h.sectionCount) * kPackSectionEntrySize;
    if (tableEnd > n)
        fail(sourceName,
             cat("section table: ", h.sectionCount, " entries do not fit in the ", n, "-byte pack"));
    const auto table = bytes.subspan(kPackHeaderSize, size_t(tableEnd - kPackHeaderSize));
    if (crc32(table) != h.tableCrc) fail(sourceName, "section table: checksum mismatch");

    std::string previous = "section table";
    uint64_t previousEnd = tableEnd;
    layout.sections.reserve(h.sectionCount);
    for (uint32_t i = 0; i < h.sectionCount; ++i) {
        const PackSectionEntry e = decodePackSectionEntry(table.data() + uint64_t(i) * kPackSectionEntrySize);
        const std::string label = sectionLabel(e.id);
        if (e.reserved0 != 0 || e.reserved1 != 0)
            fail(sourceName, cat("section table: entry ", i, " (", label, "): reserved field is not zero"));
        if (e.offset % kPackAlignment != 0)
            fail(sourceName, cat(label, ": offset ", e.offset, " is not ", kPackAlignment, "-byte aligned"));
        if (e.offset < previousEnd)
            fail(sourceName, cat(label, ": offset ", e.offset, " overlaps ", previous, " (which ends at ",
                                 previousEnd, "); sections must not overlap and come in ascending order"));
        if (!rangeInside(e.offset, e.size, n))
            fail(sourceName, cat(label, ": ", e.size, " bytes at offset ", e.offset,
                                 " run past the end of the ", n, "-byte pack"));
        if (!allZero(bytes.subspan(size_t(previousEnd), size_t(e.offset - previousEnd))))
            fail(sourceName, cat(previous, ": padding is not zero"));
        if (crc32(bytes.subspan(size_t(e.offset), size_t(e.size))) != e.crc)
            fail(sourceName, cat(label, ": checksum mismatch"));
        layout.sections.push_back(e);
        previous = label;
        previousEnd = e.offset + e.size;
    }
    if (n - previousEnd >= kPackAlignment)
        fail(sourceName, cat("size mismatch: ", n - previousEnd, " bytes after the end of ", previous,
                             " (only padding to ", kPackAlignment, " bytes may follow)"));
    if (!allZero(bytes.subspan(size_t(previousEnd))))
        fail(sourceName, cat(previous, ": padding is not zero"));

    std::vector<uint32_t> ids;
    ids.reserve(layout.sections.size());
    for (const PackSectionEntry& e : layout.sections)
        ids.push_back(e.id);
    std::sort(ids.begin(), ids.end());
    const auto dup = std::adjacent_find(ids.begin(), ids.end());
    if (dup != ids.end()) fail(sourceName, cat(sectionLabel(*dup), ": appears more than once"));
    // Which six sections are required depends on how the scores are stored (checked in full by
    // parsePack; an unknown score storage asks for the float sections here).
    const bool quantized = h.scoreStorage == kScoreStorageQuantizedRans;
    const bool codedMeans = layout.find(kSectionQuantizedMean) != nullptr;
    if (codedMeans && layout.find(kSectionMean))
        fail(sourceName, "section table: both MEAN and QMEA (one of them holds the means)");
    const bool compactBlocks = layout.find(kSectionCompactBlock) != nullptr;
    if (compactBlocks && layout.find(kSectionBlock))
        fail(sourceName, "section table: both BLCK and CBLK (one of them holds the block records)");
    for (uint32_t id : quantized ? kPackSectionsQuantized : kPackSections)
        if (!layout.find(id) && !(id == kSectionMean && codedMeans) &&
            !(id == kSectionBlock && compactBlocks))
            fail(sourceName, cat("missing ", sectionLabel(id)));
    return layout;
}

PackModel parsePack(std::span<const std::byte> bytes, const std::string& sourceName) {
    using namespace pack_sections;
    const PackLayout layout = readPackLayout(bytes, sourceName);
    const PackEncoding encoding = checkPackHeader(layout, sourceName);
    const PackSections sections = checkSectionSizes(layout, encoding, sourceName);

    const PackHeader& h = layout.header;
    PackModel model;
    model.imageWidth = int(h.imageWidth);
    model.imageHeight = int(h.imageHeight);
    model.cellSize = int(h.cellSize);
    model.channelMode = ChannelMode(h.channelMode);
    model.storage = encoding.storage;
    model.scoresPerView = h.scoresPerView;
    model.quantizedBasis = encoding.int8Basis;
    model.transformedBasis = encoding.transformBasis;
    model.transformChannelDifferences = encoding.transformChannels;

    decodeViewSection(bytes, layout, sections, model, sourceName);
    const BlockCursors cursors = decodeBlockSection(bytes, layout, encoding, sections, model, sourceName);
    finishValueSections(bytes, encoding, sections, cursors, model, sourceName);
    decodeScoreSection(bytes, layout, encoding, sections, model, sourceName);
    validatePackModel(model, sourceName);
    return model;
}

std::vector<std::byte> readPackBytes(const std::filesystem::path& path, uint64_t maxStreamBytes) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (fs::is_directory(status)) throw Error(path, "is a directory, not a pack file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path, "cannot open pack file");
    std::vector<std::byte> bytes;
    auto reserve = [&](uint64_t size) {
        try {
            bytes.resize(size_t(size));
        } catch (const std::exception&) { // bad_alloc, length_error
            throw Error(path, cat("out of memory reading the pack file: ", size, " bytes asked for"));
        }
    };
    if (fs::is_regular_file(status)) {
        const uint64_t size = fs::file_size(path, ec);
        if (ec) throw Error(path, "cannot determine the pack file's size: " + ec.message());
        reserve(size);
        if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
            throw Error(path, "reading the pack file failed");
        return bytes;
    }
    // A pipe or device (/dev/stdin): no size to trust; the buffer grows as data arrives, up to
    // maxStreamBytes (one byte more tells a longer stream).
    size_t used = 0;
    auto capped = [&] {
        return Error(path,
                     cat("read from a pipe or device: more than ", maxStreamBytes,
                         " bytes, the stream cap (docs/pack-format.md); read larger packs from a file"));
    };
    while (in) {
        if (used == bytes.size()) {
            if (used > maxStreamBytes) throw capped();
            reserve(std::min<uint64_t>(maxStreamBytes + 1,
                                       std::max<uint64_t>(uint64_t(1) << 16, uint64_t(bytes.size()) * 2)));
        }
        in.read(reinterpret_cast<char*>(bytes.data() + used), std::streamsize(bytes.size() - used));
        used += size_t(in.gcount());
    }
    if (in.bad()) throw Error(path, "reading the pack file failed");
    if (used > maxStreamBytes) throw capped();
    bytes.resize(used);
    return bytes;
}

PackModel readPack(const std::filesystem::path& path) {
    return parsePack(readPackBytes(path), path.string());
}

void validatePackModel(const PackModel& model, const std::string& sourceName) {
    const int64_t w = model.imageWidth, h = model.imageHeight, cs = model.cellSize;
    if (w < 1 || w > kPackMaxImageSide || h < 1 || h > kPackMaxImageSide)
        fail(sourceName, cat("header: image size ", w, "x", h, " outside [1, ", kPackMaxImageSide, "]"));
    if (cs < 1 || cs > kPackMaxCellSize)
        fail(sourceName, cat("header: cell size ", cs, " outside [1, ", kPackMaxCellSize, "]"));
    if (uint8_t(model.channelMode) > uint8_t(ChannelMode::PerChannel))
        fail(sourceName, cat("header: unknown channel mode ", uint8_t(model.channelMode)));
    if (uint8_t(model.storage) > uint8_t(StorageType::Float16))
        fail(sourceName, cat("header: unknown storage type ", uint8_t(model.storage)));
    const int64_t columns = model.gridColumns(), rows = model.gridRows();
    if (columns * rows > INT_MAX)
        fail(sourceName, cat("header: grid ", columns, "x", rows, " has too many cells"));
    if (model.viewAzEl.size() > uint64_t(INT_MAX))
        fail(sourceName, cat("section VIEW: too many views (", model.viewAzEl.size(), ")"));
    pack_sections::checkViewLayout(model, sourceName);
    if (model.blocks.size() > std::numeric_limits<uint32_t>::max())
        fail(sourceName, cat("section BLCK: too many blocks (", model.blocks.size(), ")"));
    if (model.scoreOffset.size() != model.blocks.size())
        fail(sourceName, cat("section BLCK: ", model.scoreOffset.size(), " score offsets for ",
                             model.blocks.size(), " blocks"));
    const uint64_t scoreCount = uint64_t(model.viewAzEl.size()) * model.scoresPerView; // < 2^63
    if (!(model.scoreStep >= 0) || !std::isfinite(model.scoreStep))
        fail(sourceName, cat("header: score step ", model.scoreStep, " is not >= 0 and finite"));
    if (model.scores.size() != scoreCount)
        fail(sourceName, cat("section SCOR: ", model.scores.size(), " scores, but ", model.viewAzEl.size(),
                             " views x ", model.scoresPerView, " scores per view = ", scoreCount));

    struct Coverage {
        int64_t cell;
        int first, count;
        size_t block;
    };
    std::vector<Coverage> coverage;
    coverage.reserve(model.blocks.size());
    const bool joint = model.channelMode == ChannelMode::JointRgba;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        const std::string at = cat("section BLCK: block ", b, ": ");
        if (uint8_t(m.kind) > uint8_t(BlockKind::Pca))
            fail(sourceName, cat(at, "unknown block kind ", uint8_t(m.kind)));
        const bool channelsOk = joint ? (m.firstChannel == 0 && m.channelCount == 4)
                                      : (m.channelCount == 1 && m.firstChannel >= 0 && m.firstChannel < 4);
        if (!channelsOk)
            fail(sourceName, cat(at, "channels (first ", m.firstChannel, ", count ", m.channelCount,
                                 ") do not fit channel mode ", joint ? "joint RGBA" : "per channel"));
        if (m.cell < 0 || m.cell >= columns * rows)
            fail(sourceName, cat(at, "cell ", m.cell, " outside the ", columns, "x", rows, " grid"));
        if (m.x < 0 || m.y < 0 || m.width < 1 || m.height < 1 || int64_t(m.x) + m.width > w ||
            int64_t(m.y) + m.height > h)
            fail(sourceName, cat(at, "cell rect (", m.x, ", ", m.y, ", ", m.width, "x", m.height,
                                 ") outside the ", w, "x", h, " image"));
        const int64_t ex = (m.cell % columns) * cs, ey = (m.cell / columns) * cs;
        const int64_t ew = std::min(cs, w - ex), eh = std::min(cs, h - ey);
        if (m.x != ex || m.y != ey || m.width != ew || m.height != eh)
            fail(sourceName, cat(at, "rect (", m.x, ", ", m.y, ", ", m.width, "x", m.height, ") is not cell ",
                                 m.cell, "'s rect (", ex, ", ", ey, ", ", ew, "x", eh, ")"));
        const int64_t values = int64_t(m.width) * m.height * m.channelCount;
        if (m.k < 0 || m.k > values)
            fail(sourceName, cat(at, "k = ", m.k, " outside [0, value count ", values, "]"));
        if (m.kind != BlockKind::Pca && m.k != 0)
            fail(sourceName, cat(at, "k = ", m.k, " on a ", kindName(m.kind), " block (must be 0)"));
        const uint64_t meanCount = m.kind == BlockKind::Empty ? 0 : uint64_t(values);
        if (m.mean.size() != meanCount)
            fail(sourceName, cat(at, "mean has ", m.mean.size(), " values, expected ", meanCount, " for a ",
                                 kindName(m.kind), " block"));
        if (m.basis.size() != uint64_t(m.k) * uint64_t(values))
            fail(sourceName, cat(at, "basis has ", m.basis.size(), " values, expected k x values = ", m.k,
                                 " x ", values));
        if (!m.basisScale.empty() && m.basisScale.size() != uint64_t(m.k))
            fail(sourceName, cat(at, m.basisScale.size(), " basis scales, expected k = ", m.k));
        if (m.eigenvalues.size() != uint64_t(m.k))
            fail(sourceName, cat(at, m.eigenvalues.size(), " eigenvalues, expected k = ", m.k));
        if (uint64_t(model.scoreOffset[b]) + uint64_t(m.k) > model.scoresPerView)
            fail(sourceName,
                 cat(at, "scores [", model.scoreOffset[b], ", ", uint64_t(model.scoreOffset[b]) + m.k,
                     ") outside the ", model.scoresPerView, " scores per view (section SCOR)"));
        coverage.push_back({m.cell, m.firstChannel, m.channelCount, b});
    }
    std::sort(coverage.begin(), coverage.end(), [](const Coverage& a, const Coverage& b) {
        return a.cell != b.cell ? a.cell < b.cell : a.first < b.first;
    });
    for (size_t i = 1; i < coverage.size(); ++i) {
        const Coverage& a = coverage[i - 1];
        const Coverage& b = coverage[i];
        if (a.cell == b.cell && a.first + a.count > b.first)
            fail(sourceName,
                 cat("section BLCK: blocks ", std::min(a.block, b.block), " and ", std::max(a.block, b.block),
                     " both cover cell ", a.cell, " channel ", b.first));
    }
}

} // namespace eigenpack
