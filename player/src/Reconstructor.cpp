#include "eigenpack/player/Reconstructor.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cstdint>
#include <string>

namespace eigenpack {

void reconstructView(const PackModel& model, int view, ImageRGBA& out) {
    if (view < 0 || view >= model.viewCount())
        throw Error(std::string("reconstructView: view ")
                        .append(std::to_string(view))
                        .append(" outside [0, ")
                        .append(std::to_string(model.viewCount()))
                        .append(")"));
    if (out.width != model.imageWidth || out.height != model.imageHeight) {
        try {
            out = ImageRGBA(model.imageWidth, model.imageHeight);
        } catch (const std::exception&) { // bad_alloc, length_error
            throw Error(
                std::string("reconstructView: out of memory for the ")
                    .append(std::to_string(model.imageWidth))
                    .append("x")
                    .append(std::to_string(model.imageHeight))
                    .append(" RGBA float image (")
                    .append(std::to_string(uint64_t(model.imageWidth) * uint64_t(model.imageHeight) * 16))
                    .append(" bytes asked for)"));
        }
    } else {
        std::fill(out.rgba.begin(), out.rgba.end(), 0.0f);
    }
    if (model.scores.size() < (size_t(view) + 1) * model.scoresPerView)
        throw Error(std::string("reconstructView: the model has too few scores for view ")
                        .append(std::to_string(view)));
    const float* viewScores = model.scores.data() + size_t(view) * model.scoresPerView;
    std::vector<float> values; // one block's values, reused
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& block = model.blocks[b];
        if (block.kind == BlockKind::Empty) continue;
        const size_t n = size_t(block.valueCount());
        const size_t k = block.kind == BlockKind::Pca ? size_t(block.k) : 0;
        if (block.mean.size() != n || block.basis.size() < k * n || b >= model.scoreOffset.size() ||
            size_t(model.scoreOffset[b]) + k > model.scoresPerView || block.x < 0 || block.y < 0 ||
            block.x + block.width > out.width || block.y + block.height > out.height ||
            block.firstChannel < 0 || block.firstChannel + block.channelCount > 4)
            throw Error(
                std::string("reconstructView: block ").append(std::to_string(b)).append(" is inconsistent"));

        // Accumulate component by component: each pass is a contiguous axpy over the block
        // (component-major basis), which the compiler vectorises.
        values.assign(block.mean.begin(), block.mean.end());
        const float* scores = viewScores + model.scoreOffset[b];
        for (size_t j = 0; j < k; ++j) {
            const float s = scores[j];
            const float* row = block.basis.data() + j * n;
            for (size_t i = 0; i < n; ++i)
                values[i] += s * row[i];
        }

        // Scatter: value index = (y * width + x) * channelCount + c.
        const size_t channels = size_t(block.channelCount);
        for (int y = 0; y < block.height; ++y) {
            for (int x = 0; x < block.width; ++x) {
                float* pixel = out.pixel(block.x + x, block.y + y) + block.firstChannel;
                const float* v = values.data() + (size_t(y) * size_t(block.width) + size_t(x)) * channels;
                for (size_t c = 0; c < channels; ++c)
                    pixel[c] = v[c];
            }
        }
    }
}

ImageRGBA reconstructView(const PackModel& model, int view) {
    ImageRGBA out;
    reconstructView(model, view, out);
    return out;
}

} // namespace eigenpack
