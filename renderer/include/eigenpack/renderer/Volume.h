// A scalar volume normalised to [0, 1] through a value window, x fastest, then y, then z.
// World placement: the physical box (dims * spacing) is centred at the origin and scaled so
// its longest side is 1; voxel centres sit at ((i + 0.5) / dims) across the box.
#pragma once

#include "eigenpack/core/Math.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace eigenpack {

enum class VoxelType { UInt8, UInt16, Int16, Float32 };

struct ValueWindow {
    double low = 0;  // maps to 0
    double high = 1; // maps to 1; values outside are clamped
};

struct Volume {
    std::array<int, 3> dims{0, 0, 0};
    std::array<float, 3> spacing{1, 1, 1};
    std::vector<float> data; // dims[0]*dims[1]*dims[2] values in [0, 1]

    VoxelType sourceType = VoxelType::Float32;
    std::array<double, 2> sourceRange{0, 1}; // min / max of the raw values
    ValueWindow window;                      // raw value window applied to get `data`
    std::vector<uint64_t> histogram;         // counts over [window.low, window.high], 256 bins
    std::string name;                        // file stem or phantom name

    size_t voxelCount() const { return size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]); }
    float at(int x, int y, int z) const {
        return data[(size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]) + size_t(x)];
    }
    // World-space extent of the box (longest side 1) and the radius of its bounding sphere.
    Vec3 worldExtent() const;
    float boundingRadius() const;
};

const char* toString(VoxelType t);

} // namespace eigenpack
