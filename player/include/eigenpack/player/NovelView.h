// Novel views from a pack: a direction between the stored views is rebuilt from the bilinear blend
// of the surrounding views' scores (ViewSet::surrounding in core). Each block's reconstruction is
// affine in its scores, so this equals blending the surrounding reconstructions per block -- cheap (one
// view's worth of scores), but still a cross-fade of images, not a re-projection.
#pragma once

#include "eigenpack/player/Image.h"
#include "eigenpack/player/PackModel.h"

#include <array>
#include <span>
#include <vector>

namespace eigenpack {

// The stored views around a direction and bilinear weights summing to 1 (up to 4 views;
// fewer at the elevation ends or for single-row sets).
struct SurroundingViews {
    std::array<int, 4> index{-1, -1, -1, -1};
    std::array<float, 4> weight{0, 0, 0, 0};
    int count = 0;
};

// sum_i weight_i * scores of view index_i (scoresPerView values). Throws Error for a view out of
// range or no views.
std::vector<float> interpolateScores(const PackModel& model, const SurroundingViews& around);

// Rebuilds an image from one view's worth of scores (as reconstructView does for a stored view).
// Throws Error when scores.size() != model.scoresPerView.
void reconstructFromScores(const PackModel& model, std::span<const float> scores, ImageRGBA& out);

} // namespace eigenpack
