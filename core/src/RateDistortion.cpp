// Rate-distortion budget (RateDistortion.h).
//
// Why the hull: with a Lagrange multiplier mu, minimising error + mu * bytes separates over
// blocks, and each block's best k for a given mu lies on the upper concave hull of its (bytes,
// gain) points; sweeping mu from +inf down visits the hull segments of all blocks in descending
// slope (Everett, "Generalized Lagrange multiplier method", 1963; Shoham & Gersho 1988 for bit
// allocation). Each prefix of that sequence is optimal for its own byte count.
//
// Why squared score error is pixel error: a block's basis rows are orthonormal, so an error e_j
// in score j changes the block's values by e_j w_j, and over views the errors of different
// components add in energy (scores of different components are uncorrelated over the views,
// and quantisation errors are small and nearly independent). The measured share of a row on RGB
// (sum of w_ji^2 over RGB values i) turns it into RGB error.
#include "eigenpack/core/RateDistortion.h"

#include "HugePages.h"
#include "eigenpack/core/BasisTransform.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace eigenpack {

namespace {

// Is slope(a) <= slope(b) for segments (dc, dg) with dc >= 0? Cross-multiplied, so zero-byte
// segments have infinite slope of their gain's sign.
bool slopeAtMost(double dcA, double dgA, double dcB, double dgB) {
    return dgA * dcB <= dgB * dcA;
}

} // namespace

namespace {

// Sorts segments listed in (block, kFrom) order by slope, descending, ties by block then kFrom.
// A slope is gain / bytes with gain > 0 and bytes >= 0 (+inf for zero bytes), a non-negative
// double, and the bit patterns of non-negative doubles are ordered as the doubles: the sort is a
// stable radix sort of the complemented bits (stable, so ties keep the (block, kFrom) order).
// With a NaN slope (infinite bytes and gain: not from a real pack) the comparison sort decides.
void sortBySlope(std::vector<RdSegment>& all) {
    const size_t n = all.size();
    auto slope = [](const RdSegment& s) {
        return s.bytes > 0 ? s.gain / s.bytes : std::numeric_limits<double>::infinity();
    };
    std::vector<uint64_t, HugePageAllocator<uint64_t>> key(n), keyOut(n);
    bool nan = false;
    for (size_t i = 0; i < n; ++i) {
        const double v = slope(all[i]);
        nan |= std::isnan(v);
        key[i] = ~std::bit_cast<uint64_t>(v);
    }
    if (nan || n > std::numeric_limits<uint32_t>::max()) {
        std::stable_sort(all.begin(), all.end(), [&](const RdSegment& a, const RdSegment& b) {
            const double sa = slope(a), sb = slope(b);
            if (sa != sb) return sa > sb;
            return a.block != b.block ? a.block < b.block : a.kFrom < b.kFrom;
        });
        return;
    }
    std::vector<uint32_t, HugePageAllocator<uint32_t>> index(n), indexOut(n);
    for (size_t i = 0; i < n; ++i)
        index[i] = uint32_t(i);
    constexpr int kDigitBits = 11;
    constexpr size_t kDigits = size_t(1) << kDigitBits;
    std::vector<size_t> start(kDigits);
    for (int shift = 0; shift < 64; shift += kDigitBits) {
        std::fill(start.begin(), start.end(), 0);
        for (size_t i = 0; i < n; ++i)
            ++start[(key[i] >> shift) & (kDigits - 1)];
        if (std::find(start.begin(), start.end(), n) != start.end()) continue; // one digit: in order
        size_t at = 0;
        for (size_t& s : start)
            at += std::exchange(s, at);
        for (size_t i = 0; i < n; ++i) {
            const size_t to = start[(key[i] >> shift) & (kDigits - 1)]++;
            keyOut[to] = key[i];
            indexOut[to] = index[i];
        }
        key.swap(keyOut);
        index.swap(indexOut);
    }
    std::vector<RdSegment> sorted;
    sorted.reserve(n);
    adviseHugePages(sorted.data(), n * sizeof(RdSegment));
    for (size_t i = 0; i < n; ++i)
        sorted.push_back(all[index[i]]);
    all.swap(sorted);
}

} // namespace

std::vector<RdSegment> rdSegments(const std::vector<std::vector<RdStep>>& steps) {
    std::vector<RdSegment> all;
    size_t most = 0; // segments are at most the components
    for (const auto& s : steps)
        most += s.size();
    all.reserve(most);
    adviseHugePages(all.data(), most * sizeof(RdSegment));
    for (size_t b = 0; b < steps.size(); ++b) {
        const auto& s = steps[b];
        std::vector<double> c(s.size() + 1, 0.0), g(s.size() + 1, 0.0);
        for (size_t j = 0; j < s.size(); ++j) {
            if (!(s[j].bytes >= 0) || !std::isfinite(s[j].gain))
                throw Error("rate-distortion: block " + std::to_string(b) + " component " +
                            std::to_string(j) + " has negative bytes or a non-finite gain");
            c[j + 1] = c[j] + s[j].bytes;
            g[j + 1] = g[j] + s[j].gain;
        }
        std::vector<size_t> hull{0};
        for (size_t j = 1; j <= s.size(); ++j) {
            while (hull.size() >= 2) {
                const size_t a = hull[hull.size() - 2], m = hull.back();
                if (!slopeAtMost(c[m] - c[a], g[m] - g[a], c[j] - c[m], g[j] - g[m])) break;
                hull.pop_back();
            }
            hull.push_back(j);
        }
        for (size_t i = 1; i < hull.size(); ++i) {
            const size_t a = hull[i - 1], m = hull[i];
            const double dg = g[m] - g[a];
            if (!(dg > 0)) break; // slopes only fall from here
            all.push_back({int(b), int(a), int(m), c[m] - c[a], dg});
        }
    }
    sortBySlope(all);
    return all;
}

namespace {
std::vector<int> allocateSegments(const std::vector<RdSegment>& segments, size_t blocks, double budgetBytes);
std::vector<int> allocateSegmentsForGain(const std::vector<RdSegment>& segments, size_t blocks,
                                         double gainNeeded);
} // namespace

std::vector<int> allocateForBytes(const std::vector<std::vector<RdStep>>& steps, double budgetBytes) {
    return allocateSegments(rdSegments(steps), steps.size(), budgetBytes);
}

std::vector<int> allocateForGain(const std::vector<std::vector<RdStep>>& steps, double gainNeeded) {
    return allocateSegmentsForGain(rdSegments(steps), steps.size(), gainNeeded);
}

namespace {

// scoreSymbol(q).symbol without the extra bits (the cost pass needs only the symbol), for
// |q| <= kScoreMaxMagnitude, without branches so that the context loop vectorises.
inline uint32_t symbolOf(int32_t q) {
    const uint32_t z = q >= 0 ? uint32_t(q) * 2u : uint32_t(-int64_t(q)) * 2u - 1u; // < 2^31
    const uint32_t e = std::max(31u - uint32_t(std::countl_zero(z | 1u)), 4u); // floor(log2 z) when z >= 16
    const uint32_t bucket = 16u + (e - 4u) * 4u + ((z >> (e - 2u)) & 3u);
    return z < 16u ? z : bucket;
}

// Per Pca block and component: its int8 row's scale (basisRowScale), what encodeRows spends on
// its values in bits, with class models over all of full's rows (as the writer builds them over
// the rows it keeps), and the row's squared rounding error on RGB and on alpha (the error e_i of
// each basis value adds s e_i to every view); plus the models' bytes.
struct Int8RowCosts {
    std::vector<std::vector<float>> scale;
    std::vector<std::vector<double>> bits, rgbError, alphaError;
    double modelBytes = 0;
};

// QMEA's bytes for full's means at `step` (rows as the writer codes them) and the squared rounding
// error of one view, on RGB and on alpha.
struct MeanCosts {
    double bytes = 0, rgbError = 0, alphaError = 0;
};

MeanCosts meanCosts(const PackModel& full, float step) {
    MeanCosts c;
    std::vector<int32_t> values;
    std::vector<uint32_t> lengths;
    for (const BlockModel& m : full.blocks) {
        if (m.kind == BlockKind::Empty) continue;
        lengths.push_back(uint32_t(m.mean.size()));
        for (size_t i = 0; i < m.mean.size(); ++i) {
            const double q = std::round(double(m.mean[i]) / step);
            const double e = double(m.mean[i]) - q * step;
            const int channel = m.channelCount == 4 ? int(i % 4) : m.firstChannel;
            (channel < 3 ? c.rgbError : c.alphaError) += e * e;
            values.push_back(int32_t(std::clamp(q, -double(kScoreMaxMagnitude), double(kScoreMaxMagnitude))));
        }
    }
    const CodedRows models = rowModels(values, lengths);
    c.bytes = 4 + 4 + double(lengths.size());
    for (const auto& f : models.classFreq)
        c.bytes += 2 + 2.0 * double(f.size());
    size_t at = 0;
    double bits = 0;
    for (size_t r = 0; r < lengths.size(); ++r)
        for (uint32_t i = 0; i < lengths[r]; ++i)
            bits += scoreSymbolBits(models.classFreq[models.rowClass[r]], scoreSymbol(values[at++]).symbol);
    c.bytes += bits / 8.0;
    return c;
}

// Buffers a worker keeps from one candidate's problem to the next: fresh pages are slow to fault
// in (a third of this pass's time on the development machine).
struct ProblemScratch {
    std::vector<uint8_t, HugePageAllocator<uint8_t>> symbols; // int8RowCosts: a symbol per basis value
};

// Rows j .. j + R - 1 of m (levels: the block's rows' levels): their squared rounding errors on
// RGB and on alpha, each summed in value order (0 for a row whose scale is not > 0).
template <int R>
void rowErrors(const BlockModel& m, size_t n, size_t j, const int32_t* levels, const float* scales,
               double* rgb, double* alpha) {
    const bool joint = m.channelCount == 4;
    const float* w[R];
    const int32_t* level[R];
    double scale[R], basisRgb[R], basisAlpha[R];
    for (int r = 0; r < R; ++r) {
        w[r] = m.basis.data() + (j + size_t(r)) * n;
        level[r] = levels + (j + size_t(r)) * n;
        scale[r] = scales[j + size_t(r)];
        basisRgb[r] = basisAlpha[r] = 0;
    }
    for (size_t i = 0; i < n; ++i) {
        const int channel = joint ? int(i % 4) : m.firstChannel;
        for (int r = 0; r < R; ++r) {
            const double e = double(w[r][i]) - level[r][i] * scale[r];
            (channel < 3 ? basisRgb[r] : basisAlpha[r]) += e * e;
        }
    }
    for (int r = 0; r < R; ++r) {
        rgb[j + size_t(r)] = scale[r] > 0 ? basisRgb[r] : 0.0;
        alpha[j + size_t(r)] = scale[r] > 0 ? basisAlpha[r] : 0.0;
    }
}

// One pass computes every row's levels (a division each), class, symbol counts and rounding
// error, and keeps the symbols (a byte per basis value) for the pricing once the models are known.
// Counts keys[0, n) into kCountLanes interleaved histograms of `stride` bins each (lane j at
// h + j * stride; key i in lane i % kCountLanes), so repeated keys do not wait on each other.
constexpr int kCountLanes = 4;
template <class Count, class Key>
inline void countInLanes(Count* h, size_t stride, const Key* keys, size_t n) {
    size_t i = 0;
    for (; i + kCountLanes <= n; i += kCountLanes) {
        ++h[keys[i]];
        ++h[stride + keys[i + 1]];
        ++h[2 * stride + keys[i + 2]];
        ++h[3 * stride + keys[i + 3]];
    }
    for (; i < n; ++i)
        ++h[keys[i]];
}

Int8RowCosts int8RowCosts(const PackModel& full, float scoreStep, ProblemScratch& scratch) {
    Int8RowCosts c;
    const size_t blocks = full.blocks.size();
    c.scale.resize(blocks);
    c.bits.resize(blocks);
    c.rgbError.resize(blocks);
    c.alphaError.resize(blocks);
    constexpr int kSym = kScoreSymbolCount, kLanes = kCountLanes;
    // Per class, kLanes interleaved symbol counts: repeated symbols do not wait on each other.
    std::vector<uint64_t> counts(size_t(kScoreMaxClasses) * kLanes * kSym, 0);
    std::vector<std::vector<uint8_t>> rowClass(blocks);
    size_t values = 0;
    for (const BlockModel& m : full.blocks)
        if (m.kind == BlockKind::Pca) values += size_t(m.k) * size_t(m.valueCount());
    // Levels are at most kBasisWideMaxMagnitude, so symbols fit a byte.
    if (scratch.symbols.size() < values) scratch.symbols.resize(values);
    const uint8_t* symbolData = scratch.symbols.data();
    uint8_t* symbolOut = scratch.symbols.data();
    std::vector<int32_t> levels;
    size_t at = 0;
    for (size_t b = 0; b < blocks; ++b) {
        const BlockModel& m = full.blocks[b];
        if (m.kind != BlockKind::Pca) continue;
        const size_t n = size_t(m.valueCount());
        const size_t rows = size_t(m.k);
        // Joint RGBA rows with an alpha factor F (basisStorage 7): alpha levels are coded divided
        // by F (basisAlphaLevel), and their rounding error is that of the F times coarser step.
        const int32_t alphaFactor = m.channelCount == 4 ? int32_t(std::max(1u, full.basisAlphaFactor)) : 1;
        levels.resize(rows * n);
        c.scale[b].reserve(rows);
        rowClass[b].reserve(rows);
        for (int j = 0; j < m.k; ++j) {
            const float* w = m.basis.data() + size_t(j) * n;
            int32_t* level = levels.data() + size_t(j) * n;
            const float scale =
                basisRowScale(std::span<const float>(w, n), m.eigenvalues[size_t(j)], scoreStep);
            for (size_t i = 0; i < n; ++i)
                level[i] = basisLevel(w[i], scale);
            if (alphaFactor > 1)
                for (size_t i = 3; i < n; i += 4)
                    level[i] = basisAlphaLevel(w[i], scale, uint32_t(alphaFactor)) / alphaFactor;
            // |level| <= 2047: the squares' sum is exact in int64 and in double (< 2^53 for any
            // row that fits in memory), so the sum in any order is the sum in value order.
            int64_t sumSq = 0;
            for (size_t i = 0; i < n; ++i)
                sumSq += int64_t(level[i]) * level[i];
            const int k = scoreClassOf(std::sqrt(double(sumSq) / double(std::max<size_t>(1, n))));
            rowClass[b].push_back(uint8_t(k));
            c.scale[b].push_back(scale);
            uint8_t* sym = symbolOut + at;
            for (size_t i = 0; i < n; ++i)
                sym[i] = uint8_t(symbolOf(level[i]));
            countInLanes(counts.data() + size_t(k) * kLanes * kSym, kSym, sym, n);
            at += n;
            if (alphaFactor > 1) // back to the decoded levels for the rounding errors
                for (size_t i = 3; i < n; i += 4)
                    level[i] *= alphaFactor;
        }
        // The rows' rounding errors, four rows at a time (their sums overlap).
        c.rgbError[b].resize(rows);
        c.alphaError[b].resize(rows);
        size_t j = 0;
        for (; j + 4 <= rows; j += 4)
            rowErrors<4>(m, n, j, levels.data(), c.scale[b].data(), c.rgbError[b].data(),
                         c.alphaError[b].data());
        for (; j < rows; ++j)
            rowErrors<1>(m, n, j, levels.data(), c.scale[b].data(), c.rgbError[b].data(),
                         c.alphaError[b].data());
    }
    std::vector<std::vector<double>> table(kScoreMaxClasses);
    c.modelBytes = 4;
    for (size_t k = 0; k < size_t(kScoreMaxClasses); ++k) {
        std::vector<uint64_t> classCounts(kSym, 0);
        for (int lane = 0; lane < kLanes; ++lane)
            for (int sym = 0; sym < kSym; ++sym)
                classCounts[size_t(sym)] += counts[(k * kLanes + size_t(lane)) * kSym + size_t(sym)];
        const std::vector<uint16_t> freq = scoreFrequencies(classCounts);
        c.modelBytes += 2 + 2.0 * double(freq.size());
        for (int sym = 0; sym < kSym; ++sym)
            table[k].push_back(scoreSymbolBits(freq, sym));
    }
    // Each row's bits in value order; four rows of a block at a time, so that their sums overlap.
    at = 0;
    for (size_t b = 0; b < blocks; ++b) {
        const BlockModel& m = full.blocks[b];
        if (m.kind != BlockKind::Pca) continue;
        const size_t n = size_t(m.valueCount());
        const size_t rows = size_t(m.k);
        c.bits[b].resize(rows);
        size_t j = 0;
        for (; j + 4 <= rows; j += 4) {
            const double* t0 = table[rowClass[b][j]].data();
            const double* t1 = table[rowClass[b][j + 1]].data();
            const double* t2 = table[rowClass[b][j + 2]].data();
            const double* t3 = table[rowClass[b][j + 3]].data();
            const uint8_t* s0 = symbolData + at + j * n;
            const uint8_t *s1 = s0 + n, *s2 = s1 + n, *s3 = s2 + n;
            double b0 = 0, b1 = 0, b2 = 0, b3 = 0;
            for (size_t i = 0; i < n; ++i) {
                b0 += t0[s0[i]];
                b1 += t1[s1[i]];
                b2 += t2[s2[i]];
                b3 += t3[s3[i]];
            }
            c.bits[b][j] = b0;
            c.bits[b][j + 1] = b1;
            c.bits[b][j + 2] = b2;
            c.bits[b][j + 3] = b3;
        }
        for (; j < rows; ++j) {
            const double* t = table[rowClass[b][j]].data();
            const uint8_t* sym = symbolData + at + j * n;
            double bits = 0;
            for (size_t i = 0; i < n; ++i)
                bits += t[sym[i]];
            c.bits[b][j] = bits;
        }
        at += rows * n;
    }
    return c;
}

// Transform-coded rows (basisStorage 6 or 8, basisChannelDifferencesDefault()): per Pca block and
// component its step, coded bits and squared coefficient rounding error (= the row's squared
// error: the transform is orthonormal), split into RGB and alpha (8: each channel plane's own; 6,
// joint RGBA: the Hadamard spreads a coefficient's error over the four channels, 3/4 and 1/4 on
// average); plus the models' bytes.
struct TransformRowCosts {
    std::vector<std::vector<double>> bits, rgbError, alphaError;
    double modelBytes = 0;
};

TransformRowCosts transformRowCosts(const PackModel& full, float scoreStep) {
    TransformRowCosts c;
    c.bits.resize(full.blocks.size());
    c.rgbError.resize(full.blocks.size());
    c.alphaError.resize(full.blocks.size());
    std::vector<int32_t> levels;
    std::vector<uint32_t> lengths, planes;
    std::vector<std::pair<size_t, int>> rowOf; // (block, component) per row
    const bool differences = basisChannelDifferencesDefault();
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& m = full.blocks[b];
        if (m.kind != BlockKind::Pca || m.k == 0) continue;
        const BasisTransformer t = basisTransformerOf(m, differences);
        const size_t n = t.valueCount(), plane = t.planeSize();
        std::vector<double> coeffs(n);
        std::vector<int32_t> coded(n);
        for (int j = 0; j < m.k; ++j) {
            forwardBasisTransform(t, std::span<const float>(m.basis.data() + size_t(j) * n, n), coeffs);
            const float step = transformRowStep(
                coeffs, j < int(m.eigenvalues.size()) ? m.eigenvalues[size_t(j)] : 0.0, scoreStep);
            transformCodedLevels(t, coeffs, step, coded);
            levels.insert(levels.end(), coded.begin(), coded.end());
            double rgb = 0, alpha = 0;
            for (size_t i = 0; i < n; ++i) {
                const double e = coeffs[i] - double(transformLevel(coeffs[i], step)) * double(step);
                // The channel of coefficient i's plane (joint rows), or the block's one channel.
                const bool onAlpha = m.channelCount == 4 ? i / plane == 3 : m.firstChannel == 3;
                (onAlpha ? alpha : rgb) += e * e;
            }
            if (t.hadamard()) { // the Hadamard's planes each land on all four channels
                const double all = rgb + alpha;
                rgb = 0.75 * all;
                alpha = 0.25 * all;
            }
            c.rgbError[b].push_back(rgb);
            c.alphaError[b].push_back(alpha);
            lengths.push_back(uint32_t(n));
            planes.push_back(uint32_t(t.planeSize()));
            rowOf.emplace_back(b, j);
        }
    }
    c.modelBytes = 4;
    if (lengths.empty()) return c;
    const CodedRows models =
        encodeTransformRows(levels, lengths, planes, true, basisTransformCodedMax(differences));
    for (const auto& f : models.classFreq)
        c.modelBytes += 2 + 2.0 * double(f.size());
    const std::vector<double> bits = transformRowBits(models, levels, lengths, planes);
    for (size_t r = 0; r < rowOf.size(); ++r)
        c.bits[rowOf[r].first].push_back(bits[r]);
    return c;
}

} // namespace

namespace {

void checkProblemInput(const PackModel& full, const RdCostSettings& settings) {
    if (!(settings.scoreStep >= 0) || !std::isfinite(settings.scoreStep))
        throw Error("rate-distortion: score step must be >= 0 and finite");
    if (!(settings.alphaWeight >= 0)) throw Error("rate-distortion: alpha weight must be >= 0");
    if (full.scores.size() != size_t(full.viewCount()) * full.scoresPerView ||
        full.scoreOffset.size() != full.blocks.size())
        throw Error("rate-distortion: the pack's scores do not match its views and blocks");
}

// Per score slot over all views: sum of squares, quantisation error and coded bits (step > 0),
// plus the bytes of the score models. Depends on the step only, so the planner shares it
// between the float and int8 basis candidates of a step.
struct ScoreCosts {
    std::vector<double, HugePageAllocator<double>> energy, qError, bits;
    double modelBytes = 0;
    MeanCosts means; // QMEA at meanStepFor(step) (step > 0)
};

// Above this many scores the context models' tables are always paid back; below, the plain
// models are costed too and the smaller kept (as the writer does).
constexpr uint64_t kAlwaysContextsScores = uint64_t(1) << 22;

// A slot's (context, symbol) counts wait for the models in one 32-bit record each: the key
// ctx * kScoreSymbolCount + symbol in the low bits, the count above; a count too large for its
// field (4 M views) is the field's all-ones value and the next word.
constexpr int kRecordKeyBits = 10;
constexpr uint32_t kRecordKeyMask = (uint32_t(1) << kRecordKeyBits) - 1;
constexpr uint32_t kRecordCountEscape = (uint32_t(1) << (32 - kRecordKeyBits)) - 1;
static_assert(kScoreContextCount * kScoreSymbolCount <= (1 << kRecordKeyBits));

using Records = std::vector<uint32_t, HugePageAllocator<uint32_t>>;

inline void appendRecord(Records& out, uint32_t key, uint32_t count) {
    if (count < kRecordCountEscape) {
        out.push_back(count << kRecordKeyBits | key);
    } else {
        out.push_back(kRecordCountEscape << kRecordKeyBits | key);
        out.push_back(count);
    }
}

// One slot's sums at S steps in one loop over the views, so that the steps' sequential sums
// (each in view order, as a scalar loop adds them) overlap instead of waiting on each other.
template <int S>
void slotSums(const float* col, const double* qd, uint32_t views, const double* step, double* qErr,
              double* sumSq) {
    double e2[S], q2[S];
    for (int s = 0; s < S; ++s)
        e2[s] = q2[s] = 0;
    for (uint32_t v = 0; v < views; ++v) {
        const double sv = col[v];
        for (int s = 0; s < S; ++s) {
            const double q = qd[size_t(s) * views + v];
            const double e = sv - q * step[s];
            e2[s] += e * e;
            q2[s] += q * q;
        }
    }
    for (int s = 0; s < S; ++s) {
        qErr[s] = e2[s];
        sumSq[s] = q2[s];
    }
}

void slotSums(int s, const float* col, const double* qd, uint32_t views, const double* step, double* qErr,
              double* sumSq) {
    switch (s) {
    case 1:
        return slotSums<1>(col, qd, views, step, qErr, sumSq);
    case 2:
        return slotSums<2>(col, qd, views, step, qErr, sumSq);
    case 3:
        return slotSums<3>(col, qd, views, step, qErr, sumSq);
    default:
        return slotSums<4>(col, qd, views, step, qErr, sumSq);
    }
}

// The score costs of several steps in one pass over the scores, run by run (a run is a block's
// slots: the context of a score depends only on earlier scores of its block in the same view), in
// parallel over runs. A run is copied slot-major once and every step's pass runs over it. Each
// slot's pass gives its sums and a histogram of (context, symbol); the slot's class follows
// from its sum of squares alone, so the models are the histograms added by class, and a slot's
// bits are its histogram priced by its class's models. This is what scoreModels + scoreSlotBits
// compute (the same models; bits summed in another order), without a symbol per score in memory.
//
// Per slot and step the work is a few vector loops over the views (quantiser, keys) and one
// scalar loop of histogram increments; the histogram is read back only over the contexts the
// slot used and the symbols up to its largest, so a slot costs about its views, not the
// histogram's kScoreContextCount x kScoreSymbolCount entries.
std::vector<ScoreCosts> scoreCosts(const PackModel& full, const std::vector<float>& steps) {
    const uint32_t views = uint32_t(full.viewCount());
    const uint32_t perView = full.scoresPerView;
    const size_t stepCount = steps.size();
    std::vector<ScoreCosts> costs(stepCount);
    for (ScoreCosts& c : costs) {
        c.energy.assign(perView, 0.0);
        c.qError.assign(perView, 0.0);
        c.bits.assign(perView, 0.0);
    }
    std::vector<size_t> quantised; // the steps > 0
    for (size_t si = 0; si < stepCount; ++si)
        if (steps[si] > 0) quantised.push_back(si);
    const std::vector<uint8_t> first = scoreBlockStarts(full);
    std::vector<uint32_t> runStart;
    for (uint32_t j = 0; j < perView; ++j)
        if (j == 0 || first[j]) runStart.push_back(j);
    const size_t runs = runStart.size();
    runStart.push_back(perView);
    uint32_t longest = 0;
    for (size_t r = 0; r < runs; ++r)
        longest = std::max(longest, runStart[r + 1] - runStart[r]);
    const float* scores = full.scores.data();

    constexpr int kCtx = kScoreContextCount, kSym = kScoreSymbolCount, kKeys = kCtx * kSym;
    constexpr int kLanes = kCountLanes; // interleaved histograms (countInLanes)
    constexpr size_t kFused = 4;        // steps summed in one loop
    const int threads = parallelThreads();
    const size_t qs = quantised.size();
    struct Scratch {
        std::vector<float> column;   // the run's scores, slot-major: longest x views
        std::vector<double> qd;      // per quantised step: one slot's levels (as doubles)
        std::vector<uint32_t> state; // per quantised step and view: the last three |q| (<= kCtx)
        std::vector<uint16_t> keys;  // per view: one slot's ctx * kSym + symbol at one step
        std::vector<uint32_t> hist;  // kLanes x kKeys: one slot's counts
        std::vector<std::vector<uint64_t>> ctxCounts; // per step: kScoreMaxClasses x kCtx x kSym
        std::vector<int> maxClass;                    // per step
        std::vector<Records> records;                 // per step: the records of this worker's runs
    };
    std::vector<Scratch> scratch(static_cast<size_t>(threads));
    for (Scratch& w : scratch) {
        w.column.resize(size_t(longest) * views);
        w.qd.resize(qs * views);
        w.state.resize(qs * views);
        w.keys.resize(views);
        w.hist.assign(size_t(kLanes) * kKeys, 0);
        w.ctxCounts.assign(stepCount, std::vector<uint64_t>(size_t(kScoreMaxClasses) * kKeys, 0));
        w.maxClass.assign(stepCount, 0);
        w.records.resize(stepCount);
    }
    std::vector<std::vector<uint8_t>> slotClass(stepCount, std::vector<uint8_t>(perView, 0));
    // Where each run's records are (worker, first word) and each slot's word count, per step.
    struct RunRecords {
        int worker = 0;
        size_t begin = 0;
    };
    std::vector<std::vector<RunRecords>> runRecords(stepCount, std::vector<RunRecords>(runs));
    std::vector<std::vector<uint16_t>> slotWords(stepCount, std::vector<uint16_t>(perView, 0));
    std::vector<double> stepOf(qs);
    for (size_t s = 0; s < qs; ++s)
        stepOf[s] = steps[quantised[s]];
    const uint32_t viewCount = views;
    parallelFor(
        runs,
        [&](size_t r, int worker) {
            Scratch& w = scratch[size_t(worker)];
            const uint32_t views = viewCount; // a local: the stores below cannot alias it
            const uint32_t j0 = runStart[r], n = runStart[r + 1] - j0;
            // Slot-major copy of the run, so that each slot's passes below run over contiguous
            // views (the quantiser vectorises).
            for (uint32_t v = 0; v < views; ++v) {
                const float* row = scores + size_t(v) * perView + j0;
                for (uint32_t j = 0; j < n; ++j)
                    w.column[size_t(j) * views + v] = row[j];
            }
            std::fill(w.state.begin(), w.state.end(), 0u);
            for (size_t s = 0; s < qs; ++s)
                runRecords[quantised[s]][r] = {worker, w.records[quantised[s]].size()};
            for (uint32_t j = 0; j < n; ++j) {
                const float* col = w.column.data() + size_t(j) * views;
                // The energy and the peak do not depend on the step.
                double energy = 0, peak = 0;
                for (uint32_t v = 0; v < views; ++v) {
                    const double sv = col[v];
                    energy += sv * sv;
                    peak = std::max(peak, std::fabs(sv));
                }
                for (size_t si = 0; si < stepCount; ++si)
                    costs[si].energy[j0 + j] = energy;
                if (qs == 0) continue;
                // quantizeScore(s, step) for every view and step. floor(y) is written as the nearest
                // integer t less one where t > y (the same value for every y, NaN and infinities
                // included): GCC vectorises nearbyint but not floor without -fno-trapping-math.
                for (size_t s = 0; s < qs; ++s) {
                    const double step = stepOf[s];
                    double* qd = w.qd.data() + s * views;
                    for (uint32_t v = 0; v < views; ++v) {
                        const double x = double(col[v]) / step;
                        const double y = std::fabs(x) + kScoreRoundingOffset;
                        const double t = std::nearbyint(y);
                        const double mag = std::min(t > y ? t - 1.0 : t, double(kScoreMaxMagnitude));
                        qd[v] = std::copysign(mag, x);
                    }
                }
                // The squared rounding errors and quantised energies, in view order.
                double qErr[kFused], sumSq[kFused];
                for (size_t s0 = 0; s0 < qs; s0 += kFused) {
                    const int fused = int(std::min(kFused, qs - s0));
                    slotSums(fused, col, w.qd.data() + s0 * views, views, stepOf.data() + s0, qErr, sumSq);
                    for (int f = 0; f < fused; ++f) {
                        const size_t s = s0 + size_t(f), si = quantised[s];
                        const double step = stepOf[s];
                        // |s| / step is monotonic in |s|: the largest score decides the range check;
                        // a non-finite score makes the energy non-finite.
                        if (!std::isfinite(energy) || !(peak / step <= double(kScoreMaxMagnitude)))
                            throw Error("rate-distortion: a score is not finite or more than 2^30 steps of " +
                                        std::to_string(step) + " (the step is too small)");
                        costs[si].qError[j0 + j] = qErr[f];
                        const int cls = scoreClassOf(std::sqrt(sumSq[f] / std::max<uint32_t>(1, views)));
                        slotClass[si][j0 + j] = uint8_t(cls);
                        w.maxClass[si] = std::max(w.maxClass[si], cls);
                        // Contexts (ContextTracker): the last three magnitudes of the block in this view.
                        const double* qd = w.qd.data() + s * views;
                        uint32_t* state = w.state.data() + s * views;
                        uint16_t* keys = w.keys.data();
                        uint32_t maxSym = 0, ctxSeen = 0;
                        for (uint32_t v = 0; v < views; ++v) {
                            const int32_t qv = int32_t(qd[v]);
                            const uint32_t st = state[v];
                            const uint32_t ctx =
                                j == 0 ? uint32_t(kCtx - 1)
                                       : std::min<uint32_t>((st & 255u) + ((st >> 8) & 255u) + (st >> 16),
                                                            uint32_t(kCtx - 2));
                            const uint32_t sym = symbolOf(qv);
                            maxSym = std::max(maxSym, sym);
                            ctxSeen |= 1u << ctx;
                            keys[v] = uint16_t(ctx * kSym + sym);
                            const uint32_t mag =
                                std::min<uint32_t>(uint32_t(qv < 0 ? -qv : qv), uint32_t(kCtx));
                            state[v] = ((st << 8) & 0xffff00u) | mag;
                        }
                        uint32_t* h = w.hist.data();
                        countInLanes(h, kKeys, keys, size_t(views));
                        // The counts of the contexts used, up to the largest symbol, in (ctx, symbol)
                        // order; the histogram is left zero.
                        Records& out = w.records[si];
                        const size_t before = out.size();
                        uint64_t* counts = w.ctxCounts[si].data() + size_t(cls) * kKeys;
                        uint32_t sum[kSym];
                        const size_t symbols = size_t(maxSym) + 1;
                        for (uint32_t seen = ctxSeen; seen; seen &= seen - 1) {
                            const uint32_t ctx = uint32_t(std::countr_zero(seen));
                            uint32_t* h0 = h + size_t(ctx) * kSym;
                            for (size_t sym = 0; sym < symbols; ++sym) {
                                sum[sym] =
                                    h0[sym] + h0[kKeys + sym] + h0[2 * kKeys + sym] + h0[3 * kKeys + sym];
                                h0[sym] = h0[kKeys + sym] = h0[2 * kKeys + sym] = h0[3 * kKeys + sym] = 0;
                            }
                            uint64_t* total = counts + size_t(ctx) * kSym;
                            for (size_t sym = 0; sym < symbols; ++sym)
                                if (sum[sym]) {
                                    appendRecord(out, ctx * kSym + uint32_t(sym), sum[sym]);
                                    total[sym] += sum[sym];
                                }
                        }
                        slotWords[si][j0 + j] = uint16_t(out.size() - before);
                    }
                }
            }
        },
        threads);

    const bool tryPlain = uint64_t(views) * perView < kAlwaysContextsScores;
    for (size_t si = 0; si < stepCount; ++si) {
        const float step = steps[si];
        if (step <= 0) continue;
        ScoreCosts& c = costs[si];
        int classCount = 1;
        for (const Scratch& w : scratch)
            classCount = std::max(classCount, w.maxClass[si] + 1);
        if (perView == 0) classCount = 0;
        // The models with contexts (class * kCtx + ctx) and without (class), as modelScores builds them.
        std::vector<std::vector<uint64_t>> ctxCounts(size_t(classCount) * kCtx,
                                                     std::vector<uint64_t>(kSym, 0));
        std::vector<std::vector<uint64_t>> plainCounts(size_t(classCount), std::vector<uint64_t>(kSym, 0));
        for (const Scratch& w : scratch)
            for (int m = 0; m < classCount * kCtx; ++m)
                for (int sym = 0; sym < kSym; ++sym) {
                    const uint64_t n = w.ctxCounts[si][size_t(m) * kSym + size_t(sym)];
                    ctxCounts[size_t(m)][size_t(sym)] += n;
                    plainCounts[size_t(m / kCtx)][size_t(sym)] += n;
                }
        auto tables = [](const std::vector<std::vector<uint64_t>>& counts, double& modelBytes) {
            std::vector<double> table(counts.size() * kSym);
            modelBytes = 0;
            for (size_t m = 0; m < counts.size(); ++m) {
                const std::vector<uint16_t> freq = scoreFrequencies(counts[m]);
                modelBytes += 2 + 2.0 * double(freq.size());
                for (int sym = 0; sym < kSym; ++sym)
                    table[m * kSym + size_t(sym)] = scoreSymbolBits(freq, sym);
            }
            return table;
        };
        double ctxModelBytes = 0, plainModelBytes = 0;
        const std::vector<double> ctxTable = tables(ctxCounts, ctxModelBytes);
        const std::vector<double> plainTable = tables(plainCounts, plainModelBytes);
        std::vector<double, HugePageAllocator<double>> plainBits(tryPlain ? perView : 0, 0.0);
        const std::vector<uint8_t>& cls = slotClass[si];
        // Each slot's records priced by its class's models, in the order they were counted.
        parallelFor(runs, [&](size_t r, int) {
            const RunRecords where = runRecords[si][r];
            const uint32_t* rec = scratch[size_t(where.worker)].records[si].data() + where.begin;
            for (uint32_t slot = runStart[r]; slot < runStart[r + 1]; ++slot) {
                const size_t k = cls[slot];
                const uint32_t* end = rec + slotWords[si][slot];
                double bits = 0, plain = 0;
                while (rec < end) {
                    const uint32_t key = *rec & kRecordKeyMask;
                    uint32_t count = *rec++ >> kRecordKeyBits;
                    if (count == kRecordCountEscape) count = *rec++;
                    bits += double(count) * ctxTable[k * kKeys + key];
                    if (tryPlain) plain += double(count) * plainTable[k * kSym + key % kSym];
                }
                c.bits[slot] = bits;
                if (tryPlain) plainBits[slot] = plain;
            }
        });
        for (Scratch& w : scratch) {
            w.records[si].clear();
            w.records[si].shrink_to_fit();
        }
        double streamBytes = 0;
        for (double b : c.bits)
            streamBytes += b / 8.0;
        c.modelBytes = ctxModelBytes;
        if (tryPlain) {
            double plainStream = 0;
            for (double b : plainBits)
                plainStream += b / 8.0;
            if (plainStream + plainModelBytes < streamBytes + ctxModelBytes) {
                c.bits = std::move(plainBits);
                c.modelBytes = plainModelBytes;
            }
        }
        c.means = meanCosts(full, meanStepFor(step, int(views)));
    }
    return costs;
}

// Per score slot: its basis row's squared values summed on RGB and on alpha (the share of a score's
// error that lands on each). The same for every candidate: computed once per pack.
struct RowShares {
    std::vector<double> rgb, alpha;
};

RowShares rowShares(const PackModel& full) {
    RowShares r;
    const uint32_t perView = full.scoresPerView;
    r.rgb.assign(perView, 0.0);
    r.alpha.assign(perView, 0.0);
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& m = full.blocks[b];
        const int n = m.valueCount();
        // A block that does not match its k is refused by problemWith.
        if (m.kind != BlockKind::Pca || m.basis.size() != size_t(m.k) * size_t(n) ||
            b >= full.scoreOffset.size() || full.scoreOffset[b] + uint64_t(m.k) > perView)
            continue;
        const bool joint = m.channelCount == 4;
        for (int j = 0; j < m.k; ++j) {
            double rgb = 0, alpha = 0;
            const float* w = m.basis.data() + size_t(j) * size_t(n);
            for (int i = 0; i < n; ++i) {
                const double w2 = double(w[i]) * w[i];
                const int channel = joint ? i % 4 : m.firstChannel;
                (channel < 3 ? rgb : alpha) += w2;
            }
            const uint32_t slot = full.scoreOffset[b] + uint32_t(j);
            r.rgb[slot] = rgb;
            r.alpha[slot] = alpha;
        }
    }
    return r;
}

RdProblem problemWith(const PackModel& full, const RdCostSettings& settings, const ScoreCosts& sc,
                      const RowShares& shares, ProblemScratch& scratch) {
    const uint32_t views = uint32_t(full.viewCount());
    const uint32_t perView = full.scoresPerView;
    const double elem = full.storage == StorageType::Float16 ? 2.0 : 4.0;
    const bool quantized = settings.scoreStep > 0;
    const auto& energy = sc.energy;
    const auto& qError = sc.qError;
    const auto& bits = sc.bits;

    RdProblem p;
    p.steps.resize(full.blocks.size());
    p.rgbGain.resize(full.blocks.size());
    p.rgbValues = double(views) * full.imageWidth * full.imageHeight * 3.0;
    // Fixed bytes: header + table, VIEW, and the six sections' alignment (half a line each).
    p.baseBytes = double(kPackHeaderSize + 6 * kPackSectionEntrySize) + 8.0 * views + 6 * 32.0;
    if (quantized) {
        p.baseBytes += 8 + 8.0 * (views + 1) + sc.modelBytes;
    }
    if (quantized) {
        // Coded means (QMEA): their bytes, and their rounding error, which is in every view.
        const MeanCosts& mc = sc.means;
        p.baseBytes += mc.bytes;
        p.baseError += double(views) * (mc.rgbError + settings.alphaWeight * mc.alphaError);
        p.baseRgbError += double(views) * mc.rgbError;
    }
    const bool compactBlocks = packUsesCompactBlocks(full);
    const bool transformed = settings.quantizedBasis && settings.transformBasis;
    Int8RowCosts rows;
    TransformRowCosts trows;
    if (transformed) {
        trows = transformRowCosts(full, settings.scoreStep);
        p.baseBytes += trows.modelBytes;
    } else if (settings.quantizedBasis) {
        rows = int8RowCosts(full, settings.scoreStep, scratch);
        p.baseBytes += rows.modelBytes;
        if (full.basisAlphaFactor > 1) p.baseBytes += 4; // basisStorage 7's factor
    }
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& m = full.blocks[b];
        const int n = m.valueCount();
        p.baseBytes +=
            double((compactBlocks ? kPackCompactRecordSize : kPackBlockRecordSize) + kPackEigenPairSize);
        if (m.kind != BlockKind::Empty && !quantized) p.baseBytes += elem * n;
        const bool joint = m.channelCount == 4;
        const double tailRgb = joint ? 0.75 : (m.firstChannel < 3 ? 1.0 : 0.0);
        const double tailObj = tailRgb + settings.alphaWeight * (joint ? 0.25 : 1.0 - tailRgb);
        p.baseError += tailObj * m.discardedEnergy;
        p.baseRgbError += tailRgb * m.discardedEnergy;
        if (m.kind != BlockKind::Pca) continue;
        if (m.basis.size() != size_t(m.k) * size_t(n) || full.scoreOffset[b] + uint64_t(m.k) > perView)
            throw Error("rate-distortion: block " + std::to_string(b) + " does not match its k");
        p.steps[b].reserve(size_t(m.k));
        p.rgbGain[b].reserve(size_t(m.k));
        for (int j = 0; j < m.k; ++j) {
            const uint32_t slot = full.scoreOffset[b] + uint32_t(j);
            const double rgb = shares.rgb[slot], alpha = shares.alpha[slot];
            const double kept = energy[slot] - qError[slot]; // error removed by keeping it
            const double obj = rgb + settings.alphaWeight * alpha;
            // Quantised rows: the rounding error e_i of each basis value adds s e_i to every view.
            double basisRgb = 0, basisAlpha = 0;
            if (transformed) {
                basisRgb = trows.rgbError[b][size_t(j)];
                basisAlpha = trows.alphaError[b][size_t(j)];
            } else if (settings.quantizedBasis) {
                basisRgb = rows.rgbError[b][size_t(j)];
                basisAlpha = rows.alphaError[b][size_t(j)];
            }
            RdStep s;
            // int8: the row's scale, class byte and coded values (kBasisStorageInt8Coded).
            // Transform-coded: the step, class byte and coded levels (kBasisStorageTransformCoded).
            const double rowBits = transformed               ? trows.bits[b][size_t(j)]
                                   : settings.quantizedBasis ? rows.bits[b][size_t(j)]
                                                             : 0.0;
            s.bytes = (settings.quantizedBasis ? 5.0 + rowBits / 8.0 : elem * n) +
                      double(kPackEigenValueSize) + (quantized ? 1.0 + bits[slot] / 8.0 : 4.0 * views);
            s.gain = obj * kept - energy[slot] * (basisRgb + settings.alphaWeight * basisAlpha);
            p.steps[b].push_back(s);
            p.rgbGain[b].push_back(rgb * kept - energy[slot] * basisRgb);
            p.baseError += obj * energy[slot];
            p.baseRgbError += rgb * energy[slot];
        }
    }
    return p;
}

} // namespace

RdProblem rdProblem(const PackModel& full, const RdCostSettings& settings) {
    checkProblemInput(full, settings);
    ProblemScratch scratch;
    return problemWith(full, settings, scoreCosts(full, {settings.scoreStep}).front(), rowShares(full),
                       scratch);
}

RdPrediction rdPredict(const RdProblem& problem, const std::vector<int>& k) {
    if (k.size() != problem.steps.size()) throw Error("rate-distortion: k has the wrong number of blocks");
    RdPrediction r;
    r.bytes = problem.baseBytes;
    r.rgbSquaredError = problem.baseRgbError;
    for (size_t b = 0; b < k.size(); ++b) {
        if (k[b] < 0 || size_t(k[b]) > problem.steps[b].size())
            throw Error("rate-distortion: k of block " + std::to_string(b) + " out of range");
        for (int j = 0; j < k[b]; ++j) {
            r.bytes += problem.steps[b][size_t(j)].bytes;
            r.rgbSquaredError -= problem.rgbGain[b][size_t(j)];
        }
    }
    r.rgbSquaredError = std::max(0.0, r.rgbSquaredError);
    r.mse = problem.rgbValues > 0 ? r.rgbSquaredError / problem.rgbValues : 0;
    r.psnr = r.mse > 0 ? 10.0 * std::log10(1.0 / r.mse) : std::numeric_limits<double>::infinity();
    return r;
}

std::vector<float> rdStepCandidates() {
    std::vector<float> steps;
    for (int i = 0; i <= 12 * kRdStepsPerOctave; ++i)
        steps.push_back(float(0.0005 * std::pow(2.0, double(i) / kRdStepsPerOctave)));
    return steps;
}

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// allocateForBytes over sorted segments.
std::vector<int> allocateSegments(const std::vector<RdSegment>& segments, size_t blocks, double budgetBytes) {
    std::vector<int> k(blocks, 0);
    double used = 0;
    for (const RdSegment& s : segments) {
        if (k[size_t(s.block)] != s.kFrom) continue; // an earlier segment of this block did not fit
        if (used + s.bytes <= budgetBytes) {
            used += s.bytes;
            k[size_t(s.block)] = s.kTo;
        }
    }
    return k;
}

// allocateForGain over sorted segments.
std::vector<int> allocateSegmentsForGain(const std::vector<RdSegment>& segments, size_t blocks,
                                         double gainNeeded) {
    std::vector<int> k(blocks, 0);
    double gained = 0;
    for (const RdSegment& s : segments) {
        if (gained >= gainNeeded) break;
        gained += s.gain;
        k[size_t(s.block)] = s.kTo;
    }
    return k;
}

} // namespace

// One candidate's problem and its hull segments, built once.
struct RdPlanner::Cache {
    mutable std::mutex mutex;
    std::vector<std::unique_ptr<const RdProblem>> problems;              // per candidate
    std::vector<std::unique_ptr<const std::vector<RdSegment>>> segments; // per candidate
    std::vector<bool> stepCosted;                                        // per step
    std::unique_ptr<const RowShares> shares;                             // once the first step is costed
};

bool rdTransformBasisDefault() {
    const char* v = std::getenv("EIGENPACK_BASIS_TRANSFORM");
    if (v && *v) return std::string_view(v) != "0";
    return kRdTransformBasisDefault;
}

RdPlanner::RdPlanner(const PackModel& full, std::vector<float> steps, double alphaWeight, bool int8Basis,
                     bool transformBasis)
    : mFull(full), mSteps(steps.empty() ? rdStepCandidates() : std::move(steps)),
      mCache(std::make_unique<Cache>()) {
    for (size_t si = 0; si < mSteps.size(); ++si)
        for (bool int8 : {false, true}) {
            const float step = mSteps[si];
            if (int8 && (!int8Basis || step <= 0)) continue;
            RdCostSettings cs;
            cs.scoreStep = step;
            cs.alphaWeight = alphaWeight;
            cs.quantizedBasis = int8;
            cs.transformBasis = int8 && transformBasis && basisTransformFits(full);
            mCandidates.push_back(cs);
            mStepOf.push_back(si);
        }
    for (const RdCostSettings& c : mCandidates)
        checkProblemInput(full, c);
    mCache->problems.resize(mCandidates.size());
    mCache->segments.resize(mCandidates.size());
    mCache->stepCosted.assign(mSteps.size(), false);
}

RdPlanner::~RdPlanner() = default;

int RdPlanner::stepsCosted() const {
    std::lock_guard lock(mCache->mutex);
    return int(std::count(mCache->stepCosted.begin(), mCache->stepCosted.end(), true));
}

double RdPlanner::ensureSteps(const std::vector<size_t>& steps, int* count, const RdPlanProgress& progress,
                              int progressTotal) const {
    const auto t0 = std::chrono::steady_clock::now();
    std::lock_guard lock(mCache->mutex);
    Cache& cache = *mCache;
    // The steps not costed yet, costed together (one copy of each run serves them all), in
    // batches small enough that their histograms stay a fraction of the scores.
    std::vector<size_t> todo;
    for (size_t si : steps)
        if (!cache.stepCosted[si] && std::find(todo.begin(), todo.end(), si) == todo.end())
            todo.push_back(si);
    if (!todo.empty() && !cache.shares) cache.shares = std::make_unique<const RowShares>(rowShares(mFull));
    constexpr size_t kBatch = 4;
    std::vector<ProblemScratch> scratch(static_cast<size_t>(parallelThreads()));
    for (size_t at = 0; at < todo.size(); at += kBatch) {
        const std::vector<size_t> batch(todo.begin() + ptrdiff_t(at),
                                        todo.begin() + ptrdiff_t(std::min(todo.size(), at + kBatch)));
        std::vector<float> batchSteps;
        for (size_t si : batch)
            batchSteps.push_back(mSteps[si]);
        const std::vector<ScoreCosts> costs = scoreCosts(mFull, batchSteps);
        // A step's score costs serve both of its basis candidates, whose problems are independent.
        std::vector<std::pair<size_t, size_t>> mine; // (candidate, index into batch)
        for (size_t b = 0; b < batch.size(); ++b)
            for (size_t i = 0; i < mCandidates.size(); ++i)
                if (mStepOf[i] == batch[b]) mine.emplace_back(i, b);
        parallelFor(mine.size(), [&](size_t m, int worker) {
            const auto [i, b] = mine[m];
            auto problem = std::make_unique<const RdProblem>(
                problemWith(mFull, mCandidates[i], costs[b], *cache.shares, scratch[size_t(worker)]));
            cache.segments[i] = std::make_unique<const std::vector<RdSegment>>(rdSegments(problem->steps));
            cache.problems[i] = std::move(problem);
        });
        for (size_t si : batch) {
            cache.stepCosted[si] = true;
            if (count) ++*count;
        }
        if (progress)
            progress(int(std::count(cache.stepCosted.begin(), cache.stepCosted.end(), true)), progressTotal);
    }
    return secondsSince(t0);
}

bool RdPlanner::costed(size_t i) const {
    std::lock_guard lock(mCache->mutex);
    return mCache->stepCosted[mStepOf.at(i)];
}

const RdProblem& RdPlanner::problem(size_t i) const {
    ensureSteps({mStepOf.at(i)}, nullptr, {}, 0);
    std::lock_guard lock(mCache->mutex);
    return *mCache->problems[i];
}

namespace {

// allocateForBytes / allocateForGain of a plan's target over a candidate's sorted segments.
std::vector<int> allocateTarget(const RdOptions& o, const RdProblem& p,
                                const std::vector<RdSegment>& segments, size_t blocks, double budget) {
    if (o.target == RdTargetKind::Bytes) return allocateSegments(segments, blocks, budget - p.baseBytes);
    const double targetMse = std::pow(10.0, -o.psnrDb / 10.0);
    return allocateSegmentsForGain(segments, blocks, p.baseError - targetMse * p.rgbValues);
}

} // namespace

RdPlan RdPlanner::plan(const RdOptions& o, const RdPlanProgress& progress) const {
    if (o.target == RdTargetKind::Bytes && !(o.bytes > 0))
        throw Error("rate-distortion: byte budget must be > 0");
    if (o.target == RdTargetKind::Psnr && !std::isfinite(o.psnrDb))
        throw Error("rate-distortion: target PSNR must be finite");
    RdPlan r;
    const size_t blocks = mFull.blocks.size();
    auto allocate = [&](const RdProblem& p, const std::vector<RdSegment>& segments, double budget) {
        return allocateTarget(o, p, segments, blocks, budget);
    };
    // Is candidate a (prediction pa) better than b? Ties go to the lower index, so the result
    // does not depend on the order candidates are tried in.
    auto better = [&](const RdPrediction& pa, size_t a, const RdPrediction& pb, size_t b) {
        if (o.target == RdTargetKind::Bytes) {
            if (pa.psnr != pb.psnr) return pa.psnr > pb.psnr;
            return a < b;
        }
        const bool reaches = pa.psnr >= o.psnrDb - 1e-9, bestReaches = pb.psnr >= o.psnrDb - 1e-9;
        if (reaches != bestReaches) return reaches;
        if (reaches ? pa.bytes != pb.bytes : pa.psnr != pb.psnr)
            return reaches ? pa.bytes < pb.bytes : pa.psnr > pb.psnr;
        return a < b;
    };

    int bestIndex = -1;
    std::vector<int> bestK;
    RdPrediction bestPred;
    std::vector<bool> tried(mSteps.size(), false);
    const bool exhaustive = mSteps.size() <= kRdExhaustiveSteps;
    // Every step, or every kCoarse-th and the last, then the best one's neighbours at half the
    // distance, down to 1.
    constexpr size_t kCoarse = 2 * size_t(kRdStepsPerOctave);
    std::vector<size_t> coarse;
    for (size_t si = 0; si < mSteps.size(); si += exhaustive ? 1 : kCoarse)
        coarse.push_back(si);
    if (coarse.back() != mSteps.size() - 1) coarse.push_back(mSteps.size() - 1);
    std::vector<size_t> distances;
    for (size_t d = kCoarse / 2; d >= 1 && !exhaustive; d /= 2)
        distances.push_back(d);
    // The steps the search costs at most (the progress total): the coarse ones and two per refinement.
    const int searchTotal =
        int(exhaustive ? mSteps.size() : std::min(mSteps.size(), coarse.size() + 2 * distances.size()));
    auto tryStep = [&](const std::vector<size_t>& steps) {
        std::vector<size_t> fresh;
        for (size_t si : steps)
            if (si < mSteps.size() && !tried[si]) fresh.push_back(si);
        if (fresh.empty()) return;
        r.timings.costSeconds += ensureSteps(fresh, &r.timings.stepsCosted, progress, searchTotal);
        const auto t0 = std::chrono::steady_clock::now();
        std::lock_guard lock(mCache->mutex);
        for (size_t si : fresh) {
            tried[si] = true;
            for (size_t i = 0; i < mCandidates.size(); ++i) {
                if (mStepOf[i] != si) continue;
                const RdProblem& p = *mCache->problems[i];
                if (o.target == RdTargetKind::Bytes && p.baseBytes > o.bytes) continue;
                std::vector<int> k = allocate(p, *mCache->segments[i], o.bytes);
                const RdPrediction pred = rdPredict(p, k);
                ++r.timings.candidatesSearched;
                if (bestIndex < 0 || better(pred, i, bestPred, size_t(bestIndex))) {
                    bestIndex = int(i);
                    bestK = std::move(k);
                    bestPred = pred;
                }
            }
        }
        r.timings.searchSeconds += secondsSince(t0);
    };
    tryStep(coarse);
    if (!exhaustive) {
        for (size_t d : distances) {
            if (bestIndex < 0) break;
            const size_t c = mStepOf[size_t(bestIndex)];
            tryStep({c >= d ? c - d : mSteps.size(), c + d});
        }
    }
    if (bestIndex < 0)
        throw Error("rate-distortion: a budget of " + std::to_string(uint64_t(o.bytes)) +
                    " bytes is below the pack with no components (means, records, tables)");
    r.candidate = size_t(bestIndex);
    r.k = std::move(bestK);
    r.scoreStep = mCandidates[r.candidate].scoreStep;
    r.quantizedBasis = mCandidates[r.candidate].quantizedBasis;
    r.predicted = bestPred;
    return r;
}

PackModel RdPlanner::planModel(const RdPlan& plan) const {
    PackModel pack = truncatePack(mFull, plan.k, plan.scoreStep); // quantizeScores in the same pass
    quantizeMeans(pack, meanStepFor(plan.scoreStep, pack.viewCount()));
    if (plan.quantizedBasis) {
        if (plan.candidate < mCandidates.size() && mCandidates[plan.candidate].transformBasis)
            transformQuantizeBasis(pack, plan.scoreStep, basisChannelDifferencesDefault());
        else
            quantizeBasis(pack, plan.scoreStep);
    }
    return pack;
}

RdResult RdPlanner::code(const RdPlan& plan, const RdOptions& o) const {
    if (plan.candidate >= mCandidates.size() || plan.k.size() != mFull.blocks.size())
        throw Error("rate-distortion: the plan is not one of this planner's");
    const RdProblem& problem = this->problem(plan.candidate);
    const std::vector<RdSegment>* segments = nullptr;
    {
        std::lock_guard lock(mCache->mutex);
        segments = mCache->segments[plan.candidate].get();
    }
    RdResult r;
    r.timings = plan.timings;
    std::vector<int> k = plan.k;
    const auto tCode = std::chrono::steady_clock::now();
    double budget = o.bytes;
    for (int attempt = 0;; ++attempt) {
        r.pack = planModel(RdPlan{plan.candidate, k, plan.scoreStep, plan.quantizedBasis, {}, {}});
        r.file = serializePack(r.pack);
        r.bytes = r.file.size();
        ++r.timings.codingAttempts;
        if (o.target != RdTargetKind::Bytes || double(r.bytes) <= o.bytes) break;
        if (attempt == 8)
            throw Error("rate-distortion: could not meet the byte budget of " +
                        std::to_string(uint64_t(o.bytes)));
        // The coder spent more than predicted (its models differ from the full pack's): retry
        // with the excess taken off the budget.
        budget -= (double(r.bytes) - o.bytes) * 1.1 + 64;
        k = allocateTarget(o, problem, *segments, mFull.blocks.size(), budget);
    }
    r.timings.codingSeconds = secondsSince(tCode);
    r.k = std::move(k);
    r.scoreStep = plan.scoreStep;
    r.quantizedBasis = plan.quantizedBasis;
    r.predicted = rdPredict(problem, r.k);
    return r;
}

RdResult RdPlanner::pack(const RdOptions& o, const RdPlanProgress& progress) const {
    return code(plan(o, progress), o);
}

double rdPlanSlope(const RdPlanner& planner, const RdPlan& plan) {
    const RdProblem& problem = planner.problem(plan.candidate);
    if (plan.k.size() != problem.steps.size())
        throw Error("rate-distortion: the plan is not one of this planner's");
    double slope = std::numeric_limits<double>::infinity();
    bool any = false;
    for (const RdSegment& s : rdSegments(problem.steps)) {
        if (s.kTo > plan.k[size_t(s.block)] || !(s.bytes > 0)) continue;
        slope = std::min(slope, s.gain / s.bytes);
        any = true;
    }
    return any ? slope : 0.0;
}

std::vector<int> rdCappedBlocks(const RdPlanner& planner, const RdPlan& plan, int maxK) {
    const PackModel& full = planner.model();
    const RdProblem& problem = planner.problem(plan.candidate);
    const double slope = rdPlanSlope(planner, plan);
    const int views = full.viewCount();
    std::vector<int> capped;
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& m = full.blocks[b];
        if (m.kind != BlockKind::Pca || plan.k[b] != m.k || m.k >= maxK) continue;
        if (m.k >= std::min(m.valueCount(), views)) continue; // the rank bound
        // Rounding leaves a hair of "discarded" energy in a block whose rank was reached.
        if (!(m.discardedEnergy > kRdGrowthTolerance * m.totalEnergy)) continue;
        double cheapest = std::numeric_limits<double>::infinity();
        for (const RdStep& st : problem.steps[b])
            if (st.bytes > 0) cheapest = std::min(cheapest, st.bytes);
        if (!std::isfinite(cheapest) || m.discardedEnergy >= slope * cheapest) capped.push_back(int(b));
    }
    return capped;
}

RdGrownPlan rdPlanGrowing(const ImageSet& images, const BakeSettings& bake, PackModel& full,
                          const std::vector<float>& steps, double alphaWeight, bool int8Basis,
                          bool transformBasis, const RdOptions& options, const RdGrowth& growth,
                          const RdPlanProgress& progress) {
    const RdRegrow regrow = [&](PackModel& pack, const std::vector<int>& blocks, const std::vector<int>& k) {
        regrowBlocks(images, bake, pack, blocks, k);
    };
    return rdPlanGrowing(regrow, full, steps, alphaWeight, int8Basis, transformBasis, options, growth,
                         progress);
}

RdGrownPlan rdPlanGrowing(const RdRegrow& regrow, PackModel& full, const std::vector<float>& steps,
                          double alphaWeight, bool int8Basis, bool transformBasis, const RdOptions& options,
                          const RdGrowth& growth, const RdPlanProgress& progress) {
    RdGrownPlan out;
    auto replan = [&] {
        const auto t0 = std::chrono::steady_clock::now();
        out.planner = std::make_unique<RdPlanner>(full, steps, alphaWeight, int8Basis, transformBasis);
        out.plan = out.planner->plan(options, progress);
        return secondsSince(t0);
    };
    replan();
    if (!growth.enabled) return out;
    const int bound = growth.maxK > 0 ? growth.maxK : std::numeric_limits<int>::max();
    const int views = full.viewCount();
    // Blocks a re-bake could not grow (e.g. a separate-alpha pack's at the RGB rank, whose alpha
    // residual still counts as discarded energy) are not asked again.
    std::vector<char> stuck(full.blocks.size(), 0);
    for (;;) {
        std::vector<int> capped = rdCappedBlocks(*out.planner, out.plan, bound);
        std::erase_if(capped, [&](int b) { return stuck[size_t(b)] != 0; });
        out.stats.cappedLeft = int(capped.size());
        if (capped.empty() || out.stats.rounds >= growth.maxRounds) break;
        std::vector<int> k(capped.size()), kBefore(capped.size());
        int before = 0;
        for (size_t i = 0; i < capped.size(); ++i) {
            const BlockModel& m = full.blocks[size_t(capped[i])];
            before += m.k;
            kBefore[i] = m.k;
            k[i] = std::min({2 * m.k, bound, m.valueCount(), views});
        }
        out.planner.reset(); // it references `full`, which the re-bake changes
        const auto t0 = std::chrono::steady_clock::now();
        regrow(full, capped, k);
        out.stats.bakeSeconds += secondsSince(t0);
        int after = 0;
        for (size_t i = 0; i < capped.size(); ++i) {
            const int grownK = full.blocks[size_t(capped[i])].k;
            after += grownK;
            if (grownK <= kBefore[i]) stuck[size_t(capped[i])] = 1; // no component added
        }
        ++out.stats.rounds;
        out.stats.blocksGrown += int(capped.size());
        out.stats.componentsAdded += after - before;
        out.stats.planSeconds += replan();
    }
    return out;
}

RdResult rateDistortionPack(const PackModel& full, const RdOptions& o) {
    std::vector<float> steps = o.scoreStep < 0 ? rdStepCandidates() : std::vector<float>{o.scoreStep};
    return RdPlanner(full, std::move(steps), o.alphaWeight, o.int8Basis, o.transformBasis).pack(o);
}

} // namespace eigenpack
