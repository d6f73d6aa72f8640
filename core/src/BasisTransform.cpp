// Transform-coded basis rows: the writer's side (BasisTransform.h); the decoder is the player's
// BasisTransformer (RowDecoding.cpp).
#include "eigenpack/core/BasisTransform.h"

#include "eigenpack/core/ScoreCoding.h" // kScoreRoundingOffset
#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string_view>

namespace eigenpack {

namespace {

// The exact orthonormal DCT-II matrix of side n, entry [x * n + u].
std::vector<double> exactCosines(int n) {
    std::vector<double> m(size_t(n) * size_t(n));
    for (int x = 0; x < n; ++x)
        for (int u = 0; u < n; ++u)
            m[size_t(x) * size_t(n) + size_t(u)] =
                std::sqrt((u == 0 ? 1.0 : 2.0) / n) *
                std::cos(std::numbers::pi * double(2 * x + 1) * u / (2.0 * n));
    return m;
}

} // namespace

bool basisTransformFits(const PackModel& model) {
    if (model.cellSize > kBasisTransformMaxSide) return false; // the reader checks the header's
    for (const BlockModel& m : model.blocks)
        if (m.kind == BlockKind::Pca &&
            (m.width < 1 || m.height < 1 || m.width > kBasisTransformMaxSide ||
             m.height > kBasisTransformMaxSide || m.channelCount < 1 || m.channelCount > 4))
            return false;
    return true;
}

BasisTransformer basisTransformerOf(const BlockModel& m, bool channelDifferences) {
    return BasisTransformer(m.width, m.height, m.channelCount, channelDifferences);
}

bool basisChannelDifferencesDefault() {
    const char* v = std::getenv("EIGENPACK_BASIS_CHANNELS");
    if (!v || !*v) return kBasisChannelDifferencesDefault;
    return std::string_view(v) != "hadamard";
}

void transformCodedLevels(const BasisTransformer& t, std::span<const double> coeffs, float step,
                          std::span<int32_t> coded) {
    for (size_t i = 0; i < coeffs.size(); ++i)
        coded[i] = transformLevel(coeffs[i], step);
    t.differenceChannels(coded);
}

void forwardBasisTransform(const BasisTransformer& t, std::span<const float> row, std::span<double> coeffs) {
    const size_t w = size_t(t.width()), h = size_t(t.height()), ch = size_t(t.channels()),
                 plane = t.planeSize();
    // Cached per shape: the bake transforms many rows of few shapes.
    thread_local int cachedW = 0, cachedH = 0;
    thread_local std::vector<double> cw, chm;
    if (cachedW != int(w) || cachedH != int(h)) {
        cw = exactCosines(int(w));
        chm = exactCosines(int(h));
        cachedW = int(w);
        cachedH = int(h);
    }
    std::vector<double> x(plane), tmp(plane), c(plane);
    for (size_t p = 0; p < ch; ++p) {
        // The plane's pixel values: channel p, or Hadamard plane p (joint RGBA of basisStorage 6).
        for (size_t i = 0; i < plane; ++i) {
            if (t.hadamard()) {
                double v = 0;
                for (size_t k = 0; k < 4; ++k)
                    v += (std::popcount(k & p) & 1 ? -1.0 : 1.0) * double(row[i * 4 + k]);
                x[i] = 0.5 * v;
            } else {
                x[i] = double(row[i * ch + p]);
            }
        }
        // tmp[y][u] = sum_x Cw[x][u] x[y][x]; c[v][u] = sum_y Ch[y][v] tmp[y][u]
        for (size_t y = 0; y < h; ++y)
            for (size_t u = 0; u < w; ++u) {
                double s = 0;
                for (size_t xx = 0; xx < w; ++xx)
                    s += cw[xx * w + u] * x[y * w + xx];
                tmp[y * w + u] = s;
            }
        for (size_t v = 0; v < h; ++v)
            for (size_t u = 0; u < w; ++u) {
                double s = 0;
                for (size_t y = 0; y < h; ++y)
                    s += chm[y * h + v] * tmp[y * w + u];
                c[v * w + u] = s;
            }
        const std::vector<uint32_t>& scan = t.scan();
        for (size_t s = 0; s < plane; ++s)
            coeffs[p * plane + s] = c[scan[s]];
    }
}

float transformRowStep(std::span<const double> coeffs, double eigenvalue, float scoreStep) {
    double peak = 0;
    for (double c : coeffs)
        peak = std::max(peak, std::fabs(c));
    float step = float(peak / double(kBasisWideMaxMagnitude));
    if (scoreStep > 0 && eigenvalue > 0)
        step = std::max(step, float(double(scoreStep) / std::sqrt(eigenvalue)));
    // float rounding of the peak's step could put the peak's level a hair past the limit
    return step;
}

int32_t transformLevel(double coefficient, float step) {
    if (!(step > 0)) return 0;
    const double q = std::floor(std::fabs(coefficient) / double(step) + kScoreRoundingOffset);
    const double clamped = std::min(q, double(kBasisWideMaxMagnitude));
    return int32_t(coefficient < 0 ? -clamped : clamped);
}

void transformQuantizeBasis(PackModel& model, float scoreStep, bool channelDifferences) {
    if (!basisTransformFits(model))
        throw Error(cat("basis transform: cells of at most ", kBasisTransformMaxSide,
                        " pixels a side and 1 to 4 channels only"));
    for (BlockModel& b : model.blocks) {
        b.basisScale.assign(size_t(b.k), 0.0f);
        if (b.kind != BlockKind::Pca || b.k == 0) continue;
        const BasisTransformer t = basisTransformerOf(b, channelDifferences);
        const size_t n = t.valueCount();
        std::vector<double> coeffs(n);
        std::vector<int32_t> levels(n);
        for (int j = 0; j < b.k; ++j) {
            const std::span<float> row(b.basis.data() + size_t(j) * n, n);
            forwardBasisTransform(t, row, coeffs);
            const double eigenvalue = size_t(j) < b.eigenvalues.size() ? b.eigenvalues[size_t(j)] : 0.0;
            const float step = transformRowStep(coeffs, eigenvalue, scoreStep);
            transformCodedLevels(t, coeffs, step, levels);
            b.basisScale[size_t(j)] = step;
            t.inverse(levels, step, row);
        }
    }
    model.quantizedBasis = true;
    model.transformedBasis = true;
    model.transformChannelDifferences = channelDifferences;
    model.basisAlphaFactor = 1; // transform-coded rows have no coarse alpha (basisStorage 6)
}

bool transformRowLevels(const BasisTransformer& t, std::span<const float> row, float step,
                        std::span<int32_t> levels) {
    const size_t n = t.valueCount();
    std::vector<double> coeffs(n);
    forwardBasisTransform(t, row, coeffs);
    for (size_t i = 0; i < n; ++i) {
        const double q = step > 0 ? std::nearbyint(coeffs[i] / double(step)) : 0.0;
        if (!(std::fabs(q) <= double(kBasisWideMaxMagnitude))) return false;
        levels[i] = int32_t(q);
    }
    t.differenceChannels(levels);
    std::vector<float> back(n);
    t.inverse(levels, step, back);
    return std::equal(back.begin(), back.end(), row.begin());
}

int transformRowClass(std::span<const int32_t> levels) {
    double sumSq = 0;
    for (int32_t v : levels)
        sumSq += double(v) * double(v);
    const double rms = std::sqrt(sumSq / double(std::max<size_t>(1, levels.size())));
    return std::min(kBasisTransformMaxClasses - 1, int(std::floor(2.0 * std::log2(1.0 + rms))));
}

} // namespace eigenpack
