// Shared by the NIfTI, VTI and DICOM readers: typed decoding, and reordering a volume's voxel axes to a world
// frame (NIfTI, DICOM, VTI): each voxel axis goes to the world axis closest to its direction, flipped where
// it runs backwards, so the copy is the same object in the target frame (no mirroring: a permutation of the
// physical box, not of index labels). Private to eigenpack_renderer.
#pragma once

#include <array>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace eigenpack::volumeio {

using Mat3 = std::array<std::array<double, 3>, 3>;

// For one output axis: the input voxel axis it reads and whether it runs backwards.
struct AxisSource {
    int source = 0;
    bool flip = false;
};

// A world axis and a sign: {1, -1} is "-y".
struct SignedAxis {
    int axis = 0;
    int sign = 1;
};

// `axisDirections[j]` is the world direction of voxel axis j (any length). `target[a]` is the
// world axis (and sign) that output axis a must point along. Greedy on the largest |cosine|, so
// oblique acquisitions go to the nearest axes. Error(file) when a direction is zero or not finite.
std::array<AxisSource, 3> axesTowards(const Mat3& axisDirections, const std::array<SignedAxis, 3>& target,
                                      const std::filesystem::path& file);

// Permutes `values` (x fastest) to the output axes; dims and spacing follow.
void permuteAxes(std::vector<float>& values, std::array<int, 3>& dims, std::array<float, 3>& spacing,
                 const std::array<AxisSource, 3>& map);

// The anatomical frame of the NIfTI and DICOM readers, in RAS world axes: x = left (-R),
// y = superior (+S), z = anterior (+A). Views orbit +y and azimuth 0 looks from +z, so a head
// stands upright facing the first view.
constexpr std::array<SignedAxis, 3> kAnatomicalFromRas{{{0, -1}, {2, 1}, {1, 1}}};

// n values of type T (byte-swapped when `swap`) from unaligned bytes to floats.
template <class T> void decodeAs(const unsigned char* src, size_t n, bool swap, float* dst) {
    for (size_t i = 0; i < n; ++i) {
        unsigned char b[sizeof(T)];
        std::memcpy(b, src + i * sizeof(T), sizeof(T));
        if (swap)
            for (size_t k = 0; k < sizeof(T) / 2; ++k) {
                unsigned char t = b[k];
                b[k] = b[sizeof(T) - 1 - k];
                b[sizeof(T) - 1 - k] = t;
            }
        T v;
        std::memcpy(&v, b, sizeof(T));
        dst[i] = float(v);
    }
}

// Error(file) naming the first NaN / Inf voxel.
void requireFinite(std::span<const float> values, const std::array<int, 3>& dims,
                   const std::filesystem::path& file);

} // namespace eigenpack::volumeio
