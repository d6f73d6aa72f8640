// Reference CPU reconstruction of a view from a pack model: per block,
// value_i = mean_i + sum_j score_j * basis_{j,i} (the PCA reconstruction x ~ mu + W^T s),
// written to the block's pixels and channels. Empty blocks and pixels no block covers are 0.
// Nothing is clamped (the result may leave [0, 1] slightly). This is the plain, clear version the
// SIMD/GPU paths are tested against.
#pragma once

#include "eigenpack/player/Image.h"
#include "eigenpack/player/PackModel.h"

namespace eigenpack {

// Rebuilds view `view` (0 <= view < model.viewCount()) into `out`, resized to the model's image
// size (its buffer is reused when the size already matches). Throws Error for a view out of
// range or a block whose arrays do not match its k / value count. The model is not validated
// further (parsePack and serializePack do that).
void reconstructView(const PackModel& model, int view, ImageRGBA& out);
ImageRGBA reconstructView(const PackModel& model, int view);

} // namespace eigenpack
