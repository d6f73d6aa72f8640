#include "eigenpack/core/Camera.h"

#include <cmath>

namespace eigenpack {

Camera orbitCamera(float azimuthDeg, float elevationDeg, float radius, Projection projection, float fovYDeg,
                   float margin) {
    float az = degToRad(azimuthDeg), el = degToRad(elevationDeg);
    Vec3 dir{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
    Camera c;
    c.projection = projection;
    c.fovYDeg = fovYDeg;
    c.target = {0, 0, 0};
    float r = radius * margin;
    // Perspective: distance at which the bounding sphere just fits the vertical field of view.
    float distance =
        projection == Projection::Perspective ? r / std::sin(degToRad(fovYDeg) * 0.5f) : 2.0f * r + 1.0f;
    c.eye = dir * distance;
    c.orthoHalfHeight = r;
    // Up stays world +Y except at the poles, where it would be parallel to the view direction.
    c.up = std::abs(elevationDeg) > 89.9f
               ? Vec3{-std::sin(az), 0, -std::cos(az)} * (elevationDeg > 0 ? 1.0f : -1.0f)
               : Vec3{0, 1, 0};
    return c;
}

} // namespace eigenpack
