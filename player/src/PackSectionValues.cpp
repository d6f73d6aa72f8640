// After the block records: the coded means (QMEA) or MEAN's total, the coded basis rows
// (basisStorage 4 / 5) or BASE's total, and EIGV's total -- each section used exactly.
#include "PackSections.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/ScoreDecoding.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace eigenpack::pack_sections {

namespace {

// BASE with basisStorage 4 (5): Σk f32 scales, then coded rows of levels up to maxLevel, 127
// (2047) (ScoreCoding.h), into the blocks' basis and basisScale (already sized by the records;
// valueCount values in all). basisStorage 7 (alphaCoarse): a u32 alpha factor F first, then
// basisStorage 5's layout; a joint RGBA row's alpha level a (|a| <= 2048 / F) is the value
// float(F * a) * scale.
void decodeCodedBasis(std::span<const std::byte> section, PackModel& model, uint64_t valueCount,
                      int32_t maxLevel, bool alphaCoarse, const std::string& sourceName) {
    uint32_t alphaFactor = 1;
    if (alphaCoarse) {
        if (section.size() < 4) fail(sourceName, "section BASE: truncated before its alpha factor");
        alphaFactor = loadLe32(section.data());
        if (!basisAlphaFactorValid(alphaFactor))
            fail(sourceName, cat("section BASE: alpha factor ", alphaFactor, " is not 2, 4 or 8"));
        section = section.subspan(4);
    }
    model.basisAlphaFactor = alphaFactor;
    std::vector<uint32_t> lengths;
    for (const BlockModel& m : model.blocks)
        lengths.insert(lengths.end(), size_t(m.k), uint32_t(m.valueCount()));
    if (4 * uint64_t(lengths.size()) > section.size())
        fail(sourceName, cat("section BASE: ", section.size(), " bytes cannot hold the scales of ",
                             lengths.size(), " basis rows"));
    const CodedRows rows =
        parseCodedRows(section.subspan(4 * lengths.size()), lengths.size(), sourceName, "BASE");
    std::vector<int32_t> values(static_cast<size_t>(valueCount));
    decodeRows(rows, lengths, values, maxLevel, sourceName, "BASE");
    size_t row = 0, at = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        BlockModel& m = model.blocks[b];
        const size_t n = size_t(m.valueCount());
        for (int j = 0; j < m.k; ++j, ++row) {
            const float scale = loadLeF32(section.data() + 4 * row);
            if (!(scale >= 0) || !std::isfinite(scale))
                fail(sourceName, cat("section BASE: block ", b, " row ", j, ": scale ", scale,
                                     " is not >= 0 and finite"));
            m.basisScale[size_t(j)] = scale;
            if (alphaFactor > 1 && m.channelCount == 4) {
                const int32_t alphaMax = basisAlphaMaxLevel(alphaFactor);
                for (size_t i = 3; i < n; i += 4) {
                    int32_t& a = values[at + i];
                    if (a > alphaMax || a < -alphaMax)
                        fail(sourceName,
                             cat("section BASE: block ", b, " row ", j, ": alpha level ", a, " outside [-",
                                 alphaMax, ", ", alphaMax, "] (factor ", alphaFactor, ")"));
                    a *= int32_t(alphaFactor);
                }
            }
            for (size_t i = 0; i < n; ++i)
                m.basis[size_t(j) * n + i] = float(values[at++]) * scale;
        }
        requireFinite<float>(m.basis, cat("section BASE: block ", b, " (level x scale): "), sourceName);
    }
}

// BASE with basisStorage 6 or 8: Σk f32 steps, then transform-coded rows (decodeTransformRows),
// each row's levels turned into its basis values by its block's BasisTransformer (8: channel
// differences, model.transformChannelDifferences).
void decodeTransformBasis(std::span<const std::byte> section, PackModel& model, uint64_t valueCount,
                          const std::string& sourceName) {
    const bool differences = model.transformChannelDifferences;
    std::vector<uint32_t> lengths, planes;
    for (const BlockModel& m : model.blocks) {
        if (m.k > 0 && (m.width > kBasisTransformMaxSide || m.height > kBasisTransformMaxSide ||
                        m.channelCount < 1 || m.channelCount > 4))
            fail(sourceName, cat("section BASE: a ", m.width, "x", m.height, " block of ", m.channelCount,
                                 " channels cannot be transform-coded"));
        lengths.insert(lengths.end(), size_t(m.k), uint32_t(m.valueCount()));
        planes.insert(planes.end(), size_t(m.k), uint32_t(m.width * m.height));
    }
    if (4 * uint64_t(lengths.size()) > section.size())
        fail(sourceName, cat("section BASE: ", section.size(), " bytes cannot hold the steps of ",
                             lengths.size(), " basis rows"));
    std::vector<int32_t> levels(static_cast<size_t>(valueCount));
    decodeTransformRows(section.subspan(4 * lengths.size()), lengths, planes, levels, sourceName,
                        basisTransformCodedMax(differences));
    size_t row = 0, at = 0;
    std::vector<BasisTransformer> shapes; // the few cell shapes (interior, right, bottom, corner)
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        BlockModel& m = model.blocks[b];
        if (m.k == 0) continue;
        auto it = std::find_if(shapes.begin(), shapes.end(), [&](const BasisTransformer& t) {
            return t.width() == m.width && t.height() == m.height && t.channels() == m.channelCount;
        });
        if (it == shapes.end())
            it =
                shapes.insert(shapes.end(), BasisTransformer(m.width, m.height, m.channelCount, differences));
        const size_t n = size_t(m.valueCount());
        for (int j = 0; j < m.k; ++j, ++row) {
            const float step = loadLeF32(section.data() + 4 * row);
            if (!(step >= 0) || !std::isfinite(step))
                fail(sourceName,
                     cat("section BASE: block ", b, " row ", j, ": step ", step, " is not >= 0 and finite"));
            m.basisScale[size_t(j)] = step;
            try {
                it->inverse(std::span<const int32_t>(levels.data() + at, n), step,
                            std::span<float>(m.basis.data() + size_t(j) * n, n));
            } catch (const Error& e) { // a channel level out of range (basisStorage 8)
                fail(sourceName, cat("section BASE: block ", b, " row ", j, ": ", e.what()));
            }
            at += n;
        }
        requireFinite<float>(m.basis, cat("section BASE: block ", b, " (inverse transform): "), sourceName);
    }
}

// QMEA: f32 step, then coded rows (ScoreCoding.h) of the integers q, one row per non-Empty block;
// mean = q * step. The blocks' means are already sized by the records (valueCount in all).
void decodeCodedMeans(std::span<const std::byte> section, PackModel& model, uint64_t valueCount,
                      const std::string& sourceName) {
    if (section.size() < 4) fail(sourceName, "section QMEA: truncated before its step");
    const float step = loadLeF32(section.data());
    if (!(step > 0) || !std::isfinite(step))
        fail(sourceName, cat("section QMEA: step ", step, " is not > 0 and finite"));
    std::vector<uint32_t> lengths;
    for (const BlockModel& m : model.blocks)
        if (m.kind != BlockKind::Empty) lengths.push_back(uint32_t(m.valueCount()));
    const CodedRows rows = parseCodedRows(section.subspan(4), lengths.size(), sourceName, "QMEA");
    std::vector<int32_t> values(static_cast<size_t>(valueCount));
    decodeRows(rows, lengths, values, kScoreMaxMagnitude, sourceName, "QMEA");
    size_t at = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        BlockModel& m = model.blocks[b];
        for (float& v : m.mean)
            v = float(double(values[at++]) * double(step));
        requireFinite<float>(m.mean, cat("section QMEA: block ", b, " (level x step): "), sourceName);
    }
    model.meanStep = step;
}

} // namespace

void finishValueSections(std::span<const std::byte> bytes, const PackEncoding& encoding,
                         const PackSections& sections, const BlockCursors& cursors, PackModel& model,
                         const std::string& sourceName) {
    const bool codedMeans = encoding.codedMeans, codedBasis = encoding.codedBasis,
               wideBasis = encoding.wideBasis;
    const PackSectionEntry &mean = *sections.mean, &basis = *sections.basis;
    const uint64_t meanTotal = sections.meanTotal, eigenTotal = sections.eigenTotal;
    const uint64_t meanCursor = cursors.mean, basisCursor = cursors.basis,
                   basisByteCursor = cursors.basisBytes, eigenCursor = cursors.eigen;
    if (codedMeans)
        decodeCodedMeans(bytes.subspan(size_t(mean.offset), size_t(mean.size)), model, meanCursor,
                         sourceName);
    else if (meanCursor != meanTotal)
        fail(sourceName, cat("section MEAN: ", meanTotal, " values, but the blocks use ", meanCursor));
    if (encoding.transformBasis) {
        decodeTransformBasis(bytes.subspan(size_t(basis.offset), size_t(basis.size)), model, basisCursor,
                             sourceName);
    } else if (codedBasis) {
        decodeCodedBasis(bytes.subspan(size_t(basis.offset), size_t(basis.size)), model, basisCursor,
                         wideBasis ? kBasisWideMaxMagnitude : kBasisInt8MaxMagnitude,
                         encoding.alphaCoarseBasis, sourceName);
    } else if (basisByteCursor != basis.size) {
        fail(sourceName, cat("section BASE: ", basis.size, " bytes, but the blocks use ", basisByteCursor));
    }
    if (eigenCursor != eigenTotal)
        fail(sourceName, cat("section EIGV: ", eigenTotal, " eigenvalues, but the blocks use ", eigenCursor));
}

} // namespace eigenpack::pack_sections
