// The device side of the streaming GPU bake (CudaBake.h): gathering a band's blocks out of the
// rendered rows. Plain C++ declarations (CudaBake.cpp is compiled by the host compiler). Not a
// public header.
#pragma once

namespace eigenpack::detail {

// A block's rectangle in the band's rows and its channels (BlockModel's geometry).
struct GatherBlock {
    int x = 0, y = 0, width = 0, height = 0, firstChannel = 0, channelCount = 0;
};

// For each of `count` blocks (device array `blocks`, all of `values` = width * height *
// channelCount values) gathers its values of every view from `band` (device: views x rows x
// width x 4 floats) into `out` (device: count x views x values, gatherBlock's layout), with the
// alpha values zeroed when dropAlpha is set and the block holds channel 3. Per block (device
// arrays of count): opaque = 1 when some pixel's alpha (channel 3, whatever the block holds) is
// at or above transparentAlpha in some view (or not a number), squaredNorm = the sum of the
// gathered values' squares (double, summed in view order: deterministic), nonFinite = the count
// of non-finite gathered values or alphas. `partial` is device scratch of count x views doubles.
// Synchronises; throws Error on a failed launch.
void gatherBand(const float* band, int views, int width, int rows, const GatherBlock* blocks, int count,
                int values, bool dropAlpha, float transparentAlpha, float* out, int* opaque,
                double* squaredNorm, int* nonFinite, double* partial);

} // namespace eigenpack::detail
