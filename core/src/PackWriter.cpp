// Pack writer (format v2, docs/pack-format.md). The layout is fixed: header, section table, then
// VIEW BLCK MEAN BASE SCOR|QSCR EIGV, each at the next 64-byte boundary, zero padding in between and
// at the end (QSCR, the quantised entropy-coded scores, when model.scoreStep > 0). Blocks are stored
// contiguously in block order, so every record's offsets are running sums (the reader checks this).
#include "eigenpack/core/PackWriter.h"

#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/BasisTransform.h"
#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace eigenpack {

namespace {

// Section sizes in bytes, in kPackSections order then the optional VSET, and where each starts.
struct Layout {
    std::array<uint64_t, kPackSections.size() + 1> size{};
    std::array<uint64_t, kPackSections.size() + 1> offset{};
    size_t count = kPackSections.size(); // + 1 with VSET
    uint64_t fileSize = 0;
};
constexpr size_t kViewSetSlot = kPackSections.size();

bool writesViewSet(const PackModel& model) {
    return model.viewLayout != ViewLayout::AzimuthElevation;
}

// With contexts or without, whichever is smaller (contexts multiply the models, which small
// packs do not pay back).
// With contexts or without, whichever is smaller (contexts multiply the models, which small
// packs do not pay back).
std::vector<std::byte> codedScoreSection(const PackModel& model) {
    return serializeCodedScores(encodeScoresSmallest(model.scores, uint32_t(model.viewAzEl.size()),
                                                     model.scoresPerView, model.scoreStep,
                                                     scoreBlockStarts(model)));
}

// Row j's level scale: basisScale, or max |row| / 127 when the model has none.
float rowScaleOf(const BlockModel& m, int j, const float* w, size_t n) {
    if (m.basisScale.size() == size_t(m.k)) return m.basisScale[size_t(j)];
    float scale = 0;
    for (size_t i = 0; i < n; ++i)
        scale = std::max(scale, std::fabs(w[i]));
    return scale / 127.0f;
}

// Row j of block m as integer levels with its scale (basisScale, from quantizeBasis: levels up
// to kBasisWideMaxMagnitude; or max |row| / 127 when the model has none).
float rowLevels(const BlockModel& m, int j, int32_t* out) {
    const size_t n = size_t(m.valueCount());
    const float* w = m.basis.data() + size_t(j) * n;
    const float scale = rowScaleOf(m, j, w, n);
    for (size_t i = 0; i < n; ++i)
        out[i] = basisLevel(w[i], scale);
    return scale;
}

// A coded BASE section, whether a level exceeds 127 (basisStorage 5, else 4) and whether its
// joint RGBA rows' alpha is coarse (basisStorage 7).
struct CodedBasis {
    std::vector<std::byte> bytes;
    bool wide = false;
    bool alphaCoarse = false;
};

// The alpha factor BASE is coded with: the model's basisAlphaFactor where a joint RGBA block has
// rows, else 1.
uint32_t codedAlphaFactor(const PackModel& model) {
    if (model.basisAlphaFactor <= 1) return 1;
    for (const BlockModel& m : model.blocks)
        if (m.channelCount == 4 && m.k > 0) return model.basisAlphaFactor;
    return 1;
}

// BASE of a quantised pack as coded rows: every row's f32 scale in block order, then
// serializeCodedRows of the levels; with an alpha factor F > 1 (basisStorage 7) first a u32 F,
// and the joint RGBA rows' alpha levels stored divided by F.
CodedBasis codedBasisSection(const PackModel& model) {
    std::vector<float> scales;
    std::vector<uint32_t> lengths;
    std::vector<int32_t> values;
    CodedBasis out;
    const uint32_t alphaFactor = codedAlphaFactor(model);
    if (alphaFactor > 1 && !basisAlphaFactorValid(alphaFactor))
        throw Error(cat("pack writer: alpha factor ", alphaFactor, " is not 1, 2, 4 or 8"));
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        for (int j = 0; j < m.k; ++j) {
            const size_t at = values.size();
            values.resize(at + size_t(m.valueCount()));
            const float scale = rowLevels(m, j, values.data() + at);
            scales.push_back(scale);
            lengths.push_back(uint32_t(m.valueCount()));
            if (alphaFactor > 1 && m.channelCount == 4) {
                const float* w = m.basis.data() + size_t(j) * size_t(m.valueCount());
                for (size_t i = 3; i < size_t(m.valueCount()); i += 4) {
                    const int32_t level = basisAlphaLevel(w[i], scale, alphaFactor);
                    if (float(level) * scale != w[i])
                        throw Error(cat("pack writer: block ", b, " row ", j, ": alpha value ", w[i],
                                        " is not a multiple of ", alphaFactor,
                                        " levels of its row (quantizeBasis makes them)"));
                    values[at + i] = level / int32_t(alphaFactor);
                }
            }
            for (size_t i = at; i < values.size(); ++i)
                out.wide = out.wide || std::abs(values[i]) > kBasisInt8MaxMagnitude;
        }
    }
    if (values.empty()) return {};
    const std::vector<std::byte> rows = serializeCodedRows(encodeRows(values, lengths));
    out.alphaCoarse = alphaFactor > 1;
    const size_t head = out.alphaCoarse ? 4 : 0;
    out.bytes.resize(head + 4 * scales.size());
    if (out.alphaCoarse) storeLe32(out.bytes.data(), alphaFactor);
    for (size_t i = 0; i < scales.size(); ++i)
        storeLeF32(out.bytes.data() + head + 4 * i, scales[i]);
    out.bytes.insert(out.bytes.end(), rows.begin(), rows.end());
    return out;
}

uint64_t int8RowBytes(const PackModel& model) {
    uint64_t bytes = 0;
    for (const BlockModel& b : model.blocks)
        bytes += uint64_t(b.k) * (4 + uint64_t(b.valueCount()));
    return bytes;
}

// BASE of a transform-coded pack (basisStorage 6): every row's f32 step in block order, then
// serializeTransformRows of the levels, which the writer recovers from the rows (the forward
// transform, rounded) and checks: the reader's inverse of them must give back the row exactly.
std::vector<std::byte> transformBasisSection(const PackModel& model) {
    if (!basisTransformFits(model))
        throw Error(cat("pack writer: transform-coded basis rows need cells of at most ",
                        kBasisTransformMaxSide, " pixels a side"));
    std::vector<float> steps;
    std::vector<uint32_t> lengths, planes;
    std::vector<int32_t> levels;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        if (m.k == 0) continue;
        if (m.basisScale.size() != size_t(m.k))
            throw Error(cat("pack writer: block ", b, ": a transform-coded basis needs a step per row"));
        const BasisTransformer t = basisTransformerOf(m, model.transformChannelDifferences);
        const size_t n = t.valueCount();
        for (int j = 0; j < m.k; ++j) {
            const size_t at = levels.size();
            levels.resize(at + n);
            const float step = m.basisScale[size_t(j)];
            if (!transformRowLevels(t, std::span<const float>(m.basis.data() + size_t(j) * n, n), step,
                                    std::span<int32_t>(levels.data() + at, n)))
                throw Error(
                    cat("pack writer: block ", b, " row ", j,
                        " is not a transform-coded row at its step (transformQuantizeBasis makes them)"));
            steps.push_back(step);
            lengths.push_back(uint32_t(n));
            planes.push_back(uint32_t(t.planeSize()));
        }
    }
    if (levels.empty()) return {};
    const std::vector<std::byte> rows = serializeTransformRows(encodeTransformRows(
        levels, lengths, planes, false, basisTransformCodedMax(model.transformChannelDifferences)));
    std::vector<std::byte> out(4 * steps.size());
    for (size_t i = 0; i < steps.size(); ++i)
        storeLeF32(out.data() + 4 * i, steps[i]);
    out.insert(out.end(), rows.begin(), rows.end());
    return out;
}

// The coded BASE when the model's basis is quantised and coding it is smaller than plain int8
// rows, or the levels do not fit int8 (wide), or the rows are transform-coded; empty bytes otherwise.
CodedBasis chosenCodedBasis(const PackModel& model) {
    if (!model.quantizedBasis) return {};
    if (model.transformedBasis) return {transformBasisSection(model), true};
    CodedBasis coded = codedBasisSection(model);
    if (coded.bytes.empty() ||
        (!coded.wide && !coded.alphaCoarse && coded.bytes.size() >= int8RowBytes(model)))
        return {};
    return coded;
}

// QMEA (model.meanStep > 0): f32 step, then coded rows of q = mean / step, one per non-Empty block.
std::vector<std::byte> codedMeanSection(const PackModel& model) {
    std::vector<uint32_t> lengths;
    std::vector<int32_t> values;
    const double step = model.meanStep;
    for (const BlockModel& m : model.blocks) {
        if (m.kind == BlockKind::Empty) continue;
        lengths.push_back(uint32_t(m.mean.size()));
        for (float v : m.mean) {
            const double q = std::round(double(v) / step);
            if (!(std::fabs(q) <= double(kScoreMaxMagnitude)))
                throw Error(cat("pack writer: mean ", v, " is more than 2^30 mean steps of ", step));
            values.push_back(int32_t(q));
        }
    }
    const std::vector<std::byte> rows = serializeCodedRows(encodeRows(values, lengths));
    std::vector<std::byte> out(4 + rows.size());
    storeLeF32(out.data(), model.meanStep);
    std::copy(rows.begin(), rows.end(), out.begin() + 4);
    return out;
}

// qscrSize: the QSCR section's size when the scores are quantised (ignored otherwise); codedBase:
// the coded BASE section's size (0: BASE is stored plainly).
Layout computeLayout(const PackModel& model, bool compact, uint64_t qscrSize, uint64_t codedBase,
                     uint64_t qmeaSize) {
    const uint64_t elementSize = model.storage == StorageType::Float16 ? 2 : 4;
    uint64_t means = 0, basisBytes = 0, eigenvalues = 0;
    for (const BlockModel& b : model.blocks) {
        means += b.mean.size();
        basisBytes += model.quantizedBasis ? uint64_t(b.k) * (4 + uint64_t(b.valueCount()))
                                           : b.basis.size() * elementSize;
        eigenvalues += b.eigenvalues.size();
    }
    if (codedBase > 0) basisBytes = codedBase;
    Layout l;
    l.size = {uint64_t(model.viewAzEl.size()) * 8,
              uint64_t(model.blocks.size()) * (compact ? kPackCompactRecordSize : kPackBlockRecordSize),
              model.meanStep > 0 ? qmeaSize : means * elementSize,
              basisBytes,
              model.scoreStep > 0 ? qscrSize : uint64_t(model.scores.size()) * 4,
              uint64_t(model.blocks.size()) * kPackEigenPairSize + eigenvalues * kPackEigenValueSize,
              kPackViewSetSize};
    l.count = kPackSections.size() + (writesViewSet(model) ? 1 : 0);
    uint64_t end = kPackHeaderSize + l.count * kPackSectionEntrySize;
    for (size_t i = 0; i < l.count; ++i) {
        l.offset[i] = packAlignUp(end);
        end = l.offset[i] + l.size[i];
    }
    l.fileSize = packAlignUp(end);
    return l;
}

void storeValues(std::byte* p, const std::vector<float>& values, StorageType storage) {
    if (storage == StorageType::Float16) {
        for (size_t i = 0; i < values.size(); ++i)
            storeLe16(p + 2 * i, floatToHalf(values[i]));
    } else {
        for (size_t i = 0; i < values.size(); ++i)
            storeLeF32(p + 4 * i, values[i]);
    }
}

// A number for a message, as printf's %g writes it (1e+300, 70000, nan).
std::string shortNumber(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return text;
}

// checkPackReadable, first half: every number as the reader will decode it is finite.
void checkStoredValuesFinite(const PackModel& model) {
    constexpr double kFloatMax = std::numeric_limits<float>::max();
    // Stored as float32 from a double (energies, eigenvalues): beyond float range is Inf (and UB).
    auto fitsFloat = [](double v) { return std::fabs(v) <= kFloatMax; };
    // As MEAN / BASE store it: fp16 overflows to Inf past 65504.
    auto storable = [&](float v) {
        return std::isfinite(v) &&
               (model.storage != StorageType::Float16 || std::isfinite(halfToFloat(floatToHalf(v))));
    };
    // Coded: the reader decodes float(level x step), level = round(v / step). A level beyond
    // kScoreMaxMagnitude is the coders' own error (they name it), so it passes here.
    auto codable = [](float v, double step) {
        if (!std::isfinite(v)) return false;
        const double q = std::nearbyint(double(v) / step);
        return !(std::fabs(q) <= double(kScoreMaxMagnitude)) || std::isfinite(float(q * step));
    };
    auto refuse = [](const std::string& what, double v) {
        throw Error(
            cat("pack writer: ", what, " is ", shortNumber(v),
                ", which the reader refuses (every stored number must be finite; docs/pack-format.md)"));
    };
    // A positive step is written (QSCR, QMEA) even where no value uses it.
    if (model.meanStep > 0 && !std::isfinite(model.meanStep)) refuse("the mean step", model.meanStep);
    if (model.scoreStep > 0 && !std::isfinite(model.scoreStep)) refuse("the score step", model.scoreStep);
    for (size_t v = 0; v < model.viewAzEl.size(); ++v)
        for (float a : model.viewAzEl[v])
            if (!std::isfinite(a)) refuse(cat("view ", v, "'s direction"), a);
    for (size_t i = 0; i < model.scores.size(); ++i)
        if (model.scoreStep > 0 ? !codable(model.scores[i], model.scoreStep)
                                : !std::isfinite(model.scores[i]))
            refuse(cat("score ", i,
                       model.scoreStep > 0 ? cat(" (step ", shortNumber(model.scoreStep), ")") : ""),
                   model.scores[i]);
    const char* const asHalf = model.storage == StorageType::Float16 ? " (as fp16)" : "";
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        const std::string at = cat("block ", b, ": ");
        for (size_t i = 0; i < m.mean.size(); ++i)
            if (model.meanStep > 0 ? !codable(m.mean[i], model.meanStep) : !storable(m.mean[i]))
                refuse(cat(at, "mean value ", i,
                           model.meanStep > 0 ? cat(" (step ", shortNumber(model.meanStep), ")") : asHalf),
                       m.mean[i]);
        const size_t n = size_t(m.valueCount());
        if (!model.quantizedBasis) {
            for (size_t i = 0; i < m.basis.size(); ++i)
                if (!storable(m.basis[i])) refuse(cat(at, "basis value ", i, asHalf), m.basis[i]);
        } else if (n > 0) {
            // Quantised rows: the scale as rowLevels makes it, then float(level) x scale as decoded.
            for (int j = 0; j < m.k && size_t(j + 1) * n <= m.basis.size(); ++j) {
                const float* w = m.basis.data() + size_t(j) * n;
                for (size_t i = 0; i < n; ++i)
                    if (!std::isfinite(w[i])) refuse(cat(at, "basis value ", size_t(j) * n + i), w[i]);
                const float scale = rowScaleOf(m, j, w, n);
                if (!(scale >= 0) || !std::isfinite(scale))
                    refuse(cat(at, "basis row ", j, "'s scale"), scale);
                for (size_t i = 0; i < n; ++i)
                    if (!std::isfinite(float(basisLevel(w[i], scale)) * scale))
                        refuse(cat(at, "basis value ", size_t(j) * n + i, " (row scale ", shortNumber(scale),
                                   ")"),
                               w[i]);
            }
        }
        if (!fitsFloat(m.discardedEnergy)) refuse(cat(at, "discarded energy"), m.discardedEnergy);
        if (!fitsFloat(m.totalEnergy)) refuse(cat(at, "total energy"), m.totalEnergy);
        for (size_t i = 0; i < m.eigenvalues.size(); ++i)
            if (!fitsFloat(m.eigenvalues[i])) refuse(cat(at, "eigenvalue ", i), m.eigenvalues[i]);
    }
}

// checkPackReadable, second half: the decoded-size bound of PackReader.h, counted as the reader
// counts it (V x S scores, a non-Empty block's values as means, k x values basis values).
void checkDecodedSizeBound(const PackModel& model, uint64_t fileSize) {
    const uint64_t pixels = uint64_t(model.imageWidth) * uint64_t(model.imageHeight);
    if (!packPixelsWithinBound(pixels, fileSize))
        throw Error(
            cat("pack writer: the ", model.imageWidth, "x", model.imageHeight, " image has ", pixels,
                " pixels, more than ", kPackMaxPixelsPerByte, " per byte of the ", fileSize,
                "-byte pack allow: the reader would refuse it (docs/pack-format.md, decoded-size bound)"));
    uint64_t values = uint64_t(model.viewAzEl.size()) * model.scoresPerView;
    for (const BlockModel& m : model.blocks) {
        const uint64_t n = uint64_t(m.valueCount());
        values += (m.kind == BlockKind::Empty ? 0 : n) + uint64_t(m.k) * n;
    }
    if (!packDecodedValuesWithinBound(values, fileSize))
        throw Error(
            cat("pack writer: the scores, means and basis values number ", values, ", more than ",
                kPackMaxDecodedValuesPerByte, " per byte of the ", fileSize,
                "-byte pack allow: the reader would refuse it (docs/pack-format.md, decoded-size bound)"));
}

} // namespace

void checkPackReadable(const PackModel& model, uint64_t fileSize) {
    checkStoredValuesFinite(model);
    checkDecodedSizeBound(model, fileSize);
}

bool packUsesCompactBlocks(const PackModel& model) {
    if (model.cellSize < 1 || model.imageWidth < 1 || model.imageHeight < 1) return false;
    const bool perChannel = model.channelMode == ChannelMode::PerChannel;
    const uint64_t expected =
        uint64_t(model.gridColumns()) * uint64_t(model.gridRows()) * (perChannel ? 4 : 1);
    if (model.blocks.size() != expected || model.scoreOffset.size() != expected) return false;
    uint32_t scoreCursor = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        const PackBlockRecord r =
            compactBlockRecord(uint32_t(model.imageWidth), uint32_t(model.imageHeight),
                               uint32_t(model.cellSize), perChannel, uint32_t(b), 0, 0, 0, 0, 0, 0);
        if (m.k < 0 || m.k > 0xffff || uint32_t(m.cell) != r.cell || uint32_t(m.x) != r.x ||
            uint32_t(m.y) != r.y || uint32_t(m.width) != r.width || uint32_t(m.height) != r.height ||
            m.firstChannel != r.firstChannel || m.channelCount != r.channelCount ||
            model.scoreOffset[b] != scoreCursor)
            return false;
        scoreCursor += uint32_t(m.k);
    }
    return true;
}

uint64_t packFileSize(const PackModel& model, const PackWriteOptions& options) {
    return computeLayout(model, options.compactBlocks && packUsesCompactBlocks(model),
                         model.scoreStep > 0 ? codedScoreSection(model).size() : 0,
                         chosenCodedBasis(model).bytes.size(),
                         model.meanStep > 0 ? codedMeanSection(model).size() : 0)
        .fileSize;
}

std::vector<std::byte> serializePack(const PackModel& model) {
    return serializePack(model, PackWriteOptions{});
}

std::vector<std::byte> serializePack(const PackModel& model, const PackWriteOptions& options) {
    validatePackModel(model, "pack model");
    if (options.checkReadable) checkStoredValuesFinite(model); // before the coders see the values
    const bool quantized = model.scoreStep > 0;
    const std::vector<std::byte> qscr = quantized ? codedScoreSection(model) : std::vector<std::byte>{};
    const CodedBasis coded = chosenCodedBasis(model);
    const std::vector<std::byte>& codedBase = coded.bytes;
    const std::vector<std::byte> qmea =
        model.meanStep > 0 ? codedMeanSection(model) : std::vector<std::byte>{};
    const bool compact = options.compactBlocks && packUsesCompactBlocks(model);
    const Layout l = computeLayout(model, compact, qscr.size(), codedBase.size(), qmea.size());
    if (options.checkReadable) checkDecodedSizeBound(model, l.fileSize); // before the output exists
    std::array<uint32_t, kPackSections.size() + 1> sectionIds{};
    std::copy_n((quantized ? kPackSectionsQuantized : kPackSections).begin(), kPackSections.size(),
                sectionIds.begin());
    sectionIds[kViewSetSlot] = kSectionViewSet;
    if (model.meanStep > 0) sectionIds[2] = kSectionQuantizedMean;
    if (compact) sectionIds[1] = kSectionCompactBlock;
    const uint64_t elementSize = model.storage == StorageType::Float16 ? 2 : 4;
    std::vector<std::byte> out(size_t(l.fileSize), std::byte{0});
    std::byte* const base = out.data();

    std::byte* view = base + l.offset[0];
    for (size_t v = 0; v < model.viewAzEl.size(); ++v) {
        storeLeF32(view + 8 * v, model.viewAzEl[v][0]);
        storeLeF32(view + 8 * v + 4, model.viewAzEl[v][1]);
    }

    if (l.count > kViewSetSlot) {
        storeLe32(base + l.offset[kViewSetSlot], uint32_t(model.viewLayout));
        storeLe32(base + l.offset[kViewSetSlot] + 4, model.viewLayoutSide);
    }

    std::byte* records = base + l.offset[1];
    std::byte* means = base + l.offset[2];
    std::byte* bases = base + l.offset[3];
    std::byte* eigen = base + l.offset[5];
    const uint64_t eigenPairs = uint64_t(model.blocks.size()) * kPackEigenPairSize;
    uint64_t meanCursor = 0, basisCursor = 0, basisByteCursor = 0, eigenCursor = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        PackBlockRecord r;
        r.cell = uint32_t(m.cell);
        r.x = uint32_t(m.x);
        r.y = uint32_t(m.y);
        r.width = uint32_t(m.width);
        r.height = uint32_t(m.height);
        r.firstChannel = uint8_t(m.firstChannel);
        r.channelCount = uint8_t(m.channelCount);
        r.kind = uint8_t(m.kind);
        r.k = uint32_t(m.k);
        r.valueCount = uint32_t(m.valueCount());
        r.meanOffset = meanCursor;
        r.basisOffset = basisCursor;
        r.scoreOffset = model.scoreOffset[b];
        r.eigenOffset = eigenCursor;
        if (compact) {
            encodePackCompactRecord(records + b * kPackCompactRecordSize, r);
        } else {
            encodePackBlockRecord(records + b * kPackBlockRecordSize, r);
        }

        if (model.meanStep <= 0) storeValues(means + meanCursor * elementSize, m.mean, model.storage);
        if (!codedBase.empty()) {
            // written whole after the loop
        } else if (model.quantizedBasis) {
            const size_t n = size_t(m.valueCount());
            std::vector<int32_t> values(n);
            std::byte* row = bases + basisByteCursor;
            for (int j = 0; j < m.k; ++j, row += 4 + n) {
                storeLeF32(row, rowLevels(m, j, values.data()));
                for (size_t i = 0; i < n; ++i)
                    row[4 + i] = std::byte(uint8_t(int8_t(values[i])));
            }
            basisByteCursor += size_t(m.k) * (4 + n);
        } else {
            storeValues(bases + basisCursor * elementSize, m.basis, model.storage);
        }
        storeLeF32(eigen + b * kPackEigenPairSize, float(m.discardedEnergy));
        storeLeF32(eigen + b * kPackEigenPairSize + kPackEigenValueSize, float(m.totalEnergy));
        for (size_t i = 0; i < m.eigenvalues.size(); ++i)
            storeLeF32(eigen + eigenPairs + (eigenCursor + i) * kPackEigenValueSize, float(m.eigenvalues[i]));
        meanCursor += m.mean.size();
        basisCursor += m.basis.size();
        eigenCursor += m.eigenvalues.size();
    }

    std::copy(codedBase.begin(), codedBase.end(), bases);
    std::copy(qmea.begin(), qmea.end(), means);

    std::byte* scores = base + l.offset[4];
    if (quantized) {
        std::copy(qscr.begin(), qscr.end(), scores);
    } else {
        for (size_t i = 0; i < model.scores.size(); ++i)
            storeLeF32(scores + 4 * i, model.scores[i]);
    }

    std::byte* table = base + kPackHeaderSize;
    for (size_t i = 0; i < l.count; ++i) {
        PackSectionEntry e;
        e.id = sectionIds[i];
        e.offset = l.offset[i];
        e.size = l.size[i];
        e.crc = crc32(std::span<const std::byte>(base + l.offset[i], size_t(l.size[i])));
        encodePackSectionEntry(table + i * kPackSectionEntrySize, e);
    }

    PackHeader h;
    h.fileSize = l.fileSize;
    h.sectionCount = uint32_t(l.count);
    h.imageWidth = uint32_t(model.imageWidth);
    h.imageHeight = uint32_t(model.imageHeight);
    h.cellSize = uint32_t(model.cellSize);
    h.gridColumns = uint32_t(model.gridColumns());
    h.gridRows = uint32_t(model.gridRows());
    h.viewCount = uint32_t(model.viewAzEl.size());
    h.blockCount = uint32_t(model.blocks.size());
    h.scoresPerView = model.scoresPerView;
    h.channelMode = uint8_t(model.channelMode);
    h.storage = uint8_t(model.storage);
    h.scoreStorage = quantized ? kScoreStorageQuantizedRans : kScoreStorageFloat32;
    h.basisStorage = model.transformedBasis && model.quantizedBasis && !codedBase.empty()
                         ? (model.transformChannelDifferences ? kBasisStorageTransformChannels
                                                              : kBasisStorageTransformCoded)
                     : coded.alphaCoarse    ? kBasisStorageAlphaCoarse
                     : !codedBase.empty()   ? (coded.wide ? kBasisStorageWideCoded : kBasisStorageInt8Coded)
                     : model.quantizedBasis ? kBasisStorageInt8Rows
                                            : kBasisStorageAsStorage;
    h.tableCrc = crc32(std::span<const std::byte>(table, l.count * kPackSectionEntrySize));
    encodePackHeader(base, h);
    return out;
}

void writePack(const std::filesystem::path& path, const PackModel& model) {
    writeFileAtomic(path, serializePack(model));
}

} // namespace eigenpack
