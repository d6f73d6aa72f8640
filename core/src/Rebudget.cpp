#include "eigenpack/core/Rebudget.h"

#include "HugePages.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace eigenpack {

namespace {

// quantizeScore(s, step) * step as quantizeScores stores it (ScoreEncoding.cpp), inlined so the
// copy loop vectorises: the same double operations, and +0 for a zero level as int64_t gives.
inline float quantizedValue(float s, double step) {
    const double v = double(s) / step;
    const double m = std::floor(std::fabs(v) + kScoreRoundingOffset);
    const double q = (v < 0 ? -m : m) + 0.0;
    return float(q * step);
}

} // namespace

PackModel truncatePack(const PackModel& full, const std::vector<int>& k) {
    return truncatePack(full, k, 0.0f);
}

PackModel truncatePack(const PackModel& full, const std::vector<int>& k, float scoreStep) {
    if (k.size() != full.blocks.size())
        throw Error("truncatePack: " + std::to_string(k.size()) + " k values for " +
                    std::to_string(full.blocks.size()) + " blocks");
    if (scoreStep != 0 && (!(scoreStep > 0) || !std::isfinite(scoreStep)))
        throw Error("score quantisation: step must be > 0 and finite");
    PackModel out;
    out.imageWidth = full.imageWidth;
    out.imageHeight = full.imageHeight;
    out.cellSize = full.cellSize;
    out.channelMode = full.channelMode;
    out.storage = full.storage;
    out.scoreStep = scoreStep > 0 ? scoreStep : full.scoreStep;
    out.quantizedBasis = full.quantizedBasis;
    out.transformedBasis = full.transformedBasis;
    out.transformChannelDifferences = full.transformChannelDifferences;
    out.basisAlphaFactor = full.basisAlphaFactor;
    out.meanStep = full.meanStep;
    out.viewAzEl = full.viewAzEl;
    out.viewLayout = full.viewLayout;
    out.viewLayoutSide = full.viewLayoutSide;
    out.blocks.reserve(full.blocks.size());
    out.scoreOffset.resize(full.blocks.size());
    uint32_t offset = 0;
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& src = full.blocks[b];
        if (k[b] < 0 || k[b] > src.k)
            throw Error("truncatePack: block " + std::to_string(b) + ": k = " + std::to_string(k[b]) +
                        " outside [0, " + std::to_string(src.k) + "]");
        BlockModel dst = src;
        dst.k = k[b];
        dst.basis.resize(size_t(dst.k) * size_t(src.valueCount()));
        dst.eigenvalues.resize(size_t(dst.k));
        if (!dst.basisScale.empty()) dst.basisScale.resize(size_t(dst.k));
        for (int i = dst.k; i < src.k; ++i)
            dst.discardedEnergy += src.eigenvalues[size_t(i)];
        if (src.kind == BlockKind::Pca && dst.k == 0) dst.kind = BlockKind::Constant;
        out.scoreOffset[b] = offset;
        offset += uint32_t(dst.k);
        out.blocks.push_back(std::move(dst));
    }
    out.scoresPerView = offset;
    const size_t count = size_t(offset) * size_t(full.viewCount());
    // A fresh allocation's first touch faults page by page, which on a loaded machine (or a VM)
    // costs more than the copy itself: ask for huge pages before the zero fill touches them.
    out.scores.reserve(count);
    adviseHugePages(out.scores.data(), count * sizeof(float));
    out.scores.resize(count);
    const double step = double(scoreStep);
    parallelFor(size_t(full.viewCount()), [&](size_t v, int) {
        const float* src = full.scores.data() + v * full.scoresPerView;
        float* dst = out.scores.data() + v * out.scoresPerView;
        for (size_t b = 0; b < out.blocks.size(); ++b) {
            const float* from = src + full.scoreOffset[b];
            float* to = dst + out.scoreOffset[b];
            const int n = out.blocks[b].k;
            if (step > 0)
                for (int j = 0; j < n; ++j)
                    to[j] = quantizedValue(from[j], step);
            else
                std::copy_n(from, n, to);
        }
    });
    return out;
}

PackModel rebudget(const PackModel& full, const BudgetSettings& budget) {
    std::vector<int> k(full.blocks.size());
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& block = full.blocks[b];
        k[b] = block.kind == BlockKind::Pca
                   ? std::min(block.k, chooseK(block.eigenvalues, block.totalEnergy, budget))
                   : block.k;
    }
    return truncatePack(full, k);
}

} // namespace eigenpack
