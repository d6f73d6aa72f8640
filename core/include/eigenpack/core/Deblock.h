// A deblocking filter at cell borders: the seam alternative to the thesis' median band
// (Smoothing.h). After H.264's in-loop filter (List et al., "Adaptive deblocking filter", IEEE
// TCSVT 2003) in its normal-strength form: across every interior cell border, where the step
// between the two border pixels is small (below `alpha`: likely an artefact of two eigenspaces
// disagreeing, not an edge of the scene) and both sides are smooth (neighbour differences below
// `beta`), the two border pixels move towards each other by
//     delta = clamp(((q0 - p0) * 4 + (p1 - q1)) / 8, -tc, tc)
// (p1 p0 | q0 q1 the pixels across the border), first across vertical borders, then horizontal.
// Per channel of the premultiplied RGBA; values in [0, 1] units.
#pragma once

#include "eigenpack/player/Image.h"

namespace eigenpack {

struct DeblockSettings {
    float alpha = 0.1f; // largest border step treated as an artefact
    float beta = 0.04f; // largest step inside each side
    float tc = 0.05f;   // largest change per pixel
};

// In place. Throws Error for cellSize < 1 or negative thresholds.
void deblockCells(ImageRGBA& image, int cellSize, const DeblockSettings& settings = {});

} // namespace eigenpack
