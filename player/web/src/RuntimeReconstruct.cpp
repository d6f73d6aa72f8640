#include "RuntimeReconstruct.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"

#include <algorithm>
#include <vector>

namespace eigenpack::web {
namespace {

// fp16 -> fp32 by table (256 KB, built once): halfToFloat's branches per value dominated the
// loop, and this path has no F16C.
const float* halfTable() {
    static const std::vector<float> table = [] {
        std::vector<float> t(65536);
        for (uint32_t h = 0; h < 65536; ++h)
            t[h] = halfToFloat(uint16_t(h));
        return t;
    }();
    return table.data();
}

// One tile of a block: acc[lane] = row 0 + sum_j s[j] * row j + 1, rows contiguous (16 values each).
template <class Load> void accumulateTile(Load load, size_t tile, int k, const float* s, float* acc) {
    for (int lane = 0; lane < kTileWidth; ++lane)
        acc[lane] = load(tile + size_t(lane));
    for (int j = 0; j < k; ++j) {
        const size_t row = tile + size_t(j + 1) * kTileWidth;
        for (int lane = 0; lane < kTileWidth; ++lane)
            acc[lane] += s[j] * load(row + size_t(lane));
    }
}

// Calls write(pixelIndex * 4 + channel, value) for every value of every block. Accumulation in
// fp32, mean first, then the components in order (CpuSimdReconstructor's order).
template <class Write>
void forEachValue(const RuntimePack& pack, std::span<const float> scores, Write write) {
    if (scores.size() != pack.scoresPerView)
        throw Error("reconstruct: " + std::to_string(scores.size()) + " scores, the pack has " +
                    std::to_string(pack.scoresPerView) + " a view");
    const float* half = halfTable();
    const auto loadHalf = [&](size_t i) { return half[pack.basis16[i]]; };
    const auto loadFloat = [&](size_t i) { return pack.basis32[i]; };
    std::vector<float> values;
    for (const RuntimeBlock& b : pack.blocks) {
        if (b.empty) continue;
        const int n = b.valueCount();
        values.assign(size_t(b.tiles) * kTileWidth, 0.0f);
        const int rows = b.rows();
        const float* s = scores.data() + b.scoreOffset;
        for (int t = 0; t < b.tiles; ++t) {
            const size_t tile = size_t(b.basisOffset) + size_t(t) * size_t(rows) * kTileWidth;
            float* acc = values.data() + size_t(t) * kTileWidth;
            if (pack.storage == StorageType::Float16)
                accumulateTile(loadHalf, tile, b.k, s, acc);
            else
                accumulateTile(loadFloat, tile, b.k, s, acc);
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
