// The CPU's ray march: marchRay's image (RayCasterShared.h) bit for bit, in a loop shaped for a CPU.
//
// marchRay looks up the brick of a sample, samples up to the brick's exit, looks up the next one,
// and so on: a few samples between lookups, and each lookup waits on the one before (sample
// position -> brick -> exit -> next sample index), about 100 cycles. Here a lookup at a sample's
// position decides every jump through empty space exactly as marchRay's do; from an occupied
// brick the ray then walks the brick grid incrementally (3D DDA: the next brick is a neighbour
// across the nearest face), a few cycles a brick, until it enters an empty brick, and all samples
// up to there are taken in one loop. Near the end of such a run the next sample's own lookup
// decides again, so a sample is skipped only by a lookup at a sample position inside empty space,
// as in marchRay; the walk may only take a few more samples (of zero opacity) near brick faces
// than marchRay does. Samples of zero opacity add exactly nothing, so the image is the same.
// With AVX-512 the run takes 16 consecutive samples at once (gathered corners, the trilinear
// weights and the LUT opacity as vectors, the same fused multiply-adds as the scalar code), and
// only samples of non-zero opacity are composited, in order, by the shared scalar code.
#pragma once

#include "eigenpack/renderer/RayCasterShared.h"

#include <algorithm>
#include <cmath>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace eigenpack::detail {

// Samples [i0, i1) of the ray, all before the last one and none in an empty brick: the index of
// the sample that terminated the ray, or -1.
inline int marchRunScalar(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s,
                          int i0, int i1, float acc[4]) {
    for (int i = i0; i < i1; ++i) {
        float q[3];
        regularSamplePosition(s, i, q);
        const int ix = int(q[0]), iy = int(q[1]), iz = int(q[2]);
        const float value = trilinear(v, ix, iy, iz, q[0] - float(ix), q[1] - float(iy), q[2] - float(iz));
        const float* e = lutEntry(lut, value);
        if (e[3] <= 0.0f) continue;
        if (compositeSample(v, mp, s, e, false, q[0], q[1], q[2], acc)) return i;
    }
    return -1;
}

#if defined(__AVX512F__)
// lerpCorners (RayCasterShared.h) on 16 lanes.
inline __m512 lerpCorners16(__m512 c000, __m512 c100, __m512 c010, __m512 c110, __m512 c001, __m512 c101,
                            __m512 c011, __m512 c111, __m512 fx, __m512 fy, __m512 fz) {
    const __m512 c00 = _mm512_fmadd_ps(_mm512_sub_ps(c100, c000), fx, c000);
    const __m512 c10 = _mm512_fmadd_ps(_mm512_sub_ps(c110, c010), fx, c010);
    const __m512 c01 = _mm512_fmadd_ps(_mm512_sub_ps(c101, c001), fx, c001);
    const __m512 c11 = _mm512_fmadd_ps(_mm512_sub_ps(c111, c011), fx, c011);
    const __m512 c0 = _mm512_fmadd_ps(_mm512_sub_ps(c10, c00), fy, c00);
    const __m512 c1 = _mm512_fmadd_ps(_mm512_sub_ps(c11, c01), fy, c01);
    return _mm512_fmadd_ps(_mm512_sub_ps(c1, c0), fz, c0);
}

// marchRunScalar, 16 samples per step. Lane k of step i is sample i + k: its position, corners,
// weights and LUT index are computed by the same operations as the scalar code's, in the same
// order, so every value is the same float.
inline int marchRunAvx512(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s,
                          int i0, int i1, float acc[4]) {
    const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const __m512 baseX = _mm512_set1_ps(s.base[0]), baseY = _mm512_set1_ps(s.base[1]),
                 baseZ = _mm512_set1_ps(s.base[2]);
    const __m512 stepX = _mm512_set1_ps(s.dStep[0]), stepY = _mm512_set1_ps(s.dStep[1]),
                 stepZ = _mm512_set1_ps(s.dStep[2]);
    const __m512i strideY = _mm512_set1_epi32(v.strideY), strideZ = _mm512_set1_epi32(v.strideZ);
    const __m512 scale = _mm512_set1_ps(lut.scale), half = _mm512_set1_ps(0.5f), zero = _mm512_setzero_ps();
    const __m512i visibleFirst = _mm512_set1_epi32(lut.visibleFirst),
                  visibleLast = _mm512_set1_epi32(lut.visibleLast);
    const float* c = v.data;
    const uint16_t* levels = v.levels;
    const uint8_t* quads = v.quads;
#if defined(__AVX512VBMI__)
    // Byte 16 c + s of plane h = byte 4 h + c of sample s's quad pair (bytes 8 s .. 8 s + 7 of g0:g1).
    alignas(64) uint8_t planes[2][64];
    for (int h = 0; h < 2; ++h)
        for (int c = 0; c < 4; ++c)
            for (int smp = 0; smp < 16; ++smp)
                planes[h][16 * c + smp] = uint8_t(8 * smp + 4 * h + c);
    const __m512i quadPlanes0 = _mm512_load_si512(planes[0]), quadPlanes1 = _mm512_load_si512(planes[1]);
#endif
    const __m512 levelScale = _mm512_set1_ps(v.levelScale);
    const int sy = v.strideY, sz = v.strideZ;
    for (int i = i0; i < i1; i += 16) {
        const int n = i1 - i;
        const __mmask16 m = n >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << n) - 1u);
        const __m512 fi = _mm512_cvtepi32_ps(_mm512_add_epi32(_mm512_set1_epi32(i), lane));
        const __m512 qx = _mm512_fmadd_ps(stepX, fi, baseX), qy = _mm512_fmadd_ps(stepY, fi, baseY),
                     qz = _mm512_fmadd_ps(stepZ, fi, baseZ);
        const __m512i ix = _mm512_cvttps_epi32(qx), iy = _mm512_cvttps_epi32(qy),
                      iz = _mm512_cvttps_epi32(qz);
        const __m512 fx = _mm512_sub_ps(qx, _mm512_cvtepi32_ps(ix)),
                     fy = _mm512_sub_ps(qy, _mm512_cvtepi32_ps(iy)),
                     fz = _mm512_sub_ps(qz, _mm512_cvtepi32_ps(iz));
        const __m512i at = _mm512_add_epi32(
            _mm512_add_epi32(_mm512_mullo_epi32(iz, strideZ), _mm512_mullo_epi32(iy, strideY)), ix);
        __m512 value;
        if (quads) {
            // One 64-bit gather reads a cell's 8 corners (8-bit quads): two for 16 samples.
            const __m512i g0 = _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), __mmask8(m),
                                                           _mm512_castsi512_si256(at), quads, 4);
            const __m512i g1 = _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), __mmask8(m >> 8),
                                                           _mm512_extracti64x4_epi64(at, 1), quads, 4);
            __m512 corner[8]; // c000 c010 c001 c011 c100 c110 c101 c111: the bytes of a quad pair
#if defined(__AVX512VBMI__)
            // Bytes to planes: 128-bit lane k of p[h] holds corner 4 h + k of the 16 samples.
            const __m512i p0 = _mm512_permutex2var_epi8(g0, quadPlanes0, g1);
            const __m512i p1 = _mm512_permutex2var_epi8(g0, quadPlanes1, g1);
            corner[0] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_castsi512_si128(p0)));
            corner[1] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(p0, 1)));
            corner[2] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(p0, 2)));
            corner[3] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(p0, 3)));
            corner[4] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_castsi512_si128(p1)));
            corner[5] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(p1, 1)));
            corner[6] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(p1, 2)));
            corner[7] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(p1, 3)));
#else
            const __m512i byte = _mm512_set1_epi64(0xFF);
            for (int k = 0; k < 8; ++k) {
                const __m256i lo =
                    _mm512_cvtepi64_epi32(_mm512_and_si512(_mm512_srli_epi64(g0, unsigned(8 * k)), byte));
                const __m256i hi =
                    _mm512_cvtepi64_epi32(_mm512_and_si512(_mm512_srli_epi64(g1, unsigned(8 * k)), byte));
                corner[k] = _mm512_cvtepi32_ps(_mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1));
            }
#endif
            value = _mm512_mul_ps(lerpCorners16(corner[0], corner[4], corner[1], corner[5], corner[2],
                                                corner[6], corner[3], corner[7], fx, fy, fz),
                                  levelScale);
        } else if (levels) {
            // One 32-bit gather reads a row's two x neighbours (levels are 16-bit): 4 rows, 8 corners.
            const __m512i low = _mm512_set1_epi32(0xFFFF);
            const __m512i r00 = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, at, levels, 2);
            const __m512i r10 = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, at, levels + sy, 2);
            const __m512i r01 = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, at, levels + sz, 2);
            const __m512i r11 =
                _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, at, levels + sz + sy, 2);
            const __m512 c000 = _mm512_cvtepi32_ps(_mm512_and_si512(r00, low));
            const __m512 c100 = _mm512_cvtepi32_ps(_mm512_srli_epi32(r00, 16));
            const __m512 c010 = _mm512_cvtepi32_ps(_mm512_and_si512(r10, low));
            const __m512 c110 = _mm512_cvtepi32_ps(_mm512_srli_epi32(r10, 16));
            const __m512 c001 = _mm512_cvtepi32_ps(_mm512_and_si512(r01, low));
            const __m512 c101 = _mm512_cvtepi32_ps(_mm512_srli_epi32(r01, 16));
            const __m512 c011 = _mm512_cvtepi32_ps(_mm512_and_si512(r11, low));
            const __m512 c111 = _mm512_cvtepi32_ps(_mm512_srli_epi32(r11, 16));
            value = _mm512_mul_ps(lerpCorners16(c000, c100, c010, c110, c001, c101, c011, c111, fx, fy, fz),
                                  levelScale);
        } else {
            const __m512 c000 = _mm512_mask_i32gather_ps(zero, m, at, c, 4);
            const __m512 c100 = _mm512_mask_i32gather_ps(zero, m, at, c + 1, 4);
            const __m512 c010 = _mm512_mask_i32gather_ps(zero, m, at, c + sy, 4);
            const __m512 c110 = _mm512_mask_i32gather_ps(zero, m, at, c + sy + 1, 4);
            const __m512 c001 = _mm512_mask_i32gather_ps(zero, m, at, c + sz, 4);
            const __m512 c101 = _mm512_mask_i32gather_ps(zero, m, at, c + sz + 1, 4);
            const __m512 c011 = _mm512_mask_i32gather_ps(zero, m, at, c + sz + sy, 4);
            const __m512 c111 = _mm512_mask_i32gather_ps(zero, m, at, c + sz + sy + 1, 4);
            value = lerpCorners16(c000, c100, c010, c110, c001, c101, c011, c111, fx, fy, fz);
        }
        const __m512i entry = _mm512_cvttps_epi32(_mm512_fmadd_ps(value, scale, half));
        // Composited: !(opacity <= 0), as the scalar loop's `continue` reads; where the LUT's
        // non-zero opacities are one run of entries, a range test says the same.
        __mmask16 visible;
        if (lut.visibleFirst >= 0) {
            visible = _mm512_mask_cmp_epi32_mask(m, entry, visibleFirst, _MM_CMPINT_NLT) &
                      _mm512_cmp_epi32_mask(entry, visibleLast, _MM_CMPINT_LE);
        } else {
            const __m512 alpha =
                _mm512_mask_i32gather_ps(zero, m, _mm512_slli_epi32(entry, 2), lut.rgba + 3, 4);
            visible = _mm512_mask_cmp_ps_mask(m, alpha, zero, _CMP_NLE_UQ);
        }
        if (!visible) continue;
        alignas(64) int entries[16];
        alignas(64) float px[16], py[16], pz[16];
        _mm512_store_si512(entries, entry);
        _mm512_store_ps(px, qx); // for the gradient when shading
        _mm512_store_ps(py, qy);
        _mm512_store_ps(pz, qz);
        do {
            const int k = __builtin_ctz(unsigned(visible));
            visible = __mmask16(visible & (visible - 1));
            const float* e = lut.rgba + 4 * entries[k];
            if (compositeSample(v, mp, s, e, false, px[k], py[k], pz[k], acc)) return i + k;
        } while (visible);
    }
    return -1;
}
#endif

inline int marchRun(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s, int i0,
                    int i1, float acc[4]) {
#if defined(__AVX512F__)
    return marchRunAvx512(v, lut, mp, s, i0, i1, acc);
#else
    return marchRunScalar(v, lut, mp, s, i0, i1, acc);
#endif
}

// brickBlockExit, and the axis of the face it found (unchanged when none: kNoFace).
inline float blockExitAxis(const BrickView& b, const RaySetup& s, const int bc[3], int radius, int& axis) {
    float t = 3.0e38f;
    for (int k = 0; k < 3; ++k) {
        float tk = 3.0e38f;
        if (s.d[k] > 0.0f) {
            const int edge = bc[k] + radius + 1;
            if (edge < b.counts[k]) tk = (float(edge) * float(b.size) + 0.5f - s.o[k]) * s.invD[k];
        } else if (s.d[k] < 0.0f) {
            const int edge = bc[k] - radius;
            if (edge > 0) tk = (float(edge) * float(b.size) + 0.5f - s.o[k]) * s.invD[k];
        }
        if (tk < t) {
            t = tk;
            axis = k;
        }
    }
    return t;
}

// The skip distance and brick of sample i (its position as marchRay computes it).
inline int brickOfSample(const BrickView& bricks, const MarchParams& mp, const RaySetup& s, int i,
                         int bc[3]) {
    float q[3];
    samplePosition(s, mp, i, q);
    return brickAt(bricks, int(q[0]), int(q[1]), int(q[2]), bc);
}

// Takes samples [i0, end) (end <= count; the last sample when end == count); true when the ray
// terminated. `taken` counts the samples up to the terminating one.
inline bool marchSpan(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s, int i0,
                      int end, float acc[4], uint32_t& taken) {
    const int last = s.count - 1;
    const int regularEnd = end < last ? end : last;
    if (i0 < regularEnd) {
        const int stop = marchRun(v, lut, mp, s, i0, regularEnd, acc);
        if (stop >= 0) {
            taken += uint32_t(stop - i0 + 1);
            return true;
        }
        taken += uint32_t(regularEnd - i0);
    }
    if (end == s.count) { // the span holds the last, partial sample
        float q[3];
        samplePosition(s, mp, last, q);
        const int ix = int(q[0]), iy = int(q[1]), iz = int(q[2]);
        const float value = trilinear(v, ix, iy, iz, q[0] - float(ix), q[1] - float(iy), q[2] - float(iz));
        ++taken;
        const float* e = lutEntry(lut, value);
        if (!(e[3] <= 0.0f)) compositeSample(v, mp, s, e, true, q[0], q[1], q[2], acc);
        return true;
    }
    return false;
}

// The first sample index whose n (position in steps, see sampleIndexPast) is >= x, in [0, count].
inline int firstIndexAtOrAbove(float x, int count) {
    if (!(x < float(count))) return count;
    if (x <= 0.0f) return 0;
    int k = int(x);
    return float(k) < x ? k + 1 : k;
}

// The first sample index whose n is > x, in [0, count].
inline int firstIndexAbove(float x, int count) {
    if (!(x < float(count))) return count;
    if (x < 0.0f) return 0;
    return int(x) + 1;
}

// marchRay's image, bit for bit. Counts: samples taken (marchRay's, or a few more near brick
// faces) and occupancy lookups (one per brick a walk enters, one per lookup at a sample).
inline RaySample marchRayCpu(const VolumeView& v, const BrickView& bricks, const TfLut& lut,
                             const MarchParams& mp, Ray ray, float jitter) {
    RaySample out;
    RaySetup s;
    if (!setupRay(v, mp, ray, jitter, s)) return out;
    out.hit = true;
    float acc[4] = {0, 0, 0, 0};
    uint32_t taken = 0, lookups = 0;
    const int count = s.count, last = count - 1;
    if (!mp.emptySpaceSkipping) {
        marchSpan(v, lut, mp, s, 0, count, acc, taken);
    } else {
        // Samples a walk gathers before they are taken (bounds the walk's lead over an early termination).
        constexpr int kSpan = 64;
        constexpr float kNoFace = 3.0e38f;
        // The walk skips only samples at least 0.01 voxels inside an empty brick along the axis
        // of each face (the rounding of sample positions and face crossings stays below 2e-3
        // voxels for volumes up to 1024^3 seen from a few box lengths), so a skipped sample's own
        // brick is that brick. margin[k]: that distance from a face on axis k in steps along the
        // ray (large for faces the ray grazes).
        float margin[3];
        for (int k = 0; k < 3; ++k)
            margin[k] = s.dStep[k] != 0.0f ? 0.01f / std::fabs(s.dStep[k]) : 0.0f;
        const int size = bricks.size;
        const int stride[3] = {1, bricks.counts[0], bricks.counts[0] * bricks.counts[1]};
        // n: a world t in steps, the sample index whose position it is.
        auto stepsAt = [&s](float t) { return (t - s.tNear) * s.invStep - s.jitter; };
        int i = 0;
        bool done = false;
        while (!done && i < count) {
            int bc[3];
            int distance = brickOfSample(bricks, mp, s, i, bc);
            ++lookups;
            if (distance > 1) { // far from anything: marchRay's jump past the empty block around this brick
                i = sampleIndexPast(s, i, brickBlockExit(bricks, s.o, s.d, s.invD, bc, distance - 1));
                continue;
            }
            // Walk the brick grid from bc. face[k]: the next brick face the ray crosses on axis k
            // (in voxels), tFace[k] where (kNoFace: none before the box face).
            float tFace[3];
            int face[3], faceStep[3], facesLeft[3], linearStep[3];
            for (int k = 0; k < 3; ++k) {
                const bool up = s.d[k] > 0.0f;
                faceStep[k] = up ? 1 : -1;
                face[k] = up ? bc[k] + 1 : bc[k];
                facesLeft[k] = s.d[k] == 0.0f ? 0 : (up ? bricks.counts[k] - 1 - bc[k] : bc[k]);
                linearStep[k] = up ? stride[k] : -stride[k];
                tFace[k] = facesLeft[k] > 0 ? (float(face[k] * size) + 0.5f - s.o[k]) * s.invD[k] : kNoFace;
            }
            int linear = (bc[2] * bricks.counts[1] + bc[1]) * bricks.counts[0] + bc[0];
            // Samples [span, ...) are still to take; this brick's own lookup skips sample i.
            const int start = i;
            int span = distance > 0 ? i + 1 : i;
            float enter = -kNoFace; // n where the ray entered this brick (before sample i here)
            float enterMargin = 0;  // margin[] of the face it entered through
            while (true) {
                if (span >= count) { // nothing left to take
                    done = true;
                    break;
                }
                const int a =
                    tFace[0] <= tFace[1] ? (tFace[0] <= tFace[2] ? 0 : 2) : (tFace[1] <= tFace[2] ? 1 : 2);
                const float tExit = tFace[a];
                const float exit = tExit >= kNoFace ? float(count) : stepsAt(tExit);
                if (distance > 0) {
                    // Empty: take the samples before it, skip those well inside (the last one,
                    // placed apart, by its own lookup).
                    const int takeEnd = std::max(span, firstIndexAtOrAbove(enter + enterMargin, last));
                    int skipEnd = firstIndexAbove(exit - margin[a], count);
                    if (skipEnd >= count) { // the rest of the ray is in this brick
                        skipEnd = last;
                        int lastBrick[3];
                        ++lookups;
                        if (brickOfSample(bricks, mp, s, last, lastBrick) > 0) skipEnd = count;
                    }
                    if (skipEnd > takeEnd) {
                        if (takeEnd > span) done = marchSpan(v, lut, mp, s, span, takeEnd, acc, taken);
                        if (done) break;
                        span = skipEnd;
                    }
                } else if (exit - float(span) >= float(kSpan) && tExit < kNoFace) {
                    const int end = firstIndexAtOrAbove(exit, count);
                    if (end > span) done = marchSpan(v, lut, mp, s, span, end, acc, taken);
                    if (done) break;
                    span = std::max(span, end);
                }
                if (tExit >= kNoFace) { // the ray leaves the box in this brick
                    marchSpan(v, lut, mp, s, span, count, acc, taken);
                    done = true;
                    break;
                }
                // Into the next brick.
                enter = exit;
                enterMargin = margin[a];
                linear += linearStep[a];
                face[a] += faceStep[a];
                tFace[a] = --facesLeft[a] > 0 ? (float(face[a] * size) + 0.5f - s.o[a]) * s.invD[a] : kNoFace;
                bc[a] += faceStep[a];
                ++lookups;
                distance = bricks.skip[linear];
                if (distance > 1) {
                    // Far from anything: take the samples before it, jump past the empty block
                    // around it (all of it empty), and look up again where the ray lands.
                    // (At least up to the walk's first sample: the march always moves on.)
                    const int takeEnd =
                        std::max({span, firstIndexAtOrAbove(enter + enterMargin, last), start + 1});
                    if (takeEnd > span) done = marchSpan(v, lut, mp, s, span, takeEnd, acc, taken);
                    if (done) break;
                    int exitAxis = 0;
                    const float blockExit = blockExitAxis(bricks, s, bc, distance - 1, exitAxis);
                    // The block may reach the box face (kNoFace): the last sample, placed apart, is
                    // looked up at its own position.
                    const int skipEnd =
                        blockExit >= kNoFace
                            ? last
                            : std::min(firstIndexAbove(stepsAt(blockExit) - margin[exitAxis], count), last);
                    i = std::max(takeEnd, skipEnd);
                    break;
                }
            }
        }
    }
    out.r = acc[0];
    out.g = acc[1];
    out.b = acc[2];
    out.a = acc[3];
    out.samples = taken;
    out.brickLookups = lookups;
    return out;
}

} // namespace eigenpack::detail
