#include "eigenpack/Rebudget.h"

#include <algorithm>
#include <cstddef>

namespace eigenpack {

PackModel rebudget(const PackModel& full, const BudgetSettings& budget) {
    PackModel out;
    out.imageWidth = full.imageWidth;
    out.imageHeight = full.imageHeight;
    out.cellSize = full.cellSize;
    out.channelMode = full.channelMode;
    out.storage = full.storage;
    out.viewAzEl = full.viewAzEl;
    out.blocks.reserve(full.blocks.size());
    out.scoreOffset.resize(full.blocks.size());

    uint32_t offset = 0;
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& src = full.blocks[b];
        BlockModel dst;
        dst.cell = src.cell;
        dst.x = src.x;
        dst.y = src.y;
        dst.width = src.width;
        dst.height = src.height;
        dst.firstChannel = src.firstChannel;
        dst.channelCount = src.channelCount;
        dst.kind = src.kind;
        dst.mean = src.mean;
        dst.totalEnergy = src.totalEnergy;
        dst.discardedEnergy = src.discardedEnergy;
        if (src.kind == BlockKind::Pca) {
            int k = std::min(src.k, chooseK(src.eigenvalues, src.totalEnergy, budget));
            dst.k = k;
            dst.basis.assign(src.basis.begin(), src.basis.begin() + std::ptrdiff_t(k) * src.valueCount());
            dst.eigenvalues.assign(src.eigenvalues.begin(), src.eigenvalues.begin() + k);
            for (int i = k; i < src.k; ++i) dst.discardedEnergy += src.eigenvalues[size_t(i)];
            if (k == 0) dst.kind = BlockKind::Constant; // mean only
        }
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

} // namespace eigenpack
