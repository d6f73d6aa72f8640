#include "eigenpack/renderer/Volume.h"

#include <algorithm>

namespace eigenpack {

Vec3 Volume::worldExtent() const {
    float px = float(dims[0]) * spacing[0], py = float(dims[1]) * spacing[1],
          pz = float(dims[2]) * spacing[2];
    float m = std::max({px, py, pz});
    if (m <= 0) return {0, 0, 0};
    return {px / m, py / m, pz / m};
}

float Volume::boundingRadius() const {
    return 0.5f * length(worldExtent());
}

const char* toString(VoxelType t) {
    switch (t) {
    case VoxelType::UInt8:
        return "uint8";
    case VoxelType::UInt16:
        return "uint16";
    case VoxelType::Int16:
        return "int16";
    case VoxelType::Float32:
        return "float32";
    }
    return "?";
}

} // namespace eigenpack
