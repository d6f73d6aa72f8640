#include "eigenpack/player/gl/OrbitCamera.h"

#include <cmath>

namespace eigenpack::gl {

namespace {

constexpr float kDegToRad = 3.14159265358979f / 180.0f;

Vec3f cross(const Vec3f& a, const Vec3f& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec3f direction(float azimuthDeg, float elevationDeg) {
    const float az = azimuthDeg * kDegToRad, el = elevationDeg * kDegToRad;
    return {std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
}

} // namespace

Vec3f OrbitCamera::eye() const {
    const Vec3f d = direction(azimuthDeg, elevationDeg);
    return {d[0] * distance, d[1] * distance, d[2] * distance};
}

// Right is the azimuth tangent: well defined at the poles too (the view looks down +-Y there).
Vec3f OrbitCamera::right() const {
    const float az = azimuthDeg * kDegToRad;
    return {std::cos(az), 0.0f, -std::sin(az)};
}

Vec3f OrbitCamera::up() const {
    const Vec3f back = direction(azimuthDeg, elevationDeg); // from the centre to the eye
    return cross(back, right());
}

Mat4f OrbitCamera::view() const {
    const Vec3f r = right(), u = up(), b = direction(azimuthDeg, elevationDeg), e = eye();
    const auto dot = [](const Vec3f& x, const Vec3f& y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    return {r[0], u[0], b[0], 0, r[1],       u[1],       b[1],       0,
            r[2], u[2], b[2], 0, -dot(r, e), -dot(u, e), -dot(b, e), 1};
}

Mat4f OrbitCamera::projection(float aspect, float nearZ, float farZ) const {
    const float f = 1.0f / std::tan(fovYDeg * kDegToRad * 0.5f);
    Mat4f p{};
    p[0] = f / aspect;
    p[5] = f;
    p[10] = (farZ + nearZ) / (nearZ - farZ);
    p[11] = -1.0f;
    p[14] = 2.0f * farZ * nearZ / (nearZ - farZ);
    return p;
}

Mat4f OrbitCamera::viewProjection(float aspect) const {
    return multiply(projection(aspect), view());
}

Mat4f multiply(const Mat4f& a, const Mat4f& b) {
    Mat4f m{};
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) {
            float s = 0.0f;
            for (int k = 0; k < 4; ++k)
                s += a[size_t(k * 4 + r)] * b[size_t(c * 4 + k)];
            m[size_t(c * 4 + r)] = s;
        }
    return m;
}

Mat4f inverse(const Mat4f& m) {
    Mat4f inv;
    inv[0] = m[5] * m[10] * m[15] - m[5] * m[11] * m[14] - m[9] * m[6] * m[15] + m[9] * m[7] * m[14] +
             m[13] * m[6] * m[11] - m[13] * m[7] * m[10];
    inv[4] = -m[4] * m[10] * m[15] + m[4] * m[11] * m[14] + m[8] * m[6] * m[15] - m[8] * m[7] * m[14] -
             m[12] * m[6] * m[11] + m[12] * m[7] * m[10];
    inv[8] = m[4] * m[9] * m[15] - m[4] * m[11] * m[13] - m[8] * m[5] * m[15] + m[8] * m[7] * m[13] +
             m[12] * m[5] * m[11] - m[12] * m[7] * m[9];
    inv[12] = -m[4] * m[9] * m[14] + m[4] * m[10] * m[13] + m[8] * m[5] * m[14] - m[8] * m[6] * m[13] -
              m[12] * m[5] * m[10] + m[12] * m[6] * m[9];
    inv[1] = -m[1] * m[10] * m[15] + m[1] * m[11] * m[14] + m[9] * m[2] * m[15] - m[9] * m[3] * m[14] -
             m[13] * m[2] * m[11] + m[13] * m[3] * m[10];
    inv[5] = m[0] * m[10] * m[15] - m[0] * m[11] * m[14] - m[8] * m[2] * m[15] + m[8] * m[3] * m[14] +
             m[12] * m[2] * m[11] - m[12] * m[3] * m[10];
    inv[9] = -m[0] * m[9] * m[15] + m[0] * m[11] * m[13] + m[8] * m[1] * m[15] - m[8] * m[3] * m[13] -
             m[12] * m[1] * m[11] + m[12] * m[3] * m[9];
    inv[13] = m[0] * m[9] * m[14] - m[0] * m[10] * m[13] - m[8] * m[1] * m[14] + m[8] * m[2] * m[13] +
              m[12] * m[1] * m[10] - m[12] * m[2] * m[9];
    inv[2] = m[1] * m[6] * m[15] - m[1] * m[7] * m[14] - m[5] * m[2] * m[15] + m[5] * m[3] * m[14] +
             m[13] * m[2] * m[7] - m[13] * m[3] * m[6];
    inv[6] = -m[0] * m[6] * m[15] + m[0] * m[7] * m[14] + m[4] * m[2] * m[15] - m[4] * m[3] * m[14] -
             m[12] * m[2] * m[7] + m[12] * m[3] * m[6];
    inv[10] = m[0] * m[5] * m[15] - m[0] * m[7] * m[13] - m[4] * m[1] * m[15] + m[4] * m[3] * m[13] +
              m[12] * m[1] * m[7] - m[12] * m[3] * m[5];
    inv[14] = -m[0] * m[5] * m[14] + m[0] * m[6] * m[13] + m[4] * m[1] * m[14] - m[4] * m[2] * m[13] -
              m[12] * m[1] * m[6] + m[12] * m[2] * m[5];
    inv[3] = -m[1] * m[6] * m[11] + m[1] * m[7] * m[10] + m[5] * m[2] * m[11] - m[5] * m[3] * m[10] -
             m[9] * m[2] * m[7] + m[9] * m[3] * m[6];
    inv[7] = m[0] * m[6] * m[11] - m[0] * m[7] * m[10] - m[4] * m[2] * m[11] + m[4] * m[3] * m[10] +
             m[8] * m[2] * m[7] - m[8] * m[3] * m[6];
    inv[11] = -m[0] * m[5] * m[11] + m[0] * m[7] * m[9] + m[4] * m[1] * m[11] - m[4] * m[3] * m[9] -
              m[8] * m[1] * m[7] + m[8] * m[3] * m[5];
    inv[15] = m[0] * m[5] * m[10] - m[0] * m[6] * m[9] - m[4] * m[1] * m[10] + m[4] * m[2] * m[9] +
              m[8] * m[1] * m[6] - m[8] * m[2] * m[5];
    const float det = m[0] * inv[0] + m[1] * inv[4] + m[2] * inv[8] + m[3] * inv[12];
    if (std::abs(det) < 1e-30f) return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    for (float& v : inv)
        v /= det;
    return inv;
}

} // namespace eigenpack::gl
