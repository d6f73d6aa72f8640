#include "eigenpack/player/RuntimePack.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace eigenpack {

namespace {

std::string blockMessage(size_t b, const char* what) {
    std::string m = "runtime pack: block ";
    m.append(std::to_string(b)).append(" ").append(what);
    return m;
}

} // namespace

RuntimePack buildRuntimePack(const PackModel& model, StorageType storage) {
    if (model.imageWidth <= 0 || model.imageHeight <= 0 || model.imageWidth > 65535 ||
        model.imageHeight > 65535)
        throw Error("runtime pack: image size must be 1..65535 pixels per side");
    if (model.viewCount() < 1) throw Error("runtime pack: the model has no views");
    if (model.scores.size() < size_t(model.viewCount()) * model.scoresPerView)
        throw Error("runtime pack: the model has fewer scores than views * scoresPerView");
    if (model.scoreOffset.size() != model.blocks.size())
        throw Error("runtime pack: scoreOffset does not have one entry per block");

    RuntimePack rt;
    rt.imageWidth = model.imageWidth;
    rt.imageHeight = model.imageHeight;
    rt.cellSize = model.cellSize;
    rt.channelMode = model.channelMode;
    rt.storage = storage;
    rt.viewCount = model.viewCount();
    rt.scoresPerView = model.scoresPerView;
    rt.scores.assign(model.scores.begin(),
                     model.scores.begin() + ptrdiff_t(size_t(rt.viewCount) * rt.scoresPerView));

    // Coverage: how often each pixel channel is written (must be exactly once to skip the clear).
    std::vector<uint8_t> covered(size_t(model.imageWidth) * size_t(model.imageHeight) * 4, 0);
    bool overlap = false;
    uint64_t basisSize = 0;
    rt.blocks.reserve(model.blocks.size());
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& block = model.blocks[b];
        if (block.width <= 0 || block.height <= 0 || block.x < 0 || block.y < 0 ||
            block.x + block.width > model.imageWidth || block.y + block.height > model.imageHeight)
            throw Error(blockMessage(b, "leaves the image"));
        if (block.channelCount < 1 || block.firstChannel < 0 || block.firstChannel + block.channelCount > 4)
            throw Error(blockMessage(b, "has channels outside RGBA"));
        const size_t n = size_t(block.valueCount());
        const int k = block.kind == BlockKind::Pca ? block.k : 0;
        if (k < 0 || k > 65535) throw Error(blockMessage(b, "has a component count outside 0..65535"));
        if (block.kind != BlockKind::Empty && block.mean.size() != n)
            throw Error(blockMessage(b, "has a mean that does not match its value count"));
        if (block.basis.size() < size_t(k) * n)
            throw Error(blockMessage(b, "has fewer basis values than k * values"));
        if (uint64_t(model.scoreOffset[b]) + uint64_t(k) > model.scoresPerView)
            throw Error(blockMessage(b, "has scores beyond scoresPerView"));
        const size_t tiles = (n + kTileWidth - 1) / kTileWidth;
        if (tiles > 65535) throw Error(blockMessage(b, "is too large for the runtime layout"));

        RuntimeBlock rb;
        rb.basisOffset = uint32_t(basisSize);
        rb.scoreOffset = model.scoreOffset[b];
        rb.k = uint16_t(k);
        rb.empty = block.kind == BlockKind::Empty ? 1 : 0;
        rb.tiles = rb.empty ? 0 : uint16_t(tiles);
        rb.x = uint16_t(block.x);
        rb.y = uint16_t(block.y);
        rb.width = uint16_t(block.width);
        rb.height = uint16_t(block.height);
        rb.firstChannel = uint8_t(block.firstChannel);
        rb.channelCount = uint8_t(block.channelCount);
        basisSize += uint64_t(rb.tiles) * kTileWidth * uint64_t(rb.rows());
        if (basisSize > std::numeric_limits<uint32_t>::max())
            throw Error("runtime pack: the basis is too large for 32-bit offsets");
        rt.maxK = std::max(rt.maxK, k);
        rt.blocks.push_back(rb);
        for (int y = 0; y < block.height; ++y)
            for (int x = 0; x < block.width; ++x)
                for (int c = 0; c < block.channelCount; ++c) {
                    uint8_t& hit =
                        covered[(size_t(block.y + y) * size_t(model.imageWidth) + size_t(block.x + x)) * 4 +
                                size_t(block.firstChannel + c)];
                    overlap = overlap || hit != 0;
                    hit = 1;
                }
    }
    rt.coversImage =
        !overlap && std::all_of(covered.begin(), covered.end(), [](uint8_t h) { return h != 0; });

    if (storage == StorageType::Float16)
        rt.basis16.assign(size_t(basisSize), 0);
    else
        rt.basis32.assign(size_t(basisSize), 0.0f);
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& block = model.blocks[b];
        const RuntimeBlock& rb = rt.blocks[b];
        if (rb.empty) continue;
        const size_t n = size_t(block.valueCount());
        const size_t rows = size_t(rb.rows());
        for (size_t r = 0; r < rows; ++r)
            for (size_t i = 0; i < n; ++i) {
                const size_t at =
                    rb.basisOffset + ((i / kTileWidth) * rows + r) * kTileWidth + i % kTileWidth;
                const float v = r == 0 ? block.mean[i] : block.basis[(r - 1) * n + i];
                if (storage == StorageType::Float16)
                    rt.basis16[at] = floatToHalf(v);
                else
                    rt.basis32[at] = v;
            }
    }
    return rt;
}

} // namespace eigenpack
