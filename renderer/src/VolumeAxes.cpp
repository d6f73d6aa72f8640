#include "VolumeAxes.h"

#include "eigenpack/player/Error.h"

#include <cmath>

namespace eigenpack::volumeio {

std::array<AxisSource, 3> axesTowards(const Mat3& dirs, const std::array<SignedAxis, 3>& target,
                                      const std::filesystem::path& file) {
    Mat3 unit{};
    for (int j = 0; j < 3; ++j) {
        const auto& d = dirs[size_t(j)];
        double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!std::isfinite(n) || !(n > 0))
            throw Error(file, "orientation: voxel axis " + std::to_string(j) +
                                  " has a zero or non-finite direction");
        for (int w = 0; w < 3; ++w)
            unit[size_t(j)][size_t(w)] = d[size_t(w)] / n;
    }
    // Assign voxel axis -> world axis, largest |cosine| first.
    std::array<int, 3> worldOf{-1, -1, -1}, signOf{1, 1, 1};
    std::array<bool, 3> usedWorld{};
    for (int round = 0; round < 3; ++round) {
        int bj = -1, bw = -1;
        double best = -1;
        for (int j = 0; j < 3; ++j) {
            if (worldOf[size_t(j)] >= 0) continue;
            for (int w = 0; w < 3; ++w) {
                if (usedWorld[size_t(w)]) continue;
                double c = std::abs(unit[size_t(j)][size_t(w)]);
                if (c > best) best = c, bj = j, bw = w;
            }
        }
        worldOf[size_t(bj)] = bw;
        signOf[size_t(bj)] = unit[size_t(bj)][size_t(bw)] < 0 ? -1 : 1;
        usedWorld[size_t(bw)] = true;
    }
    std::array<AxisSource, 3> map{};
    for (int a = 0; a < 3; ++a) {
        const SignedAxis& t = target[size_t(a)];
        for (int j = 0; j < 3; ++j)
            if (worldOf[size_t(j)] == t.axis) map[size_t(a)] = {j, signOf[size_t(j)] != t.sign};
    }
    return map;
}

void permuteAxes(std::vector<float>& values, std::array<int, 3>& dims, std::array<float, 3>& spacing,
                 const std::array<AxisSource, 3>& map) {
    bool identity = true;
    for (int a = 0; a < 3; ++a)
        identity = identity && map[size_t(a)].source == a && !map[size_t(a)].flip;
    if (identity) return;
    const std::array<int, 3> oldDims = dims;
    const std::array<float, 3> oldSpacing = spacing;
    for (int a = 0; a < 3; ++a) {
        dims[size_t(a)] = oldDims[size_t(map[size_t(a)].source)];
        spacing[size_t(a)] = oldSpacing[size_t(map[size_t(a)].source)];
    }
    const std::array<size_t, 3> stride{1, size_t(oldDims[0]), size_t(oldDims[0]) * size_t(oldDims[1])};
    // Per output axis: where index 0 starts in the input and the step per output index.
    size_t base = 0;
    std::array<long long, 3> step{};
    for (int a = 0; a < 3; ++a) {
        const AxisSource& m = map[size_t(a)];
        const size_t s = stride[size_t(m.source)];
        if (m.flip) {
            base += (size_t(oldDims[size_t(m.source)]) - 1) * s;
            step[size_t(a)] = -(long long)s;
        } else {
            step[size_t(a)] = (long long)s;
        }
    }
    std::vector<float> out(values.size());
    const size_t nx = size_t(dims[0]), ny = size_t(dims[1]), nz = size_t(dims[2]);
    size_t o = 0;
    for (size_t z = 0; z < nz; ++z)
        for (size_t y = 0; y < ny; ++y) {
            long long src = (long long)base + (long long)z * step[2] + (long long)y * step[1];
            for (size_t x = 0; x < nx; ++x, src += step[0])
                out[o++] = values[size_t(src)];
        }
    values = std::move(out);
}

void requireFinite(std::span<const float> values, const std::array<int, 3>& dims,
                   const std::filesystem::path& file) {
    for (size_t i = 0; i < values.size(); ++i) {
        if (std::isfinite(values[i])) continue;
        size_t nx = size_t(dims[0]), ny = size_t(dims[1]);
        throw Error(file, "NaN/Inf value in the data (first at voxel " + std::to_string(i % nx) + "," +
                              std::to_string((i / nx) % ny) + "," + std::to_string(i / (nx * ny)) + ")");
    }
}

} // namespace eigenpack::volumeio
