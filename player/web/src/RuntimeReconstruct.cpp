#include "RuntimeReconstruct.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"

#include <algorithm>
#include <vector>

namespace eigenpack::web {
namespace {

float basisValue(const RuntimePack& pack, size_t i) {
    return pack.storage == StorageType::Float16 ? halfToFloat(pack.basis16[i]) : pack.basis32[i];
}

// Calls write(pixelIndex * 4 + channel, value) for every value of every block: the accumulation
// order (mean first, then components in order, fp32) matches CpuSimdReconstructor's scalar path.
template <class Write>
void forEachValue(const RuntimePack& pack, std::span<const float> scores, Write write) {
    if (scores.size() != pack.scoresPerView)
        throw Error("reconstruct: " + std::to_string(scores.size()) + " scores, the pack has " +
                    std::to_string(pack.scoresPerView) + " a view");
    std::vector<float> values;
    for (const RuntimeBlock& b : pack.blocks) {
        if (b.empty) continue;
        const int n = b.valueCount();
        values.assign(size_t(b.tiles) * kTileWidth, 0.0f);
        const int rows = b.rows();
        const float* s = scores.data() + b.scoreOffset;
        for (int t = 0; t < b.tiles; ++t) {
            const size_t tile = size_t(b.basisOffset) + size_t(t) * size_t(rows) * kTileWidth;
            for (int lane = 0; lane < kTileWidth; ++lane) {
                float acc = basisValue(pack, tile + size_t(lane));
                for (int j = 0; j < b.k; ++j)
                    acc += s[j] * basisValue(pack, tile + size_t(j + 1) * kTileWidth + lane);
                values[size_t(t) * kTileWidth + size_t(lane)] = acc;
            }
        }
        const int cc = b.channelCount;
        for (int i = 0; i < n; ++i) {
            const int p = i / cc, c = i % cc;
            const int x = b.x + p % b.width, y = b.y + p / b.width;
            write((size_t(y) * size_t(pack.imageWidth) + size_t(x)) * 4 + size_t(b.firstChannel + c),
                  values[size_t(i)]);
        }
    }
}

size_t outputValues(const RuntimePack& pack) {
    return size_t(pack.imageWidth) * size_t(pack.imageHeight) * 4;
}

} // namespace

void reconstructRuntime(const RuntimePack& pack, std::span<const float> scores, std::span<float> out) {
    if (out.size() != outputValues(pack)) throw Error("reconstruct: output buffer of the wrong size");
    std::fill(out.begin(), out.end(), 0.0f);
    forEachValue(pack, scores, [&](size_t i, float v) { out[i] = v; });
}

void reconstructRuntimeRgba8(const RuntimePack& pack, std::span<const float> scores, std::span<uint8_t> out) {
    if (out.size() != outputValues(pack)) throw Error("reconstruct: output buffer of the wrong size");
    std::fill(out.begin(), out.end(), uint8_t(0));
    forEachValue(pack, scores, [&](size_t i, float v) {
        out[i] = uint8_t(int(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f));
    });
}

} // namespace eigenpack::web
