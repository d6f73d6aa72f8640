// The per-ray work of the ray caster over plain-old-data views, shared by the CPU loop in
// RayCaster.cpp and a future CUDA kernel (everything here is EP_HOST_DEVICE, allocation-free and
// owns nothing: the views point into buffers the RayCaster keeps alive).
//
// Coordinates: "voxel space" has voxel (i, j, k)'s centre at (i + 0.5, j + 0.5, k + 0.5) and the
// volume box at [0, dims]; "sample space" is voxel space minus 0.5, where trilinear weights are the
// fractional parts. The ray parameter t is always in world units (longest volume side = 1).
#pragma once

#include "eigenpack/core/Camera.h"
#include "eigenpack/core/HostDevice.h"
#include "eigenpack/core/Math.h"

#include <cstdint>

namespace eigenpack {

// A volume's samples and its placement in the world. `data` is a padded copy: one replicated
// edge voxel on every side, so padded index I = i + 1 and (dims + 2) values per axis. With it the
// trilinear lookup needs no clamping inside the box and still repeats the edge voxels (clamp to edge).
struct VolumeView {
    const float* data = nullptr;  // padded voxel (0, 0, 0); x fastest, values clamped to [0, 1]
    int dims[3] = {0, 0, 0};      // unpadded voxel counts
    int strideY = 0, strideZ = 0; // padded: dims[0] + 2, (dims[0] + 2) * (dims[1] + 2)
    float boxMin[3] = {0, 0, 0};  // world-space corner of the box
    float toVoxel[3] = {1, 1, 1}; // voxel-space units per world unit, per axis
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

// Slab test of a voxel-space ray against [0, dims]; returns false when it misses.
EP_HOST_DEVICE EP_INLINE bool clipToBox(const VolumeView& v, const float o[3], const float d[3], float& tNear,
                                        float& tFar) {
    tNear = 0.0f;
    tFar = 3.0e38f;
    for (int k = 0; k < 3; ++k) {
        float hi = float(v.dims[k]);
        if (d[k] == 0.0f) {
            if (o[k] < 0.0f || o[k] > hi) return false;
            continue;
        }
        float inv = 1.0f / d[k];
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

// Trilinear value at padded sample-space corner (ix, iy, iz) with weights (fx, fy, fz).
EP_HOST_DEVICE EP_INLINE float trilinear(const VolumeView& v, int ix, int iy, int iz, float fx, float fy,
                                         float fz) {
    const float* c = v.data + (iz * v.strideZ + iy * v.strideY + ix);
    const int sy = v.strideY, sz = v.strideZ;
    float c00 = c[0] + (c[1] - c[0]) * fx;
    float c10 = c[sy] + (c[sy + 1] - c[sy]) * fx;
    float c01 = c[sz] + (c[sz + 1] - c[sz]) * fx;
    float c11 = c[sz + sy] + (c[sz + sy + 1] - c[sz + sy]) * fx;
    float c0 = c00 + (c10 - c00) * fy;
    float c1 = c01 + (c11 - c01) * fy;
    return c0 + (c1 - c0) * fz;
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

// March one world-space ray through the volume, front to back (emission-absorption):
//   C += (1 - A) * c_i * alpha_i,  A += (1 - A) * alpha_i,
// with alpha_i the LUT's opacity for one step. Sample i stands for the segment
// [tNear + i * step, tNear + (i + 1) * step) and sits at `jitter` (0.5 = midpoint) inside it;
// the last, partial segment of fraction f gets alpha = 1 - (1 - alpha)^f, so the total optical
// depth matches the chord length exactly. Skipped empty bricks only drop samples whose LUT opacity
// is exactly zero, so skipping leaves the result bit-identical.
EP_HOST_DEVICE EP_INLINE RaySample marchRay(const VolumeView& v, const BrickView& bricks, const TfLut& lut,
                                            const MarchParams& mp, Ray ray, float jitter) {
    RaySample out;
    float o[3] = {(ray.origin.x - v.boxMin[0]) * v.toVoxel[0], (ray.origin.y - v.boxMin[1]) * v.toVoxel[1],
                  (ray.origin.z - v.boxMin[2]) * v.toVoxel[2]};
    float d[3] = {ray.dir.x * v.toVoxel[0], ray.dir.y * v.toVoxel[1], ray.dir.z * v.toVoxel[2]};
    float tNear, tFar;
    if (!clipToBox(v, o, d, tNear, tFar)) return out;
    out.hit = true;

    const float segments = (tFar - tNear) / mp.step;
    const int count = int(segments) + (segments > float(int(segments)) ? 1 : 0);
    const float lastFraction = segments - float(count - 1);
    const float invD[3] = {d[0] != 0.0f ? 1.0f / d[0] : 0.0f, d[1] != 0.0f ? 1.0f / d[1] : 0.0f,
                           d[2] != 0.0f ? 1.0f / d[2] : 0.0f};
    const float invStep = 1.0f / mp.step;
    const float lightX = -ray.dir.x, lightY = -ray.dir.y,
                lightZ = -ray.dir.z; // headlight, also the view vector
    float cr = 0, cg = 0, cb = 0, ca = 0;
    uint32_t taken = 0, lookups = 0;

    // Sample i < count - 1 sits at base + dStep * i (voxel space); the last one is placed apart.
    const float t0 = tNear + jitter * mp.step;
    const float base[3] = {o[0] + d[0] * t0 + 0.5f, o[1] + d[1] * t0 + 0.5f,
                           o[2] + d[2] * t0 + 0.5f}; // padded sample space
    const float dStep[3] = {d[0] * mp.step, d[1] * mp.step, d[2] * mp.step};

    int checkAt = 0; // next sample index whose brick must be looked up
    for (int i = 0; i < count; ++i) {
        const bool last = i == count - 1;
        float qx, qy, qz; // padded sample space: q = p + 0.5, inside the box in [0.5, dims + 0.5]
        if (!last) {
            const float fi = float(i);
            qx = base[0] + dStep[0] * fi;
            qy = base[1] + dStep[1] * fi;
            qz = base[2] + dStep[2] * fi;
        } else {
            const float t = tNear + (float(i) + jitter * lastFraction) * mp.step;
            qx = o[0] + d[0] * t + 0.5f;
            qy = o[1] + d[1] * t + 0.5f;
            qz = o[2] + d[2] * t + 0.5f;
        }
        const int ix = int(qx), iy = int(qy), iz = int(qz);
        if (mp.emptySpaceSkipping && i >= checkAt) {
            const int bc[3] = {bricks.brickOf[0][ix], bricks.brickOf[1][iy], bricks.brickOf[2][iz]};
            ++lookups;
            const int distance = bricks.skip[(bc[2] * bricks.counts[1] + bc[1]) * bricks.counts[0] + bc[0]];
            // Empty: jump past the empty block around this brick. Occupied: no check is needed
            // again until the ray leaves this brick. Either way, the first sample index at or past
            // the exit, always moving forward.
            const float tExit = brickBlockExit(bricks, o, d, invD, bc, distance > 0 ? distance - 1 : 0);
            // tExit may be brickBlockExit's 3e38 "no face" sentinel (the block reaches the box
            // faces): compare in float first, so the conversion to int only sees (i, count).
            const float next = (tExit - tNear) * invStep - jitter;
            int ni;
            if (!(next < float(count)))
                ni = count; // the ray leaves the box inside this block (also catches NaN)
            else if (next <= float(i))
                ni = i + 1;
            else {
                ni = int(next);
                if (float(ni) < next) ++ni;
            }
            if (distance > 0) {
                i = ni - 1;
                continue;
            }
            checkAt = ni;
        }
        const float value = trilinear(v, ix, iy, iz, qx - float(ix), qy - float(iy), qz - float(iz));
        ++taken;

        const int li = int(value * lut.scale + 0.5f); // data clamped to [0, 1] when padded
        const float* e = lut.rgba + 4 * li;
        float sa = e[3];
        if (sa <= 0.0f) continue;
        float sr = e[0], sg = e[1], sb = e[2];
        if (last && lastFraction < 1.0f) {
            // Partial segment: same extinction over a shorter length; colour stays c * alpha.
            float pa = 1.0f - std::pow(1.0f - epMin(sa, 0.9999999f), lastFraction);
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
                float ndl = std::fabs(g.x * lightX + g.y * lightY + g.z * lightZ) / gl;
                lit = mp.ambient + mp.diffuse * ndl;
                spec = mp.specular * std::pow(ndl, mp.shininess);
            }
            sr = sr * lit + sa * spec;
            sg = sg * lit + sa * spec;
            sb = sb * lit + sa * spec;
        }
        const float w = 1.0f - ca;
        cr += w * sr;
        cg += w * sg;
        cb += w * sb;
        ca += w * sa;
        if (mp.earlyTermination && ca >= mp.terminationAlpha) break;
    }
    out.r = cr;
    out.g = cg;
    out.b = cb;
    out.a = ca;
    out.samples = taken;
    out.brickLookups = lookups;
    return out;
}

} // namespace eigenpack
