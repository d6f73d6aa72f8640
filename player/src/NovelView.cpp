#include "eigenpack/player/NovelView.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <string>

namespace eigenpack {

std::vector<float> interpolateScores(const PackModel& model, const SurroundingViews& around) {
    if (around.count < 1 || around.count > 4) throw Error("interpolateScores: no surrounding views");
    std::vector<float> out(model.scoresPerView, 0.0f);
    for (int i = 0; i < around.count; ++i) {
        const int v = around.index[size_t(i)];
        if (v < 0 || v >= model.viewCount())
            throw Error("interpolateScores: view " + std::to_string(v) + " out of range");
        const float w = around.weight[size_t(i)];
        const float* s = model.scores.data() + size_t(v) * model.scoresPerView;
        for (uint32_t j = 0; j < model.scoresPerView; ++j)
            out[j] += w * s[j];
    }
    return out;
}

void reconstructFromScores(const PackModel& model, std::span<const float> scores, ImageRGBA& out) {
    if (scores.size() != model.scoresPerView)
        throw Error("reconstructFromScores: " + std::to_string(scores.size()) + " scores, the pack has " +
                    std::to_string(model.scoresPerView) + " per view");
    if (out.width != model.imageWidth || out.height != model.imageHeight)
        out = ImageRGBA(model.imageWidth, model.imageHeight);
    else
        std::fill(out.rgba.begin(), out.rgba.end(), 0.0f);
    std::vector<float> values;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        if (m.kind == BlockKind::Empty) continue;
        const int n = m.valueCount();
        values.assign(m.mean.begin(), m.mean.end());
        for (int j = 0; j < m.k; ++j) {
            const float s = scores[model.scoreOffset[b] + size_t(j)];
            const float* w = m.basis.data() + size_t(j) * size_t(n);
            for (int i = 0; i < n; ++i)
                values[size_t(i)] += s * w[i];
        }
        for (int i = 0; i < n; ++i) {
            const int pixel = i / m.channelCount, channel = m.firstChannel + i % m.channelCount;
            out.pixel(m.x + pixel % m.width, m.y + pixel / m.width)[channel] = values[size_t(i)];
        }
    }
}

} // namespace eigenpack
