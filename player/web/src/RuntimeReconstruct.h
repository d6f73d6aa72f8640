// Scalar reconstruction straight from a RuntimePack and one view's scores: the web player's CPU
// fallback (no WebGL2, or the shader failed to build). CpuSimdReconstructor is x86-only
// (intrinsics) and runs a thread pool, neither of which the wasm build has, so the WebAssembly
// module uses this plain loop over the same tile-major layout instead.
#pragma once

#include "eigenpack/player/RuntimePack.h"

#include <cstdint>
#include <span>

namespace eigenpack::web {

// value = row 0 (the mean) + sum_j scores[block.scoreOffset + j] * row j + 1, per block, written
// to the block's pixels and channels; pixels no block covers are 0. `out` holds imageWidth *
// imageHeight * 4 values, row-major, top row first: float (unclamped, premultiplied) or RGBA8
// (round(clamp(v, 0, 1) * 255), the backends' rule).
void reconstructRuntime(const RuntimePack& pack, std::span<const float> scores, std::span<float> out);
void reconstructRuntimeRgba8(const RuntimePack& pack, std::span<const float> scores, std::span<uint8_t> out);

} // namespace eigenpack::web
