// Synthetic packs for benchmarks and backend tests (no bake).
#pragma once

#include "eigenpack/player/PackModel.h"

#include <cstdint>

namespace eigenpack {

// A random, reproducible pack for benchmarks (no bake): every cell a Pca block with k
// components, bases orthonormal within each tile-aligned block (Gram-Schmidt of random
// vectors), means and scores random in a plausible range. Scores for `views` views.
PackModel syntheticPackModel(int width, int height, int cellSize, int k, ChannelMode mode, int views,
                             uint64_t seed = 1);

} // namespace eigenpack
