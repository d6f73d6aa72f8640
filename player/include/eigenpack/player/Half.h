// IEEE 754 binary16 ("half") <-> binary32 conversion, standard library only (vendorable with the
// pack reader). floatToHalf rounds to nearest, ties to even, handles subnormals, overflows to
// infinity and keeps NaN payloads' top bits (a NaN never becomes infinity); halfToFloat is exact.
#pragma once

#include <bit>
#include <cstdint>

namespace eigenpack {

inline uint16_t floatToHalf(float value) {
    const uint32_t x = std::bit_cast<uint32_t>(value);
    const uint16_t sign = uint16_t((x >> 16) & 0x8000u);
    const uint32_t ax = x & 0x7fffffffu;
    if (ax >= 0x7f800000u) { // inf or NaN
        if (ax == 0x7f800000u) return uint16_t(sign | 0x7c00u);
        uint32_t mant = (ax >> 13) & 0x3ffu;
        if (mant == 0) mant = 0x200u; // the payload lived in the dropped bits: stay a (quiet) NaN
        return uint16_t(sign | 0x7c00u | mant);
    }
    // 65520 = halfway between the largest half (65504, odd mantissa) and 2^16: ties go up to inf.
    if (ax >= 0x477ff000u) return uint16_t(sign | 0x7c00u);
    if (ax >= 0x38800000u) { // >= 2^-14: a normal half
        const uint32_t mant = ax & 0x7fffffu;
        uint32_t h = (((ax >> 23) - 112u) << 10) | (mant >> 13);
        const uint32_t rest = mant & 0x1fffu;
        if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h; // a carry moves into the exponent
        return uint16_t(sign | h);
    }
    // 2^-25 is halfway between 0 and the smallest subnormal (2^-24); ties go to even (0).
    if (ax <= 0x33000000u) return sign;
    // Subnormal half: the value in units of 2^-24 is mant * 2^(exponent - 126), rounded.
    const uint32_t exponent = ax >> 23; // 102..112
    const uint32_t mant = (ax & 0x7fffffu) | 0x800000u;
    const uint32_t shift = 126u - exponent; // 14..24
    uint32_t h = mant >> shift;
    const uint32_t rest = mant & ((1u << shift) - 1u);
    const uint32_t halfway = 1u << (shift - 1u);
    if (rest > halfway || (rest == halfway && (h & 1u))) ++h; // 0x400 is the smallest normal: right
    return uint16_t(sign | h);
}

inline float halfToFloat(uint16_t half) {
    const uint32_t sign = uint32_t(half & 0x8000u) << 16;
    int32_t exponent = (half >> 10) & 0x1f;
    uint32_t mant = half & 0x3ffu;
    uint32_t bits;
    if (exponent == 0x1f) {
        bits = sign | 0x7f800000u | (mant << 13);
    } else if (exponent != 0) {
        bits = sign | (uint32_t(exponent + 112) << 23) | (mant << 13);
    } else if (mant == 0) {
        bits = sign;
    } else { // subnormal: normalise
        exponent = 1;
        while ((mant & 0x400u) == 0) {
            mant <<= 1;
            --exponent;
        }
        bits = sign | (uint32_t(exponent + 112) << 23) | ((mant & 0x3ffu) << 13);
    }
    return std::bit_cast<float>(bits);
}

} // namespace eigenpack
