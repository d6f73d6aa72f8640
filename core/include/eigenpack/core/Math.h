// Small POD vector maths shared by host and device code (no Eigen here: CUDA-friendly).
#pragma once

#include "eigenpack/core/HostDevice.h"

#include <cmath>

namespace eigenpack {

struct Vec3 {
    float x = 0, y = 0, z = 0;
};

EP_HOST_DEVICE EP_INLINE Vec3 operator+(Vec3 a, Vec3 b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
EP_HOST_DEVICE EP_INLINE Vec3 operator-(Vec3 a, Vec3 b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
EP_HOST_DEVICE EP_INLINE Vec3 operator-(Vec3 a) {
    return {-a.x, -a.y, -a.z};
}
EP_HOST_DEVICE EP_INLINE Vec3 operator*(Vec3 a, float s) {
    return {a.x * s, a.y * s, a.z * s};
}
EP_HOST_DEVICE EP_INLINE Vec3 operator*(float s, Vec3 a) {
    return a * s;
}
EP_HOST_DEVICE EP_INLINE Vec3 operator*(Vec3 a, Vec3 b) {
    return {a.x * b.x, a.y * b.y, a.z * b.z};
}
EP_HOST_DEVICE EP_INLINE float dot(Vec3 a, Vec3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
EP_HOST_DEVICE EP_INLINE Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
EP_HOST_DEVICE EP_INLINE float length(Vec3 a) {
    return std::sqrt(dot(a, a));
}
EP_HOST_DEVICE EP_INLINE Vec3 normalize(Vec3 a) {
    float l = length(a);
    return l > 0 ? a * (1.0f / l) : a;
}

struct Vec4 {
    float x = 0, y = 0, z = 0, w = 0;
};

constexpr float kPi = 3.14159265358979323846f;
constexpr float degToRad(float d) {
    return d * kPi / 180.0f;
}

} // namespace eigenpack
