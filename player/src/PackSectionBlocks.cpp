// BLCK (64-byte records) or CBLK (3-byte compact records, rebuilt into full ones): each block's
// geometry, kind and k, checked against the image and the sections' value counts, with its MEAN,
// BASE (float or int8 rows) and EIGV values. Coded means and coded basis rows are only sized here;
// finishValueSections decodes their streams.
#include "PackSections.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/ScoreDecoding.h"
#include "eigenpack/player/StringCat.h"

#include <climits>
#include <cmath>
#include <vector>

namespace eigenpack::pack_sections {

namespace {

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

// What one block takes from the value sections.
struct RecordExtent {
    BlockKind kind = BlockKind::Empty;
    uint64_t values = 0, meanCount = 0, basisCount = 0, basisByteCount = 0;
};

// Checks record b against the header and the sections' value counts; every offset must be the
// running sum so far (cursors).
RecordExtent checkBlockRecord(const PackBlockRecord& r, uint32_t b, const PackHeader& h,
                              const PackEncoding& encoding, const PackSections& sections,
                              const BlockCursors& cursors, const std::string& sourceName) {
    const bool compactBlocks = encoding.compactBlocks, codedBasis = encoding.codedBasis,
               int8Basis = encoding.int8Basis;
    const uint64_t elementSize = encoding.elementSize, meanTotal = sections.meanTotal,
                   basisTotal = sections.basisTotal, eigenTotal = sections.eigenTotal;
    const PackSectionEntry& basis = *sections.basis;
    const uint64_t meanCursor = cursors.mean, basisCursor = cursors.basis,
                   basisByteCursor = cursors.basisBytes, eigenCursor = cursors.eigen;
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
        fail(sourceName, cat(at, "offsets (mean ", r.meanOffset, ", basis ", r.basisOffset, ", eigenvalue ",
                             r.eigenOffset, ") are not the running sums (", meanCursor, ", ", basisCursor,
                             ", ", eigenCursor, "): v1 stores blocks contiguously in block order"));
    if (!rangeInside(meanCursor, meanCount, meanTotal))
        fail(sourceName, cat(at, "mean values [", meanCursor, ", +", meanCount, ") outside section MEAN (",
                             meanTotal, " values)"));
    // Coded rows: the values are bounded by what a stream of the section's size can hold.
    const uint64_t basisByteCount = codedBasis  ? 0
                                    : int8Basis ? uint64_t(r.k) * (4 + values)
                                                : basisCount * elementSize;
    if (codedBasis ? !rangeInside(basisCursor, basisCount, kScoreMaxScoresPerByte * basis.size)
                   : !rangeInside(basisCursor, basisCount, basisTotal) ||
                         !rangeInside(basisByteCursor, basisByteCount, basis.size))
        fail(sourceName, cat(at, "basis values [", basisCursor, ", +", basisCount, ") outside section BASE (",
                             basis.size, " bytes)"));
    // The decoded-size bound, before this block's values are allocated (every term < 2^53).
    checkDecodedSize(sections, sections.scoreCount + meanCursor + meanCount + basisCursor + basisCount,
                     cat("the scores and the means and basis values of blocks 0..", b), sourceName);
    if (!rangeInside(eigenCursor, r.k, eigenTotal))
        fail(sourceName, cat(at, "eigenvalues [", eigenCursor, ", +", r.k, ") outside section EIGV (",
                             eigenTotal, " eigenvalues)"));
    return {kind, values, meanCount, basisCount, basisByteCount};
}

} // namespace

BlockCursors decodeBlockSection(std::span<const std::byte> bytes, const PackLayout& layout,
                                const PackEncoding& encoding, const PackSections& sections, PackModel& model,
                                const std::string& sourceName) {
    const PackHeader& h = layout.header;
    const bool compactBlocks = encoding.compactBlocks, codedMeans = encoding.codedMeans;
    const bool codedBasis = encoding.codedBasis, int8Basis = encoding.int8Basis,
               perChannel = encoding.perChannel;
    const StorageType storage = encoding.storage;
    const uint64_t recordSize = sections.recordSize;
    const uint64_t eigenSize = sections.eigenSize, eigenPairsBytes = sections.eigenPairsBytes;
    const PackSectionEntry &block = *sections.block, &mean = *sections.mean, &basis = *sections.basis,
                           &eigen = *sections.eigen;
    auto loadEigen = [eigenSize](const std::byte* p) {
        return eigenSize == 4 ? double(loadLeF32(p)) : loadLeF64(p);
    };

    const std::byte* meanBytes = bytes.data() + mean.offset;
    const std::byte* basisBytes = bytes.data() + basis.offset;
    const std::byte* eigenBytes = bytes.data() + eigen.offset;
    BlockCursors c;
    uint64_t &meanCursor = c.mean, &basisCursor = c.basis, &basisByteCursor = c.basisBytes,
             &eigenCursor = c.eigen;
    model.blocks.resize(h.blockCount);
    model.scoreOffset.resize(h.blockCount);
    uint32_t scoreCursor = 0; // compact records: running score offsets (checked below like the rest)
    for (uint32_t b = 0; b < h.blockCount; ++b) {
        const std::byte* rb = bytes.data() + block.offset + uint64_t(b) * recordSize;
        const PackBlockRecord r =
            compactBlocks ? decodePackCompactRecord(rb, h.imageWidth, h.imageHeight, h.cellSize, perChannel,
                                                    b, meanCursor, basisCursor, scoreCursor, eigenCursor)
                          : decodePackBlockRecord(rb);
        scoreCursor += r.k; // < 2^16 per block in CBLK; the range check below bounds the sum
        const RecordExtent e = checkBlockRecord(r, b, h, encoding, sections, c, sourceName);
        const BlockKind kind = e.kind;
        const uint64_t values = e.values, meanCount = e.meanCount, basisCount = e.basisCount,
                       basisByteCount = e.basisByteCount;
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
        if (codedMeans) {
            m.mean.resize(size_t(meanCount)); // filled from the stream below
        } else {
            m.mean = decodeFloats(meanBytes, meanCursor, meanCount, storage);
            requireFinite<float>(m.mean, cat("section MEAN: block ", b, ": "), sourceName);
        }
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
                    fail(sourceName, cat("section BASE: block ", b, " row ", j, ": scale ", scale,
                                         " is not >= 0 and finite"));
                for (uint64_t i = 0; i < values; ++i)
                    m.basis[size_t(j * values + i)] = float(int8_t(uint8_t(row[4 + i]))) * scale;
            }
            requireFinite<float>(m.basis, cat("section BASE: block ", b, " (level x scale): "), sourceName);
        } else {
            m.basis = decodeFloats(basisBytes, basisCursor, basisCount, storage);
            requireFinite<float>(m.basis, cat("section BASE: block ", b, ": "), sourceName);
        }
        m.discardedEnergy = loadEigen(eigenBytes + uint64_t(b) * 2 * eigenSize);
        m.totalEnergy = loadEigen(eigenBytes + uint64_t(b) * 2 * eigenSize + eigenSize);
        m.eigenvalues.resize(r.k);
        for (uint32_t i = 0; i < r.k; ++i)
            m.eigenvalues[i] = loadEigen(eigenBytes + eigenPairsBytes + (eigenCursor + i) * eigenSize);
        const double energies[2] = {m.discardedEnergy, m.totalEnergy};
        requireFinite<double>(energies, cat("section EIGV: block ", b, " energies: "), sourceName);
        requireFinite<double>(m.eigenvalues, cat("section EIGV: block ", b, " eigenvalues: "), sourceName);
        model.scoreOffset[b] = r.scoreOffset;
        meanCursor += meanCount;
        basisCursor += basisCount;
        basisByteCursor += basisByteCount;
        eigenCursor += r.k;
    }
    return c;
}

} // namespace eigenpack::pack_sections
