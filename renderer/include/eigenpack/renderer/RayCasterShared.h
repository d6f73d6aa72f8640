// The per-ray work of the ray caster over plain-old-data views, shared by the CPU loop in
// RayCaster.cpp and a future CUDA kernel (everything here is EP_HOST_DEVICE, allocation-free and
// owns nothing: the views point into buffers the RayCaster keeps alive).
//
// Coordinates: "voxel space" has voxel (i, j, k)'s centre at (i + 0.5, j + 0.5, k + 0.5) and the
// volume box at [0, dims]; "sample space" is voxel space minus 0.5, where trilinear weights are the
// fractional parts. The ray parameter t is always in world units (longest volume side = 1).
//
// Rounding: the multiply-adds that fuse are written out (epFma); every other operation rounds on
// its own. The CPU caster compiles this with -ffp-contract=off (renderer/CMakeLists.txt), so the
// compiler fuses nothing else and the scalar reference (marchRay) and the CPU's vectorised loop
// (renderer/src/RayMarchCpu.h) round alike, bit for bit. nvcc fuses on its own (--fmad=true): the
// CUDA caster matches within the tolerance of tests/cuda/RayCasterCuda_test.cpp.
#pragma once

#include "eigenpack/core/Camera.h"
#include "eigenpack/core/HostDevice.h"
#include "eigenpack/core/Math.h"

#include <cstdint>

namespace eigenpack {

// A volume's samples and its placement in the world, held one of three ways (exactly one pointer
// is set): floats, or for integer-quantised volumes (every value k / N for an integer k in [0, N],
// as 8- and 16-bit data under an integer value window are) the integer levels k, with 1 / N.
// Levels interpolate exact integers and scale the result once: the same value as interpolating
// the floats, up to rounding, from half (uint16) or a quarter (uint8) of the bytes. Each is a
// padded copy: one replicated edge voxel on every side, so padded index I = i + 1 and (dims + 2)
// values per axis. With it the trilinear lookup needs no clamping inside the box and still
// repeats the edge voxels (clamp to edge).
struct VolumeView {
    const float* data = nullptr;      // padded voxel (0, 0, 0); x fastest, values clamped to [0, 1]
    const uint16_t* levels = nullptr; // N <= 65535: the levels, laid out as `data`
    const uint8_t* levels8 = nullptr; // N <= 255: the same as bytes (4 readable bytes past the end)
    float levelScale = 0;             // 1 / N for levels and levels8
    int dims[3] = {0, 0, 0};          // unpadded voxel counts
    int strideY = 0, strideZ = 0;     // padded: dims[0] + 2, (dims[0] + 2) * (dims[1] + 2)
    float boxMin[3] = {0, 0, 0};      // world-space corner of the box
    float toVoxel[3] = {1, 1, 1};     // voxel-space units per world unit, per axis
};

// Min-max brick occupancy: a brick covers the sample-space cells whose lower corner lies in
// [b * size, (b + 1) * size) per axis. A brick is empty when every value in its voxels' [min, max]
// maps to zero opacity in the LUT, so every sample in it contributes exactly nothing.
// skip[b] is the chessboard distance (in bricks, clamped at 32) from brick b to the nearest
// non-empty brick: 0 for a non-empty brick; for skip = D > 0 the (2D - 1)^3 bricks centred on b
// are all empty and a ray can jump to the exit of that block at once.
struct BrickView {
    const uint8_t* skip = nullptr; // counts[0] * counts[1] * counts[2], x fastest
    const int* brickOf[3] = {
        nullptr, nullptr, nullptr}; // per axis: padded lower corner I -> brick coordinate (dims + 1 entries)
    int counts[3] = {0, 0, 0};
    int size = 8;
};

// The transfer function tabulated for one sample spacing: entry i holds the premultiplied colour
// and the opacity of one full step for value i / (size - 1) (nearest entry lookup).
struct TfLut {
    const float* rgba = nullptr; // size * 4
    int size = 0;
    float scale = 0; // size - 1
    // When the entries of non-zero opacity are one run [visibleFirst, visibleLast]: its ends
    // (a shortcut for vector code); -1 when there is none or more than one.
    int visibleFirst = -1, visibleLast = -1;
};

// The per-render constants of the marcher.
struct MarchParams {
    float step = 0; // world units between samples
    bool emptySpaceSkipping = true;
    bool earlyTermination = true;
    float terminationAlpha = 0.995f;
    bool shading = false;
    float ambient = 0.3f, diffuse = 0.7f, specular = 0.2f, shininess = 32.0f;
};

struct RaySample {
    float r = 0, g = 0, b = 0, a = 0; // premultiplied
    uint32_t samples = 0;             // trilinear samples taken (skipped ones not counted)
    uint32_t brickLookups = 0;        // empty-space-skipping occupancy lookups
    bool hit = false;                 // the ray crosses the volume box
};

// a * b + c rounded once (an FMA instruction); without an FMA unit (no -mfma), two roundings.
EP_HOST_DEVICE EP_INLINE float epFma(float a, float b, float c) {
#if defined(__CUDA_ARCH__) || defined(__FMA__)
    return fmaf(a, b, c);
#else
    return a * b + c;
#endif
}

EP_HOST_DEVICE EP_INLINE float epMin(float a, float b) {
    return a < b ? a : b;
}
EP_HOST_DEVICE EP_INLINE float epMax(float a, float b) {
    return a > b ? a : b;
}
EP_HOST_DEVICE EP_INLINE float epClamp(float v, float lo, float hi) {
    return epMin(epMax(v, lo), hi);
}

// A per-pixel hash in [0, 1) (lowbias32 by C. Wellons): the same (x, y, seed) always gives the same offset.
EP_HOST_DEVICE EP_INLINE float pixelJitter(uint32_t x, uint32_t y, uint32_t seed) {
    uint32_t h = x * 0x9E3779B9u ^ (y + 0x7F4A7C15u) * 0x85EBCA6Bu ^ seed * 0xC2B2AE35u;
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return float(h >> 8) * (1.0f / 16777216.0f);
}

// Slab test of a voxel-space ray against [0, dims]; returns false when it misses. invD is 1 / d
// per axis (0 where d is 0).
EP_HOST_DEVICE EP_INLINE bool clipToBox(const VolumeView& v, const float o[3], const float d[3],
                                        const float invD[3], float& tNear, float& tFar) {
    tNear = 0.0f;
    tFar = 3.0e38f;
    for (int k = 0; k < 3; ++k) {
        float hi = float(v.dims[k]);
        if (d[k] == 0.0f) {
            if (o[k] < 0.0f || o[k] > hi) return false;
            continue;
        }
        const float inv = invD[k];
        float t0 = (0.0f - o[k]) * inv, t1 = (hi - o[k]) * inv;
        if (t0 > t1) {
            float s = t0;
            t0 = t1;
            t1 = s;
        }
        tNear = epMax(tNear, t0);
        tFar = epMin(tFar, t1);
    }
    return tFar > tNear;
}

// Trilinear interpolation of the corners c[x + 2y + 4z] with weights (fx, fy, fz): x first, then
// y, then z (the order every path uses, so they round alike).
EP_HOST_DEVICE EP_INLINE float lerpCorners(float c000, float c100, float c010, float c110, float c001,
                                           float c101, float c011, float c111, float fx, float fy, float fz) {
    float c00 = epFma(c100 - c000, fx, c000);
    float c10 = epFma(c110 - c010, fx, c010);
    float c01 = epFma(c101 - c001, fx, c001);
    float c11 = epFma(c111 - c011, fx, c011);
    float c0 = epFma(c10 - c00, fy, c00);
    float c1 = epFma(c11 - c01, fy, c01);
    return epFma(c1 - c0, fz, c0);
}

// Trilinear value at padded sample-space corner (ix, iy, iz) with weights (fx, fy, fz).
EP_HOST_DEVICE EP_INLINE float trilinear(const VolumeView& v, int ix, int iy, int iz, float fx, float fy,
                                         float fz) {
    const int sy = v.strideY, sz = v.strideZ, at = iz * sz + iy * sy + ix;
    if (v.levels8) {
        const uint8_t* c = v.levels8 + at;
        return lerpCorners(float(c[0]), float(c[1]), float(c[sy]), float(c[sy + 1]), float(c[sz]),
                           float(c[sz + 1]), float(c[sz + sy]), float(c[sz + sy + 1]), fx, fy, fz) *
               v.levelScale;
    }
    if (v.levels) {
        const uint16_t* c = v.levels + at;
        return lerpCorners(float(c[0]), float(c[1]), float(c[sy]), float(c[sy + 1]), float(c[sz]),
                           float(c[sz + 1]), float(c[sz + sy]), float(c[sz + sy + 1]), fx, fy, fz) *
               v.levelScale;
    }
    const float* c = v.data + at;
    return lerpCorners(c[0], c[1], c[sy], c[sy + 1], c[sz], c[sz + 1], c[sz + sy], c[sz + sy + 1], fx, fy,
                       fz);
}

// Trilinear value at any voxel-space position (clamped to the edge voxels); used off the ray,
// e.g. for gradients, where the position may leave the box.
EP_HOST_DEVICE EP_INLINE float sampleVolume(const VolumeView& v, float px, float py, float pz) {
    const float p[3] = {px, py, pz};
    int i[3];
    float f[3];
    for (int k = 0; k < 3; ++k) {
        float q = epClamp(p[k] + 0.5f, 1.0f, float(v.dims[k])); // padded sample space, edge centres 1 .. dims
        int b = int(q);
        if (b > v.dims[k]) b = v.dims[k];
        i[k] = b;
        f[k] = q - float(b);
    }
    return trilinear(v, i[0], i[1], i[2], f[0], f[1], f[2]);
}

// World-space gradient by central differences of trilinear samples one voxel apart.
EP_HOST_DEVICE EP_INLINE Vec3 volumeGradient(const VolumeView& v, float px, float py, float pz) {
    float gx = sampleVolume(v, px + 1.0f, py, pz) - sampleVolume(v, px - 1.0f, py, pz);
    float gy = sampleVolume(v, px, py + 1.0f, pz) - sampleVolume(v, px, py - 1.0f, pz);
    float gz = sampleVolume(v, px, py, pz + 1.0f) - sampleVolume(v, px, py, pz - 1.0f);
    return {0.5f * gx * v.toVoxel[0], 0.5f * gy * v.toVoxel[1], 0.5f * gz * v.toVoxel[2]};
}

// World t at which the ray leaves the block of bricks within `radius` of brick (bx, by, bz) (the
// outer bricks extend to the box faces). invD is 1 / d per axis (0 where d is 0).
EP_HOST_DEVICE EP_INLINE float brickBlockExit(const BrickView& b, const float o[3], const float d[3],
                                              const float invD[3], const int bc[3], int radius) {
    float t = 3.0e38f;
    for (int k = 0; k < 3; ++k) {
        if (d[k] > 0.0f) {
            int edge = bc[k] + radius + 1; // sample space s = p - 0.5 crosses edge * size
            if (edge < b.counts[k]) t = epMin(t, (float(edge) * float(b.size) + 0.5f - o[k]) * invD[k]);
        } else if (d[k] < 0.0f) {
            int edge = bc[k] - radius;
            if (edge > 0) t = epMin(t, (float(edge) * float(b.size) + 0.5f - o[k]) * invD[k]);
        }
    }
    return t;
}

// The per-ray constants of a march (voxel space, see the top of this file).
struct RaySetup {
    float o[3], d[3];   // voxel-space origin and direction (t stays in world units)
    float invD[3];      // 1 / d per axis, 0 where d is 0
    float tNear, tFar;  // the ray's chord through the box
    int count;          // samples: ceil((tFar - tNear) / step)
    float lastFraction; // the last segment's length in steps, in (0, 1]
    float invStep;
    float jitter;
    float base[3], dStep[3]; // sample i < count - 1 sits at base + dStep * i (padded sample space)
    float light[3];          // headlight, also the view vector
};

// The ray's chord and sample layout; false when it misses the box.
EP_HOST_DEVICE EP_INLINE bool setupRay(const VolumeView& v, const MarchParams& mp, Ray ray, float jitter,
                                       RaySetup& s) {
    s.o[0] = (ray.origin.x - v.boxMin[0]) * v.toVoxel[0];
    s.o[1] = (ray.origin.y - v.boxMin[1]) * v.toVoxel[1];
    s.o[2] = (ray.origin.z - v.boxMin[2]) * v.toVoxel[2];
    s.d[0] = ray.dir.x * v.toVoxel[0];
    s.d[1] = ray.dir.y * v.toVoxel[1];
    s.d[2] = ray.dir.z * v.toVoxel[2];
    for (int k = 0; k < 3; ++k)
        s.invD[k] = s.d[k] != 0.0f ? 1.0f / s.d[k] : 0.0f;
    if (!clipToBox(v, s.o, s.d, s.invD, s.tNear, s.tFar)) return false;
    const float segments = (s.tFar - s.tNear) / mp.step;
    s.count = int(segments) + (segments > float(int(segments)) ? 1 : 0);
    s.lastFraction = segments - float(s.count - 1);
    s.invStep = 1.0f / mp.step;
    s.jitter = jitter;
    const float t0 = s.tNear + jitter * mp.step;
    for (int k = 0; k < 3; ++k) {
        s.base[k] = s.o[k] + s.d[k] * t0 + 0.5f;
        s.dStep[k] = s.d[k] * mp.step;
    }
    s.light[0] = -ray.dir.x;
    s.light[1] = -ray.dir.y;
    s.light[2] = -ray.dir.z;
    return true;
}

// Padded sample-space position q = p + 0.5 of a sample i < count - 1 (inside the box: [0.5, dims + 0.5]).
EP_HOST_DEVICE EP_INLINE void regularSamplePosition(const RaySetup& s, int i, float q[3]) {
    const float fi = float(i);
    q[0] = epFma(s.dStep[0], fi, s.base[0]);
    q[1] = epFma(s.dStep[1], fi, s.base[1]);
    q[2] = epFma(s.dStep[2], fi, s.base[2]);
}

// The same for any sample: the last one sits at `jitter` inside its partial segment.
EP_HOST_DEVICE EP_INLINE void samplePosition(const RaySetup& s, const MarchParams& mp, int i, float q[3]) {
    if (i != s.count - 1) {
        regularSamplePosition(s, i, q);
    } else {
        const float t = s.tNear + (float(i) + s.jitter * s.lastFraction) * mp.step;
        q[0] = s.o[0] + s.d[0] * t + 0.5f;
        q[1] = s.o[1] + s.d[1] * t + 0.5f;
        q[2] = s.o[2] + s.d[2] * t + 0.5f;
    }
}

// The brick holding the trilinear cell whose padded lower corner is (ix, iy, iz): its coordinates
// and its skip distance (0: occupied).
EP_HOST_DEVICE EP_INLINE int brickAt(const BrickView& bricks, int ix, int iy, int iz, int bc[3]) {
    bc[0] = bricks.brickOf[0][ix];
    bc[1] = bricks.brickOf[1][iy];
    bc[2] = bricks.brickOf[2][iz];
    return bricks.skip[(bc[2] * bricks.counts[1] + bc[1]) * bricks.counts[0] + bc[0]];
}

// The first sample index at or past world t, for a march at sample i: always > i and <= count.
EP_HOST_DEVICE EP_INLINE int sampleIndexPast(const RaySetup& s, int i, float t) {
    // t may be brickBlockExit's 3e38 "no face" sentinel (the block reaches the box faces):
    // compare in float first, so the conversion to int only sees (i, count).
    const float n = (t - s.tNear) * s.invStep - s.jitter;
    if (!(n < float(s.count))) return s.count; // the ray leaves the box first (also catches NaN)
    if (n <= float(i)) return i + 1;
    int next = int(n);
    if (float(next) < n) ++next;
    return next;
}

// Empty-space skipping at sample i, whose trilinear lower corner is (ix, iy, iz): returns the
// brick's skip distance (0: occupied) and sets `next` to the first sample index at or past the
// exit of the block of bricks it vouches for (the brick itself when occupied, the empty block
// around it otherwise), always > i and <= count.
EP_HOST_DEVICE EP_INLINE int brickLookup(const BrickView& bricks, const RaySetup& s, int i, int ix, int iy,
                                         int iz, int& next) {
    int bc[3];
    const int distance = brickAt(bricks, ix, iy, iz, bc);
    next =
        sampleIndexPast(s, i, brickBlockExit(bricks, s.o, s.d, s.invD, bc, distance > 0 ? distance - 1 : 0));
    return distance;
}

// Front-to-back compositing of one sample whose LUT entry e (premultiplied colour, opacity) has
// a non-zero opacity; q is its padded sample-space position (for the gradient), `last` marks the
// partial last segment. Returns true once the ray may stop (early termination).
EP_HOST_DEVICE EP_INLINE bool compositeSample(const VolumeView& v, const MarchParams& mp, const RaySetup& s,
                                              const float* e, bool last, float qx, float qy, float qz,
                                              float acc[4]) {
    float sa = e[3];
    float sr = e[0], sg = e[1], sb = e[2];
    if (last && s.lastFraction < 1.0f) {
        // Partial segment: same extinction over a shorter length; colour stays c * alpha.
        float pa = 1.0f - std::pow(1.0f - epMin(sa, 0.9999999f), s.lastFraction);
        float k = pa / sa;
        sr *= k;
        sg *= k;
        sb *= k;
        sa = pa;
    }
    if (mp.shading) {
        // Blinn-Phong with a headlight: the half vector equals the light / view vector.
        Vec3 g = volumeGradient(v, qx - 0.5f, qy - 0.5f, qz - 0.5f);
        float gl = length(g);
        float lit = mp.ambient + mp.diffuse, spec = mp.specular;
        if (gl > 1e-6f) {
            float ndl = std::fabs(g.x * s.light[0] + g.y * s.light[1] + g.z * s.light[2]) / gl;
            lit = mp.ambient + mp.diffuse * ndl;
            spec = mp.specular * std::pow(ndl, mp.shininess);
        }
        sr = sr * lit + sa * spec;
        sg = sg * lit + sa * spec;
        sb = sb * lit + sa * spec;
    }
    const float w = 1.0f - acc[3];
    acc[0] = epFma(w, sr, acc[0]);
    acc[1] = epFma(w, sg, acc[1]);
    acc[2] = epFma(w, sb, acc[2]);
    acc[3] = epFma(w, sa, acc[3]);
    return mp.earlyTermination && acc[3] >= mp.terminationAlpha;
}

// The LUT entry of a trilinear value (data clamped to [0, 1] when padded: no clamp needed).
EP_HOST_DEVICE EP_INLINE const float* lutEntry(const TfLut& lut, float value) {
    return lut.rgba + 4 * int(epFma(value, lut.scale, 0.5f));
}

// March one world-space ray through the volume, front to back (emission-absorption):
//   C += (1 - A) * c_i * alpha_i,  A += (1 - A) * alpha_i,
// with alpha_i the LUT's opacity for one step. Sample i stands for the segment
// [tNear + i * step, tNear + (i + 1) * step) and sits at `jitter` (0.5 = midpoint) inside it;
// the last, partial segment of fraction f gets alpha = 1 - (1 - alpha)^f, so the total optical
// depth matches the chord length exactly. Skipped empty bricks only drop samples whose LUT opacity
// is exactly zero, so skipping leaves the result bit-identical. This is the reference: the CPU
// caster runs a reorganised loop over the same helpers (renderer/src/RayMarchCpu.h) that takes
// the same samples and lookups and gives the same result bit for bit (RenderSettings::referenceMarch).
EP_HOST_DEVICE EP_INLINE RaySample marchRay(const VolumeView& v, const BrickView& bricks, const TfLut& lut,
                                            const MarchParams& mp, Ray ray, float jitter) {
    RaySample out;
    RaySetup s;
    if (!setupRay(v, mp, ray, jitter, s)) return out;
    out.hit = true;
    float acc[4] = {0, 0, 0, 0};
    uint32_t taken = 0, lookups = 0;
    int checkAt = 0; // next sample index whose brick must be looked up
    for (int i = 0; i < s.count; ++i) {
        float q[3];
        samplePosition(s, mp, i, q);
        const int ix = int(q[0]), iy = int(q[1]), iz = int(q[2]);
        if (mp.emptySpaceSkipping && i >= checkAt) {
            ++lookups;
            // Empty: jump past the empty block around this brick. Occupied: no check is needed
            // again until the ray leaves this brick.
            int next;
            const int distance = brickLookup(bricks, s, i, ix, iy, iz, next);
            if (distance > 0) {
                i = next - 1;
                continue;
            }
            checkAt = next;
        }
        const float value = trilinear(v, ix, iy, iz, q[0] - float(ix), q[1] - float(iy), q[2] - float(iz));
        ++taken;
        const float* e = lutEntry(lut, value);
        if (e[3] <= 0.0f) continue;
        if (compositeSample(v, mp, s, e, i == s.count - 1, q[0], q[1], q[2], acc)) break;
    }
    out.r = acc[0];
    out.g = acc[1];
    out.b = acc[2];
    out.a = acc[3];
    out.samples = taken;
    out.brickLookups = lookups;
    return out;
}

} // namespace eigenpack
