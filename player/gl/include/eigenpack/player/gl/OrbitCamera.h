// The player's camera: on a sphere around the volume's centre (the origin), looking at it, +Y up.
// Azimuth turns about +Y starting at +Z, elevation lifts towards +Y (degrees) -- the same
// convention as the studio's ray caster (core/Camera.h), so the camera's (azimuth, elevation) is
// the pack direction to reconstruct. Matrices are column-major float[16] (glUniformMatrix4fv).
#pragma once

#include <array>

namespace eigenpack::gl {

using Vec3f = std::array<float, 3>;
using Mat4f = std::array<float, 16>;

struct OrbitCamera {
    float azimuthDeg = 0.0f;
    float elevationDeg = 15.0f;
    float distance = 4.0f; // world units from the centre
    float fovYDeg = 30.0f;

    Vec3f eye() const;
    Vec3f right() const; // unit, horizontal
    Vec3f up() const;    // unit, orthogonal to the view direction and right
    Mat4f view() const;
    Mat4f projection(float aspect, float nearZ = 0.05f, float farZ = 100.0f) const;
    Mat4f viewProjection(float aspect) const;
};

Mat4f multiply(const Mat4f& a, const Mat4f& b);
Mat4f inverse(const Mat4f& m); // general 4x4 inverse (cofactors); identity when singular

} // namespace eigenpack::gl
