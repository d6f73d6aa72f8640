#include "eigenpack/core/Rebudget.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <string>

namespace eigenpack {

PackModel truncatePack(const PackModel& full, const std::vector<int>& k) {
    if (k.size() != full.blocks.size())
        throw Error("truncatePack: " + std::to_string(k.size()) + " k values for " +
                    std::to_string(full.blocks.size()) + " blocks");
    PackModel out;
    out.imageWidth = full.imageWidth;
    out.imageHeight = full.imageHeight;
    out.cellSize = full.cellSize;
    out.channelMode = full.channelMode;
    out.storage = full.storage;
    out.scoreStep = full.scoreStep;
    out.quantizedBasis = full.quantizedBasis;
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
    out.scores.resize(size_t(offset) * size_t(full.viewCount()));
    for (int v = 0; v < full.viewCount(); ++v) {
        const float* src = full.scores.data() + size_t(v) * full.scoresPerView;
        float* dst = out.scores.data() + size_t(v) * out.scoresPerView;
        for (size_t b = 0; b < out.blocks.size(); ++b)
            std::copy_n(src + full.scoreOffset[b], out.blocks[b].k, dst + out.scoreOffset[b]);
    }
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
