// Seam smoothing of reconstructed views: a per-channel median filter that hides the discontinuities
// between cells (each cell has its own eigenspace, so neighbouring cells can disagree at a border).
#pragma once

#include "eigenpack/player/Image.h"

#include <optional>
#include <string_view>

namespace eigenpack {

enum class SeamMode {
    Off,   // leave the image as it is
    Band,  // median only on pixels within `band` px of an interior cell border (the thesis' method)
    Whole, // median over the whole image
};

struct SeamSmoothing {
    SeamMode mode = SeamMode::Off;
    int kernel = 3; // median window side, 3 or 5
    int band = 2;   // px on each side of a cell border (Band mode), >= 1
};

// Filters `image` in place with a kernel x kernel median per channel (R, G, B and A separately, like
// OpenCV medianBlur), borders replicated; every output reads the unfiltered input. The order
// statistic is monotone, so premultiplied pixels stay valid (median R <= median A).
//
// Band mode: cell borders are the interior grid lines x = k * cellSize (0 < k * cellSize < width)
// and likewise in y; the image's outer edge is not a seam. A pixel (x, y) is filtered when x lies in
// [k * cellSize - band, k * cellSize + band) for some interior k, or y does likewise; all other
// pixels are left bit-identical. In other words x % cellSize in [0, band) or
// [cellSize - band, cellSize), except next to the image's left/right (top/bottom) edge where there is
// no neighbouring cell. A band of cellSize / 2 or more covers whole cells.
//
// Parameters are validated in every mode (Off included): throws Error for kernel not in {3, 5},
// band < 1 or cellSize < 1.
void smoothSeams(ImageRGBA& image, int cellSize, const SeamSmoothing& smoothing);

// "off", "band", "whole" (lower case, as toString writes them); nullopt for anything else.
std::optional<SeamMode> seamModeFromName(std::string_view name);
const char* toString(SeamMode mode);

} // namespace eigenpack
