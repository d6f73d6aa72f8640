#include "eigenpack/core/Deblock.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>

namespace eigenpack {

namespace {

// Filters the four samples at p[-2 s], p[-s] | p[0], p[s] (stride s floats).
inline void filterEdge(float* q, ptrdiff_t s, const DeblockSettings& d) {
    const float p1 = q[-2 * s], p0 = q[-s], q0 = q[0], q1 = q[s];
    if (std::fabs(q0 - p0) >= d.alpha || std::fabs(p1 - p0) >= d.beta || std::fabs(q1 - q0) >= d.beta) return;
    const float delta = std::clamp(((q0 - p0) * 4.0f + (p1 - q1)) / 8.0f, -d.tc, d.tc);
    q[-s] = p0 + delta;
    q[0] = q0 - delta;
}

} // namespace

void deblockCells(ImageRGBA& image, int cellSize, const DeblockSettings& d) {
    if (cellSize < 1) throw Error("deblock: cell size must be at least 1");
    if (!(d.alpha >= 0) || !(d.beta >= 0) || !(d.tc >= 0)) throw Error("deblock: thresholds must be >= 0");
    const int w = image.width, h = image.height;
    // Vertical borders x = k * cellSize, needing two pixels on each side.
    for (int x = cellSize; x < w; x += cellSize) {
        if (x < 2 || x + 1 >= w) continue;
        for (int y = 0; y < h; ++y)
            for (int c = 0; c < 4; ++c)
                filterEdge(image.pixel(x, y) + c, 4, d);
    }
    const ptrdiff_t row = ptrdiff_t(w) * 4;
    for (int y = cellSize; y < h; y += cellSize) {
        if (y < 2 || y + 1 >= h) continue;
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 4; ++c)
                filterEdge(image.pixel(x, y) + c, row, d);
    }
}

} // namespace eigenpack
