#include "eigenpack/core/Quantize.h"

#include "eigenpack/core/ScoreCoding.h" // quantizeScoresInPlace
#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace eigenpack {

float basisRowScale(std::span<const float> row, double eigenvalue, float scoreStep, int32_t maxLevel) {
    // max |w|, NaNs ignored (as std::max(peak, |w|) from 0 ignores them), taken on the bits:
    // non-negative floats order as their bit patterns, and the integer maximum vectorises.
    uint32_t peakBits = 0;
    const float* w = row.data();
    for (size_t i = 0, n = row.size(); i < n; ++i) {
        uint32_t bits;
        std::memcpy(&bits, w + i, sizeof bits);
        bits &= 0x7fffffffu;
        bits &= -uint32_t(bits <= 0x7f800000u); // a NaN counts as 0
        peakBits = std::max(peakBits, bits);
    }
    const float peak = std::bit_cast<float>(peakBits);
    float scale = peak / float(std::clamp(maxLevel, 1, kBasisWideMaxMagnitude));
    if (scoreStep > 0 && eigenvalue > 0)
        scale = std::max(scale, float(double(scoreStep) / std::sqrt(eigenvalue)));
    return scale;
}

void quantizeScores(PackModel& model, float step) {
    if (step == 0) {
        model.scoreStep = 0;
        return;
    }
    quantizeScoresInPlace(model.scores, step); // validates the step
    model.scoreStep = step;
}

float meanStepFor(float scoreStep, int views) {
    return scoreStep > 0 && views > 0 ? float(double(scoreStep) / std::sqrt(double(views))) : 0.0f;
}

void quantizeMeans(PackModel& model, float step) {
    if (step == 0) return;
    if (!(step > 0) || !std::isfinite(step)) throw Error("mean quantisation: step must be > 0 and finite");
    for (BlockModel& b : model.blocks)
        for (float& v : b.mean)
            v = float(std::round(double(v) / double(step)) * double(step));
    model.meanStep = step;
}

void quantizeBasis(PackModel& model, float scoreStep, int32_t maxLevel) {
    if (model.basisAlphaFactor != 1 && !basisAlphaFactorValid(model.basisAlphaFactor))
        throw Error(cat("basis quantisation: alpha factor ", model.basisAlphaFactor, " is not 1, 2, 4 or 8"));
    for (BlockModel& b : model.blocks) {
        const size_t n = size_t(b.valueCount());
        // Joint RGBA rows: alpha F times coarser (basisAlphaLevel); the scale is the row's as before.
        const uint32_t alphaFactor = b.channelCount == 4 ? model.basisAlphaFactor : 1;
        b.basisScale.assign(size_t(b.k), 0.0f);
        for (int j = 0; j < b.k; ++j) {
            float* w = b.basis.data() + size_t(j) * n;
            const double eigenvalue = size_t(j) < b.eigenvalues.size() ? b.eigenvalues[size_t(j)] : 0.0;
            const float scale = basisRowScale(std::span<const float>(w, n), eigenvalue, scoreStep, maxLevel);
            b.basisScale[size_t(j)] = scale;
            for (size_t i = 0; i < n; ++i)
                w[i] =
                    float(i % 4 == 3 ? basisAlphaLevel(w[i], scale, alphaFactor) : basisLevel(w[i], scale)) *
                    scale;
        }
    }
    model.quantizedBasis = true;
    model.transformedBasis = false;
}

} // namespace eigenpack
