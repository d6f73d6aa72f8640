// Pack reader (formats v1 and v2, docs/pack-format.md). Standard library only: this file is vendorable.
//
// Order of checks: the cheapest and most telling first (size, magic, version), then integrity
// (header CRC, file size, table CRC, section placement, padding, section CRCs), then structure
// (section sizes against header counts, block records against sections), then the model's own
// consistency (validatePackModel). Anything that passes the CRCs but is inconsistent was written
// by a buggy or hostile writer; those checks use 64-bit arithmetic on values whose ranges were
// checked first, or explicit overflow tests where the operands are unbounded.
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/StringCat.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/ScoreDecoding.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <limits>
#include <type_traits>

namespace eigenpack {

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& what) {
    throw Error(std::filesystem::path(source), what);
}

// a * b, or false when it does not fit in 64 bits.
bool mulChecked(uint64_t a, uint64_t b, uint64_t& out) {
    if (a != 0 && b > std::numeric_limits<uint64_t>::max() / a) return false;
    out = a * b;
    return true;
}

// Is [offset, offset + count) inside [0, total)? No overflow for any inputs.
bool rangeInside(uint64_t offset, uint64_t count, uint64_t total) {
    return offset <= total && count <= total - offset;
}

const char* kindName(BlockKind kind) {
    switch (kind) {
    case BlockKind::Empty:
        return "Empty";
    case BlockKind::Constant:
        return "Constant";
    case BlockKind::Pca:
        return "Pca";
    }
    return "?";
}

std::string sectionLabel(uint32_t id) {
    return cat("section ", packFourCcName(id));
}

bool allZero(std::span<const std::byte> bytes) {
    return std::all_of(bytes.begin(), bytes.end(), [](std::byte b) { return b == std::byte{0}; });
}

std::vector<float> decodeFloats(const std::byte* base, uint64_t first, uint64_t count, StorageType storage) {
    std::vector<float> out(static_cast<size_t>(count));
    if (storage == StorageType::Float16) {
        const std::byte* p = base + first * 2;
        for (size_t i = 0; i < out.size(); ++i)
            out[i] = halfToFloat(loadLe16(p + 2 * i));
    } else {
        const std::byte* p = base + first * 4;
        for (size_t i = 0; i < out.size(); ++i)
            out[i] = loadLeF32(p + 4 * i);
    }
    return out;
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
        if (!layout.find(id) && !(id == kSectionMean && codedMeans) && !(id == kSectionBlock && compactBlocks))
            fail(sourceName, cat("missing ", sectionLabel(id)));
    return layout;
}

namespace {

// BASE with basisStorage 4 (5): Σk f32 scales, then coded rows of levels up to maxLevel, 127
// (2047) (ScoreCoding.h), into the blocks' basis and basisScale (already sized by the records;
// valueCount values in all).
void decodeCodedBasis(std::span<const std::byte> section, PackModel& model, uint64_t valueCount, int32_t maxLevel,
                      const std::string& sourceName) {
    std::vector<uint32_t> lengths;
    for (const BlockModel& m : model.blocks)
        lengths.insert(lengths.end(), size_t(m.k), uint32_t(m.valueCount()));
    if (4 * uint64_t(lengths.size()) > section.size())
        fail(sourceName, cat("section BASE: ", section.size(), " bytes cannot hold the scales of ", lengths.size(),
                             " basis rows"));
    const CodedRows rows = parseCodedRows(section.subspan(4 * lengths.size()), lengths.size(), sourceName, "BASE");
    std::vector<int32_t> values(static_cast<size_t>(valueCount));
    decodeRows(rows, lengths, values, maxLevel, sourceName, "BASE");
    size_t row = 0, at = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        BlockModel& m = model.blocks[b];
        const size_t n = size_t(m.valueCount());
        for (int j = 0; j < m.k; ++j, ++row) {
            const float scale = loadLeF32(section.data() + 4 * row);
            if (!(scale >= 0) || !std::isfinite(scale))
                fail(sourceName, cat("section BASE: block ", b, " row ", j, ": scale ", scale, " is not >= 0 and finite"));
            m.basisScale[size_t(j)] = scale;
            for (size_t i = 0; i < n; ++i)
                m.basis[size_t(j) * n + i] = float(values[at++]) * scale;
        }
    }
}

// QMEA: f32 step, then coded rows (ScoreCoding.h) of the integers q, one row per non-Empty block;
// mean = q * step. The blocks' means are already sized by the records (valueCount in all).
void decodeCodedMeans(std::span<const std::byte> section, PackModel& model, uint64_t valueCount,
                      const std::string& sourceName) {
    if (section.size() < 4) fail(sourceName, "section QMEA: truncated before its step");
    const float step = loadLeF32(section.data());
    if (!(step > 0) || !std::isfinite(step)) fail(sourceName, cat("section QMEA: step ", step, " is not > 0 and finite"));
    std::vector<uint32_t> lengths;
    for (const BlockModel& m : model.blocks)
        if (m.kind != BlockKind::Empty) lengths.push_back(uint32_t(m.valueCount()));
    const CodedRows rows = parseCodedRows(section.subspan(4), lengths.size(), sourceName, "QMEA");
    std::vector<int32_t> values(static_cast<size_t>(valueCount));
    decodeRows(rows, lengths, values, kScoreMaxMagnitude, sourceName, "QMEA");
    size_t at = 0;
    for (BlockModel& m : model.blocks)
        for (float& v : m.mean)
            v = float(double(values[at++]) * double(step));
    model.meanStep = step;
}

} // namespace

PackModel parsePack(std::span<const std::byte> bytes, const std::string& sourceName) {
    const PackLayout layout = readPackLayout(bytes, sourceName);
    const PackHeader& h = layout.header;

    // Header fields (CRC-valid, so only a faulty writer gets here).
    if (h.channelMode > uint8_t(ChannelMode::PerChannel))
        fail(sourceName, cat("header: unknown channel mode ", h.channelMode));
    if (h.storage > uint8_t(StorageType::Float16))
        fail(sourceName, cat("header: unknown storage type ", h.storage));
    const bool quantized = h.scoreStorage == kScoreStorageQuantizedRans;
    if (h.scoreStorage != kScoreStorageFloat32 && !(quantized && h.version >= 2))
        fail(sourceName, cat("header: score storage ", h.scoreStorage, " is not supported in version ", h.version,
                             " (0 float32; 2 quantised, from version 2)"));
    const bool wideBasis = h.basisStorage == kBasisStorageWideCoded;
    const bool codedBasis = h.basisStorage == kBasisStorageInt8Coded || wideBasis;
    const bool int8Basis = h.basisStorage == kBasisStorageInt8Rows || codedBasis;
    if (h.basisStorage != kBasisStorageAsStorage && !(int8Basis && h.version >= (codedBasis ? 3u : 2u)))
        fail(sourceName, cat("header: basis storage ", h.basisStorage, " is not supported in version ", h.version,
                             " (0 as the storage type; 3 int8 rows, from version 2; 4 coded int8 rows and 5 coded "
                             "rows of levels up to 2047, from version 3)"));
    if (h.imageWidth < 1 || h.imageWidth > kPackMaxImageSide || h.imageHeight < 1 ||
        h.imageHeight > kPackMaxImageSide)
        fail(sourceName, cat("header: image size ", h.imageWidth, "x", h.imageHeight, " outside [1, ",
                             kPackMaxImageSide, "]"));
    if (h.cellSize < 1 || h.cellSize > kPackMaxCellSize)
        fail(sourceName, cat("header: cell size ", h.cellSize, " outside [1, ", kPackMaxCellSize, "]"));
    const uint32_t columns = (h.imageWidth + h.cellSize - 1) / h.cellSize;
    const uint32_t rows = (h.imageHeight + h.cellSize - 1) / h.cellSize;
    if (h.gridColumns != columns || h.gridRows != rows)
        fail(sourceName,
             cat("header: grid ", h.gridColumns, "x", h.gridRows, " does not match image ", h.imageWidth, "x",
                 h.imageHeight, " with cell size ", h.cellSize, " (expected ", columns, "x", rows, ")"));
    if (h.viewCount > uint32_t(INT_MAX))
        fail(sourceName, cat("header: view count ", h.viewCount, " too large"));

    const StorageType storage = StorageType(h.storage);
    const uint64_t elementSize = storage == StorageType::Float16 ? 2 : 4;
    const PackSectionEntry& view = *layout.find(kSectionView);
    const bool compactBlocks = layout.find(kSectionCompactBlock) != nullptr;
    if (compactBlocks && h.version < 3)
        fail(sourceName, cat("section CBLK: compact block records are not supported in version ", h.version, " (from version 3)"));
    const PackSectionEntry& block = *layout.find(compactBlocks ? kSectionCompactBlock : kSectionBlock);
    const uint64_t recordSize = compactBlocks ? kPackCompactRecordSize : kPackBlockRecordSize;
    const bool codedMeans = layout.find(kSectionQuantizedMean) != nullptr;
    if (codedMeans && h.version < 3)
        fail(sourceName, cat("section QMEA: coded means are not supported in version ", h.version, " (from version 3)"));
    const PackSectionEntry& mean = *layout.find(codedMeans ? kSectionQuantizedMean : kSectionMean);
    const PackSectionEntry& basis = *layout.find(kSectionBasis);
    const PackSectionEntry& score = *layout.find(quantized ? kSectionQuantizedScore : kSectionScore);
    const PackSectionEntry& eigen = *layout.find(kSectionEigen);

    if (view.size != uint64_t(h.viewCount) * 8)
        fail(sourceName, cat("section VIEW: ", view.size, " bytes, expected ", uint64_t(h.viewCount) * 8,
                             " for ", h.viewCount, " views"));
    if (block.size != uint64_t(h.blockCount) * recordSize)
        fail(sourceName, cat("section ", compactBlocks ? "CBLK" : "BLCK", ": ", block.size, " bytes, expected ",
                             uint64_t(h.blockCount) * recordSize, " for ", h.blockCount, " blocks"));
    const bool perChannel = h.channelMode == uint8_t(ChannelMode::PerChannel);
    if (compactBlocks && uint64_t(h.blockCount) != uint64_t(h.gridColumns) * h.gridRows * (perChannel ? 4 : 1))
        fail(sourceName, cat("section CBLK: ", h.blockCount, " blocks, but compact records need one per cell",
                             perChannel ? " and channel" : "", " (", uint64_t(h.gridColumns) * h.gridRows * (perChannel ? 4 : 1), ")"));
    uint64_t scoreCount = 0;
    if (!mulChecked(h.viewCount, h.scoresPerView, scoreCount) ||
        (!quantized && (score.size / 4 != scoreCount || score.size % 4 != 0)))
        fail(sourceName, cat("section SCOR: ", score.size, " bytes, expected ", h.viewCount, " views x ",
                             h.scoresPerView, " scores per view x 4 bytes"));
    if ((!codedMeans && mean.size % elementSize != 0) || (!int8Basis && basis.size % elementSize != 0))
        fail(sourceName, cat("section ", !codedMeans && mean.size % elementSize != 0 ? "MEAN" : "BASE",
                             ": size is not a multiple of the ", elementSize, "-byte storage type"));
    // Coded means: bounded by what a stream of the section's size can hold (checked exactly below).
    const uint64_t meanTotal = codedMeans ? kScoreMaxScoresPerByte * mean.size : mean.size / elementSize;
    // In int8-row packs BASE holds (4 + N) bytes per row, so its value count is only known after the
    // records; basisTotal then bounds the values by the bytes (each value takes at least one).
    const uint64_t basisTotal = int8Basis ? basis.size : basis.size / elementSize;
    uint64_t basisByteCursor = 0;
    const uint64_t eigenSize = packEigenValueSize(h.version); // f64 before v3, f32 from v3
    const uint64_t eigenPairsBytes = uint64_t(h.blockCount) * 2 * eigenSize;
    if (eigen.size < eigenPairsBytes || (eigen.size - eigenPairsBytes) % eigenSize != 0)
        fail(sourceName, cat("section EIGV: ", eigen.size, " bytes, expected ", eigenPairsBytes,
                             " bytes of energies plus ", eigenSize, " bytes per kept eigenvalue"));
    const uint64_t eigenTotal = (eigen.size - eigenPairsBytes) / eigenSize;
    auto loadEigen = [eigenSize](const std::byte* p) { return eigenSize == 4 ? double(loadLeF32(p)) : loadLeF64(p); };

    PackModel model;
    model.imageWidth = int(h.imageWidth);
    model.imageHeight = int(h.imageHeight);
    model.cellSize = int(h.cellSize);
    model.channelMode = ChannelMode(h.channelMode);
    model.storage = storage;
    model.scoresPerView = h.scoresPerView;
    model.quantizedBasis = int8Basis;

    const std::byte* viewBytes = bytes.data() + view.offset;
    model.viewAzEl.resize(h.viewCount);
    for (uint32_t v = 0; v < h.viewCount; ++v)
        model.viewAzEl[v] = {loadLeF32(viewBytes + 8 * uint64_t(v)),
                             loadLeF32(viewBytes + 8 * uint64_t(v) + 4)};

    const std::byte* meanBytes = bytes.data() + mean.offset;
    const std::byte* basisBytes = bytes.data() + basis.offset;
    const std::byte* eigenBytes = bytes.data() + eigen.offset;
    uint64_t meanCursor = 0, basisCursor = 0, eigenCursor = 0;
    model.blocks.resize(h.blockCount);
    model.scoreOffset.resize(h.blockCount);
    uint32_t scoreCursor = 0; // compact records: running score offsets (checked below like the rest)
    for (uint32_t b = 0; b < h.blockCount; ++b) {
        const std::byte* rb = bytes.data() + block.offset + uint64_t(b) * recordSize;
        const PackBlockRecord r =
            compactBlocks ? decodePackCompactRecord(rb, h.imageWidth, h.imageHeight, h.cellSize, perChannel, b, meanCursor,
                                                    basisCursor, scoreCursor, eigenCursor)
                          : decodePackBlockRecord(rb);
        scoreCursor += r.k; // < 2^16 per block in CBLK; the range check below bounds the sum
        const std::string at = cat("section ", compactBlocks ? "CBLK" : "BLCK", ": block ", b, ": ");
        if (r.kind > uint8_t(BlockKind::Pca)) fail(sourceName, cat(at, "unknown block kind ", r.kind));
        if (r.reserved0 != 0 || r.reserved1 != 0) fail(sourceName, cat(at, "reserved field is not zero"));
        if ((r.channelCount != 1 && r.channelCount != 4) || r.firstChannel + r.channelCount > 4)
            fail(sourceName, cat(at, "channels [", r.firstChannel, ", ", r.firstChannel + r.channelCount,
                                 ") are not 4 joint channels or 1 of RGBA"));
        if (r.width < 1 || r.width > h.cellSize || r.height < 1 || r.height > h.cellSize)
            fail(sourceName,
                 cat(at, "size ", r.width, "x", r.height, " outside [1, cell size ", h.cellSize, "]"));
        if (r.x >= h.imageWidth || r.y >= h.imageHeight)
            fail(sourceName, cat(at, "cell rect at (", r.x, ", ", r.y, ") outside the ", h.imageWidth, "x",
                                 h.imageHeight, " image"));
        if (r.cell > uint32_t(INT_MAX)) fail(sourceName, cat(at, "cell index ", r.cell, " too large"));
        // width, height <= 4096, channelCount <= 4: no overflow.
        const uint64_t values = uint64_t(r.width) * r.height * r.channelCount;
        if (r.valueCount != values)
            fail(sourceName, cat(at, "value count ", r.valueCount, " does not match ", r.width, "x", r.height,
                                 "x", r.channelCount, " = ", values));
        const BlockKind kind = BlockKind(r.kind);
        if (r.k > values) fail(sourceName, cat(at, "k = ", r.k, " exceeds the value count ", values));
        if (kind != BlockKind::Pca && r.k != 0)
            fail(sourceName, cat(at, "k = ", r.k, " on a ", kindName(kind), " block (must be 0)"));
        if (uint64_t(r.scoreOffset) + r.k > h.scoresPerView)
            fail(sourceName, cat(at, "scores [", r.scoreOffset, ", ", uint64_t(r.scoreOffset) + r.k,
                                 ") outside the ", h.scoresPerView, " scores per view (section SCOR)"));
        const uint64_t meanCount = kind == BlockKind::Empty ? 0 : values;
        const uint64_t basisCount = uint64_t(r.k) * values; // <= 2^52
        // Contiguous storage in block order: each offset is the running sum, which also bounds the
        // decoded size by the section sizes (no two blocks can alias one huge range).
        if (r.meanOffset != meanCursor || r.basisOffset != basisCursor || r.eigenOffset != eigenCursor)
            fail(sourceName,
                 cat(at, "offsets (mean ", r.meanOffset, ", basis ", r.basisOffset, ", eigenvalue ",
                     r.eigenOffset, ") are not the running sums (", meanCursor, ", ", basisCursor, ", ",
                     eigenCursor, "): v1 stores blocks contiguously in block order"));
        if (!rangeInside(meanCursor, meanCount, meanTotal))
            fail(sourceName, cat(at, "mean values [", meanCursor, ", +", meanCount,
                                 ") outside section MEAN (", meanTotal, " values)"));
        // Coded rows: the values are bounded by what a stream of the section's size can hold.
        const uint64_t basisByteCount = codedBasis ? 0 : int8Basis ? uint64_t(r.k) * (4 + values) : basisCount * elementSize;
        if (codedBasis ? !rangeInside(basisCursor, basisCount, kScoreMaxScoresPerByte * basis.size)
                       : !rangeInside(basisCursor, basisCount, basisTotal) ||
                             !rangeInside(basisByteCursor, basisByteCount, basis.size))
            fail(sourceName, cat(at, "basis values [", basisCursor, ", +", basisCount,
                                 ") outside section BASE (", basis.size, " bytes)"));
        if (!rangeInside(eigenCursor, r.k, eigenTotal))
            fail(sourceName, cat(at, "eigenvalues [", eigenCursor, ", +", r.k, ") outside section EIGV (",
                                 eigenTotal, " eigenvalues)"));

        BlockModel& m = model.blocks[b];
        m.cell = int(r.cell);
        m.x = int(r.x);
        m.y = int(r.y);
        m.width = int(r.width);
        m.height = int(r.height);
        m.firstChannel = r.firstChannel;
        m.channelCount = r.channelCount;
        m.kind = kind;
        m.k = int(r.k);
        if (codedMeans)
            m.mean.resize(size_t(meanCount)); // filled from the stream below
        else
            m.mean = decodeFloats(meanBytes, meanCursor, meanCount, storage);
        if (codedBasis) {
            m.basis.resize(size_t(basisCount)); // filled from the stream below
            m.basisScale.resize(r.k);
        } else if (int8Basis) {
            m.basis.resize(size_t(basisCount));
            m.basisScale.resize(r.k);
            const std::byte* row = basisBytes + basisByteCursor;
            for (uint32_t j = 0; j < r.k; ++j, row += 4 + values) {
                const float scale = loadLeF32(row);
                m.basisScale[j] = scale;
                if (!(scale >= 0) || !std::isfinite(scale))
                    fail(sourceName, cat("section BASE: block ", b, " row ", j, ": scale ", scale, " is not >= 0 and finite"));
                for (uint64_t i = 0; i < values; ++i)
                    m.basis[size_t(j * values + i)] = float(int8_t(uint8_t(row[4 + i]))) * scale;
            }
        } else {
            m.basis = decodeFloats(basisBytes, basisCursor, basisCount, storage);
        }
        m.discardedEnergy = loadEigen(eigenBytes + uint64_t(b) * 2 * eigenSize);
        m.totalEnergy = loadEigen(eigenBytes + uint64_t(b) * 2 * eigenSize + eigenSize);
        m.eigenvalues.resize(r.k);
        for (uint32_t i = 0; i < r.k; ++i)
            m.eigenvalues[i] = loadEigen(eigenBytes + eigenPairsBytes + (eigenCursor + i) * eigenSize);
        model.scoreOffset[b] = r.scoreOffset;
        meanCursor += meanCount;
        basisCursor += basisCount;
        basisByteCursor += basisByteCount;
        eigenCursor += r.k;
    }
    if (codedMeans)
        decodeCodedMeans(bytes.subspan(size_t(mean.offset), size_t(mean.size)), model, meanCursor, sourceName);
    else if (meanCursor != meanTotal)
        fail(sourceName, cat("section MEAN: ", meanTotal, " values, but the blocks use ", meanCursor));
    if (codedBasis) {
        decodeCodedBasis(bytes.subspan(size_t(basis.offset), size_t(basis.size)), model, basisCursor,
                         wideBasis ? kBasisWideMaxMagnitude : kBasisInt8MaxMagnitude, sourceName);
    } else if (basisByteCursor != basis.size) {
        fail(sourceName, cat("section BASE: ", basis.size, " bytes, but the blocks use ", basisByteCursor));
    }
    if (eigenCursor != eigenTotal)
        fail(sourceName, cat("section EIGV: ", eigenTotal, " eigenvalues, but the blocks use ", eigenCursor));

    if (quantized) {
        // parseCodedScores bounds the decoded count by kScoreMaxScoresPerByte x the section size.
        const CodedScores coded = parseCodedScores(bytes.subspan(size_t(score.offset), size_t(score.size)),
                                                   h.viewCount, h.scoresPerView, sourceName);
        if (coded.contextCount > 1 && h.version < 3)
            fail(sourceName, cat("section QSCR: score contexts are not supported in version ", h.version, " (from version 3)"));
        const ScoreDecoder decoder(coded, sourceName);
        model.scores.resize(size_t(scoreCount));
        model.scoreStep = coded.step;
        for (uint32_t v = 0; v < h.viewCount; ++v)
            decoder.decodeView(v, std::span<float>(model.scores.data() + size_t(v) * h.scoresPerView,
                                                   h.scoresPerView));
    } else {
        model.scores.resize(size_t(scoreCount));
        const std::byte* scoreBytes = bytes.data() + score.offset;
        for (size_t i = 0; i < model.scores.size(); ++i)
            model.scores[i] = loadLeF32(scoreBytes + 4 * i);
    }

    validatePackModel(model, sourceName);
    return model;
}

PackModel readPack(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw Error(path, "cannot open pack file");
    const std::streamoff size = in.tellg();
    if (size < 0) throw Error(path, "cannot determine the pack file's size");
    std::vector<std::byte> bytes(static_cast<size_t>(size));
    in.seekg(0);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
        throw Error(path, "reading the pack file failed");
    return parsePack(bytes, path.string());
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
