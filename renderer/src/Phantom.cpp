#include "eigenpack/renderer/Phantom.h"

#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace eigenpack {

namespace {

// Kak & Slaney (1988), 3D head phantom table: centre, semi-axes, rotation about z, with the
// Yu-Ye-Wang grey levels in place of the original (2.0, -0.98, -0.02, ...) ones.
constexpr std::array<PhantomEllipsoid, 10> kSheppLogan3D{{
    {{0.0f, 0.0f, 0.0f}, {0.69f, 0.92f, 0.9f}, 0.0f, 1.0f},          // a: skull
    {{0.0f, 0.0f, 0.0f}, {0.6624f, 0.874f, 0.88f}, 0.0f, -0.8f},     // b: brain
    {{-0.22f, 0.0f, -0.25f}, {0.41f, 0.16f, 0.21f}, 108.0f, -0.2f},  // c: ventricle
    {{0.22f, 0.0f, -0.25f}, {0.31f, 0.11f, 0.22f}, 72.0f, -0.2f},    // d: ventricle
    {{0.0f, 0.35f, -0.25f}, {0.21f, 0.25f, 0.5f}, 0.0f, 0.2f},       // e
    {{0.0f, 0.1f, -0.25f}, {0.046f, 0.046f, 0.046f}, 0.0f, 0.2f},    // f
    {{-0.08f, -0.65f, -0.25f}, {0.046f, 0.023f, 0.02f}, 0.0f, 0.1f}, // g
    {{0.06f, -0.65f, -0.25f}, {0.046f, 0.023f, 0.02f}, 90.0f, 0.1f}, // h
    {{0.06f, -0.105f, 0.625f}, {0.056f, 0.04f, 0.1f}, 90.0f, 0.2f},  // i
    {{0.0f, 0.1f, 0.625f}, {0.056f, 0.056f, 0.1f}, 0.0f, -0.2f},     // j
}};

// Ellipsoid with its rotation precomputed.
struct Placed {
    PhantomEllipsoid e;
    float c, s;
};

Placed place(const PhantomEllipsoid& e) {
    // Exact 0 / 1 for the unrotated ellipsoids, so mirror-symmetric ones sample symmetrically.
    if (e.rotationDeg == 0.0f) return {e, 1.0f, 0.0f};
    double r = double(e.rotationDeg) * 3.14159265358979323846 / 180.0;
    return {e, float(std::cos(r)), float(std::sin(r))};
}

bool inside(const Placed& p, Vec3 q) {
    Vec3 d = q - p.e.centre;
    // Rotate into the ellipsoid's frame: x' along the direction at rotationDeg from x.
    float xr = d.x * p.c + d.y * p.s;
    float yr = -d.x * p.s + d.y * p.c;
    float u = xr / p.e.semiAxes.x, v = yr / p.e.semiAxes.y, w = d.z / p.e.semiAxes.z;
    return u * u + v * v + w * w <= 1.0f;
}

} // namespace

std::span<const PhantomEllipsoid> sheppLoganEllipsoids() {
    return kSheppLogan3D;
}

float sheppLoganDensity(Vec3 p) {
    float sum = 0;
    for (const auto& e : kSheppLogan3D)
        if (inside(place(e), p)) sum += e.density;
    return sum;
}

Volume sheppLoganPhantom(int size, int supersample) {
    if (size < 8) throw Error("sheppLoganPhantom: size must be >= 8, got " + std::to_string(size));
    if (supersample < 1 || supersample > 8)
        throw Error("sheppLoganPhantom: supersample must be 1..8, got " + std::to_string(supersample));
    volumeio::checkDims({size, size, size}, "sheppLoganPhantom");
    const size_t n = size_t(size);
    std::vector<float> coord(n);
    // Voxel centres, (2i + 1 - n) / n: exactly negated under i -> n - 1 - i.
    for (size_t i = 0; i < n; ++i)
        coord[i] = float(2 * long(i) + 1 - long(n)) / float(n);
    auto indexRange = [&](float lo, float hi) {
        // coord[i] = (2i + 1 - n) / n  =>  i = (x n + n - 1) / 2; pad one voxel for rounding.
        long a = long(std::floor((lo * float(n) + float(n) - 1.0f) * 0.5f)) - 1;
        long b = long(std::ceil((hi * float(n) + float(n) - 1.0f) * 0.5f)) + 1;
        return std::array<size_t, 2>{size_t(std::clamp(a, 0L, long(n) - 1)),
                                     size_t(std::clamp(b, 0L, long(n) - 1))};
    };

    // Sub-sample offsets inside a voxel (width 2/n), symmetric so mirror symmetry is kept.
    std::vector<float> offsets;
    for (int j = 0; j < supersample; ++j)
        offsets.push_back((-1.0f + float(2 * j + 1) / float(supersample)) / float(n));
    const float weight = 1.0f / float(supersample * supersample * supersample);

    std::vector<float> values(n * n * n, 0.0f);
    for (const auto& e : kSheppLogan3D) {
        Placed p = place(e);
        // Axis-aligned half extents of the ellipsoid rotated about z.
        float ex = std::sqrt(std::pow(e.semiAxes.x * p.c, 2.0f) + std::pow(e.semiAxes.y * p.s, 2.0f));
        float ey = std::sqrt(std::pow(e.semiAxes.x * p.s, 2.0f) + std::pow(e.semiAxes.y * p.c, 2.0f));
        float ez = e.semiAxes.z;
        auto [x0, x1] = indexRange(e.centre.x - ex, e.centre.x + ex);
        auto [y0, y1] = indexRange(e.centre.y - ey, e.centre.y + ey);
        auto [z0, z1] = indexRange(e.centre.z - ez, e.centre.z + ez);
        for (size_t z = z0; z <= z1; ++z)
            for (size_t y = y0; y <= y1; ++y) {
                float* row = values.data() + (z * n + y) * n;
                for (size_t x = x0; x <= x1; ++x) {
                    if (supersample == 1) {
                        if (inside(p, {coord[x], coord[y], coord[z]})) row[x] += e.density;
                        continue;
                    }
                    int hits = 0;
                    for (float oz : offsets)
                        for (float oy : offsets)
                            for (float ox : offsets)
                                hits += inside(p, {coord[x] + ox, coord[y] + oy, coord[z] + oz});
                    row[x] += e.density * weight * float(hits);
                }
            }
    }
    VolumeLoadOptions options;
    options.window = ValueWindow{0.0, 1.0};
    return volumeio::volumeFromOwnedValues(std::move(values), {size, size, size}, {1, 1, 1},
                                           VoxelType::Float32, options, "shepp_logan");
}

} // namespace eigenpack
