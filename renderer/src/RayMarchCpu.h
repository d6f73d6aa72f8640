// The CPU's ray march: marchRay's image (RayCasterShared.h) bit for bit, in a loop shaped for a CPU.
//
// marchRay looks up the brick of a sample, samples up to the brick's exit, looks up the next one,
// and so on: a few samples between lookups, and each lookup waits on the one before (sample
// position -> brick -> exit -> next sample index), about 100 cycles. Here a lookup at a sample's
// position starts a walk of the brick grid (3D DDA: the next brick is the neighbour across the
// nearest face), a few cycles a brick:
//   - occupied bricks: every sample is taken, in spans of up to 64 samples;
//   - empty bricks next to occupied ones (skip distance 1): the samples at least 0.01 voxels (more
//     for large volumes or far cameras) inside along the face's axis are skipped (positions and
//     face crossings round by far less, so such a sample's own brick is that brick), those nearer
//     a face are taken;
//   - bricks far from anything (distance > 1): the samples before them are taken, the ray jumps
//     past the empty block around them (as marchRay's lookups do) and looks up again at the first
//     sample past it.
// A skipped sample lies in an empty brick, so it has zero opacity; the walk takes a few more
// samples than marchRay near brick faces, of zero opacity too, and samples of zero opacity add
// exactly nothing: the image is marchRay's. With AVX-512 a span takes 16 consecutive samples at
// once (gathered corners, the trilinear weights and the LUT index as vectors, the same fused
// multiply-adds as the scalar code), with AVX2 + FMA 8 (CPUs without AVX-512: most laptops), and
// only samples of non-zero opacity are composited, in order, by the shared scalar code.
// RayMarchPaths.h names the paths for tests (RayCaster_test.cpp compares each with the scalar loop).
#pragma once

#include "eigenpack/renderer/RayCasterShared.h"

#include <algorithm>
#include <cmath>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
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

// The trilinear value of 16 samples (lanes in m) whose cells' lower corners are at padded index
// `at`, as trilinear() computes it: integer levels read a cell row's two x neighbours as one
// 32-bit word (4 gathers), floats every corner (8 gathers).
inline __m512 trilinear16(const VolumeView& v, __mmask16 m, __m512i at, __m512 fx, __m512 fy, __m512 fz) {
    const int sy = v.strideY, sz = v.strideZ;
    const __m512i none = _mm512_setzero_si512();
    if (v.levels8 || v.levels) {
        const bool bytes = v.levels8 != nullptr;
        const uint8_t* base = bytes ? v.levels8 : reinterpret_cast<const uint8_t*>(v.levels);
        const int size = bytes ? 1 : 2; // bytes per level
        __m512i row[4];
        const int offset[4] = {0, sy, sz, sz + sy};
        for (int r = 0; r < 4; ++r)
            row[r] = bytes ? _mm512_mask_i32gather_epi32(none, m, at, base + offset[r] * size, 1)
                           : _mm512_mask_i32gather_epi32(none, m, at, base + offset[r] * size, 2);
        const __m512i low = _mm512_set1_epi32(bytes ? 0xFF : 0xFFFF);
        const unsigned shift = bytes ? 8 : 16;
        __m512 c[8]; // (x, x + 1) of rows (y, z), (y + 1, z), (y, z + 1), (y + 1, z + 1)
        for (int r = 0; r < 4; ++r) {
            c[2 * r] = _mm512_cvtepi32_ps(_mm512_and_si512(row[r], low));
            c[2 * r + 1] = _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(row[r], shift), low));
        }
        return _mm512_mul_ps(lerpCorners16(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], fx, fy, fz),
                             _mm512_set1_ps(v.levelScale));
    }
    const __m512 zero = _mm512_setzero_ps();
    const float* d = v.data;
    return lerpCorners16(_mm512_mask_i32gather_ps(zero, m, at, d, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + 1, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + sy, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + sy + 1, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + sz, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + sz + 1, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + sz + sy, 4),
                         _mm512_mask_i32gather_ps(zero, m, at, d + sz + sy + 1, 4), fx, fy, fz);
}

// marchRunScalar, 16 samples per step. Lane k of step i is sample i + k: its position, corners,
// weights and LUT index are computed by the same operations as the scalar code's, in the same
// order, so every value is the same float.
inline int marchRunAvx512(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s,
                          int i0, int i1, float accOut[4]) {
    // The colour in locals: stores through accOut could alias the tables, so the compiler would
    // keep it in memory, a store-to-load round trip on every composited sample.
    float acc[4] = {accOut[0], accOut[1], accOut[2], accOut[3]};
    auto finish = [&](int stop) {
        for (int k = 0; k < 4; ++k)
            accOut[k] = acc[k];
        return stop;
    };
    const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const __m512 baseX = _mm512_set1_ps(s.base[0]), baseY = _mm512_set1_ps(s.base[1]),
                 baseZ = _mm512_set1_ps(s.base[2]);
    const __m512 stepX = _mm512_set1_ps(s.dStep[0]), stepY = _mm512_set1_ps(s.dStep[1]),
                 stepZ = _mm512_set1_ps(s.dStep[2]);
    const __m512i strideY = _mm512_set1_epi32(v.strideY), strideZ = _mm512_set1_epi32(v.strideZ);
    const __m512 scale = _mm512_set1_ps(lut.scale), half = _mm512_set1_ps(0.5f), zero = _mm512_setzero_ps();
    const __m512i visibleFirst = _mm512_set1_epi32(lut.visibleFirst),
                  visibleLast = _mm512_set1_epi32(lut.visibleLast);
    // Up to kBatch chunks are evaluated before any is composited: the evaluation has no branches
    // on the data, so the gathers of several chunks are in flight together.
    constexpr int kBatch = 4;
    alignas(64) int entries[kBatch][16];
    alignas(64) float px[kBatch][16], py[kBatch][16], pz[kBatch][16];
    __mmask16 visibleOf[kBatch];
    for (int batch = i0; batch < i1; batch += 16 * kBatch) {
        const int chunks = std::min(kBatch, (i1 - batch + 15) / 16);
        for (int b = 0; b < chunks; ++b) {
            const int i = batch + 16 * b;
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
            const __m512 value = trilinear16(v, m, at, fx, fy, fz);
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
            visibleOf[b] = visible;
            _mm512_store_si512(entries[b], entry);
            if (mp.shading) { // for the gradient
                _mm512_store_ps(px[b], qx);
                _mm512_store_ps(py[b], qy);
                _mm512_store_ps(pz[b], qz);
            }
        }
        for (int b = 0; b < chunks; ++b) {
            for (__mmask16 visible = visibleOf[b]; visible; visible = __mmask16(visible & (visible - 1))) {
                const int k = __builtin_ctz(unsigned(visible));
                const float* e = lut.rgba + 4 * entries[b][k];
                if (compositeSample(v, mp, s, e, false, px[b][k], py[b][k], pz[b][k], acc))
                    return finish(batch + 16 * b + k);
            }
        }
    }
    return finish(-1);
}
#endif

#if defined(__AVX2__) && defined(__FMA__)
// lerpCorners (RayCasterShared.h) on 8 lanes.
inline __m256 lerpCorners8(__m256 c000, __m256 c100, __m256 c010, __m256 c110, __m256 c001, __m256 c101,
                           __m256 c011, __m256 c111, __m256 fx, __m256 fy, __m256 fz) {
    const __m256 c00 = _mm256_fmadd_ps(_mm256_sub_ps(c100, c000), fx, c000);
    const __m256 c10 = _mm256_fmadd_ps(_mm256_sub_ps(c110, c010), fx, c010);
    const __m256 c01 = _mm256_fmadd_ps(_mm256_sub_ps(c101, c001), fx, c001);
    const __m256 c11 = _mm256_fmadd_ps(_mm256_sub_ps(c111, c011), fx, c011);
    const __m256 c0 = _mm256_fmadd_ps(_mm256_sub_ps(c10, c00), fy, c00);
    const __m256 c1 = _mm256_fmadd_ps(_mm256_sub_ps(c11, c01), fy, c01);
    return _mm256_fmadd_ps(_mm256_sub_ps(c1, c0), fz, c0);
}

// trilinear16 on 8 lanes (m: all ones in the lanes to sample; the others gather nothing, so they
// may lie outside the volume).
inline __m256 trilinear8(const VolumeView& v, __m256i m, __m256i at, __m256 fx, __m256 fy, __m256 fz) {
    const int sy = v.strideY, sz = v.strideZ;
    if (v.levels8 || v.levels) {
        const bool bytes = v.levels8 != nullptr;
        const uint8_t* base = bytes ? v.levels8 : reinterpret_cast<const uint8_t*>(v.levels);
        const int size = bytes ? 1 : 2; // bytes per level
        const __m256i none = _mm256_setzero_si256();
        __m256i row[4];
        const int offset[4] = {0, sy, sz, sz + sy};
        for (int r = 0; r < 4; ++r) {
            const int* at0 = reinterpret_cast<const int*>(base + offset[r] * size);
            row[r] = bytes ? _mm256_mask_i32gather_epi32(none, at0, at, m, 1)
                           : _mm256_mask_i32gather_epi32(none, at0, at, m, 2);
        }
        const __m256i low = _mm256_set1_epi32(bytes ? 0xFF : 0xFFFF);
        const int shift = bytes ? 8 : 16;
        __m256 c[8]; // (x, x + 1) of rows (y, z), (y + 1, z), (y, z + 1), (y + 1, z + 1)
        for (int r = 0; r < 4; ++r) {
            c[2 * r] = _mm256_cvtepi32_ps(_mm256_and_si256(row[r], low));
            c[2 * r + 1] = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(row[r], shift), low));
        }
        return _mm256_mul_ps(lerpCorners8(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], fx, fy, fz),
                             _mm256_set1_ps(v.levelScale));
    }
    const __m256 zero = _mm256_setzero_ps(), mf = _mm256_castsi256_ps(m);
    const float* d = v.data;
    return lerpCorners8(_mm256_mask_i32gather_ps(zero, d, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + 1, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + sy, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + sy + 1, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + sz, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + sz + 1, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + sz + sy, at, mf, 4),
                        _mm256_mask_i32gather_ps(zero, d + sz + sy + 1, at, mf, 4), fx, fy, fz);
}

// marchRunAvx512 on 8 lanes (AVX2 + FMA, for CPUs without AVX-512): lane k of step i is sample
// i + k, computed by the scalar code's operations in its order, so every value is the same float.
inline int marchRunAvx2(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s,
                        int i0, int i1, float accOut[4]) {
    float acc[4] = {accOut[0], accOut[1], accOut[2], accOut[3]}; // in locals: see marchRunAvx512
    auto finish = [&](int stop) {
        for (int k = 0; k < 4; ++k)
            accOut[k] = acc[k];
        return stop;
    };
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256 baseX = _mm256_set1_ps(s.base[0]), baseY = _mm256_set1_ps(s.base[1]),
                 baseZ = _mm256_set1_ps(s.base[2]);
    const __m256 stepX = _mm256_set1_ps(s.dStep[0]), stepY = _mm256_set1_ps(s.dStep[1]),
                 stepZ = _mm256_set1_ps(s.dStep[2]);
    const __m256i strideY = _mm256_set1_epi32(v.strideY), strideZ = _mm256_set1_epi32(v.strideZ);
    const __m256 scale = _mm256_set1_ps(lut.scale), half = _mm256_set1_ps(0.5f), zero = _mm256_setzero_ps();
    const __m256i beforeFirst = _mm256_set1_epi32(lut.visibleFirst - 1),
                  visibleLast = _mm256_set1_epi32(lut.visibleLast);
    constexpr int kBatch = 2; // chunks evaluated before any is composited (16 samples: fastest here)
    alignas(32) int entries[kBatch][8];
    alignas(32) float px[kBatch][8], py[kBatch][8], pz[kBatch][8];
    unsigned visibleOf[kBatch];
    for (int batch = i0; batch < i1; batch += 8 * kBatch) {
        const int chunks = std::min(kBatch, (i1 - batch + 7) / 8);
        for (int b = 0; b < chunks; ++b) {
            const int i = batch + 8 * b;
            const __m256i m = _mm256_cmpgt_epi32(_mm256_set1_epi32(i1 - i), lane); // lanes k < n
            const __m256 fi = _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(i), lane));
            const __m256 qx = _mm256_fmadd_ps(stepX, fi, baseX), qy = _mm256_fmadd_ps(stepY, fi, baseY),
                         qz = _mm256_fmadd_ps(stepZ, fi, baseZ);
            const __m256i ix = _mm256_cvttps_epi32(qx), iy = _mm256_cvttps_epi32(qy),
                          iz = _mm256_cvttps_epi32(qz);
            const __m256 fx = _mm256_sub_ps(qx, _mm256_cvtepi32_ps(ix)),
                         fy = _mm256_sub_ps(qy, _mm256_cvtepi32_ps(iy)),
                         fz = _mm256_sub_ps(qz, _mm256_cvtepi32_ps(iz));
            const __m256i at = _mm256_add_epi32(
                _mm256_add_epi32(_mm256_mullo_epi32(iz, strideZ), _mm256_mullo_epi32(iy, strideY)), ix);
            const __m256 value = trilinear8(v, m, at, fx, fy, fz);
            const __m256i entry = _mm256_cvttps_epi32(_mm256_fmadd_ps(value, scale, half));
            // Composited: !(opacity <= 0), or the range test (see marchRunAvx512).
            __m256i visible;
            if (lut.visibleFirst >= 0) {
                const __m256i outside = _mm256_or_si256(_mm256_cmpgt_epi32(beforeFirst, entry),
                                                        _mm256_cmpgt_epi32(entry, visibleLast));
                visible = _mm256_andnot_si256(outside, m);
            } else {
                const __m256 alpha = _mm256_mask_i32gather_ps(zero, lut.rgba + 3, _mm256_slli_epi32(entry, 2),
                                                              _mm256_castsi256_ps(m), 4);
                visible = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(alpha, zero, _CMP_NLE_UQ)), m);
            }
            visibleOf[b] = unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(visible)));
            _mm256_store_si256(reinterpret_cast<__m256i*>(entries[b]), entry);
            if (mp.shading) { // for the gradient
                _mm256_store_ps(px[b], qx);
                _mm256_store_ps(py[b], qy);
                _mm256_store_ps(pz[b], qz);
            }
        }
        for (int b = 0; b < chunks; ++b) {
            for (unsigned visible = visibleOf[b]; visible; visible &= visible - 1) {
                const int k = __builtin_ctz(visible);
                const float* e = lut.rgba + 4 * entries[b][k];
                if (compositeSample(v, mp, s, e, false, px[b][k], py[b][k], pz[b][k], acc))
                    return finish(batch + 8 * b + k);
            }
        }
    }
    return finish(-1);
}
#endif

inline int marchRun(const VolumeView& v, const TfLut& lut, const MarchParams& mp, const RaySetup& s, int i0,
                    int i1, float acc[4]) {
#if defined(__AVX512F__)
    return marchRunAvx512(v, lut, mp, s, i0, i1, acc);
#elif defined(__AVX2__) && defined(__FMA__)
    return marchRunAvx2(v, lut, mp, s, i0, i1, acc);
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
        // The walk skips only samples at least `gap` voxels inside an empty brick along the axis
        // of each face, so a skipped sample's own brick is that brick: sample positions and face
        // crossings round by a few float ulps of the coordinates involved (below 1e-3 voxels up to
        // 2048 voxels from the box corner), and the gap is 0.01 voxels per 1024 voxels of the
        // largest of them. margin[k]: the gap from a face on axis k in steps along the ray (large
        // for faces the ray grazes).
        float reach = 0.0f;
        for (int k = 0; k < 3; ++k)
            reach = epMax(reach, std::fabs(s.o[k]) + float(v.dims[k]));
        const float gap = 0.01f * epMax(1.0f, reach * (1.0f / 1024.0f));
        float margin[3];
        for (int k = 0; k < 3; ++k)
            margin[k] = gap * std::fabs(s.invD[k]) * s.invStep; // gap / |dStep[k]|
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
            float tEnter = -kNoFace; // where the ray entered this brick (before sample i here)
            // Occupied bricks are taken in spans of up to kSpan samples: tSpan ends the current one.
            auto spanLimit = [&](int from) { return s.tNear + (float(from + kSpan) + s.jitter) * mp.step; };
            float tSpan = spanLimit(span);
            float enterMargin = 0; // margin[] of the face it entered through
            while (true) {
                if (span >= count) { // nothing left to take
                    done = true;
                    break;
                }
                // The nearest face (ties: the lower axis), as selects rather than branches.
                const float t01 = epMin(tFace[0], tFace[1]);
                int a = tFace[1] < tFace[0] ? 1 : 0;
                a = tFace[2] < t01 ? 2 : a;
                const float tExit = tFace[a];
                if (distance > 0) {
                    const float enter = stepsAt(tEnter),
                                exit = tExit >= kNoFace ? float(count) : stepsAt(tExit);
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
                        tSpan = spanLimit(span);
                    }
                } else if (tExit >= tSpan && tExit < kNoFace) {
                    const int end = firstIndexAtOrAbove(stepsAt(tExit), count);
                    if (end > span) done = marchSpan(v, lut, mp, s, span, end, acc, taken);
                    if (done) break;
                    span = std::max(span, end);
                    tSpan = spanLimit(span);
                }
                if (tExit >= kNoFace) { // the ray leaves the box in this brick
                    marchSpan(v, lut, mp, s, span, count, acc, taken);
                    done = true;
                    break;
                }
                // Into the next brick.
                tEnter = tExit;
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
                        std::max({span, firstIndexAtOrAbove(stepsAt(tEnter) + enterMargin, last), start + 1});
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
