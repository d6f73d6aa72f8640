// Novel views from a pack: a direction between the stored views is rebuilt from the bilinear blend
// of the surrounding views' scores (ViewSet::surrounding). Each block's reconstruction is affine in
// its scores, so this equals blending the surrounding reconstructions per block -- cheap (one
// view's worth of scores), but still a cross-fade of images, not a re-projection.
#pragma once

#include "eigenpack/Image.h"
#include "eigenpack/PackModel.h"
#include "eigenpack/ViewSet.h"

#include <span>
#include <vector>

namespace eigenpack {

// sum_i weight_i * scores of view index_i (scoresPerView values). Throws Error for a view out of
// range or no views.
std::vector<float> interpolateScores(const PackModel& model, const SurroundingViews& around);

// Rebuilds an image from one view's worth of scores (as reconstructView does for a stored view).
// Throws Error when scores.size() != model.scoresPerView.
void reconstructFromScores(const PackModel& model, std::span<const float> scores, ImageRGBA& out);

} // namespace eigenpack
