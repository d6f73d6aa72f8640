// Cameras as POD shared by host and device: a pinhole (perspective) or orthographic camera
// looking at `target`. World units: the volume's bounding box is centred at the origin and
// its longest side is 1 (see renderer/Volume.h).
#pragma once

#include "eigenpack/core/HostDevice.h"
#include "eigenpack/core/Math.h"

namespace eigenpack {

enum class Projection { Perspective, Orthographic };

struct Camera {
    Vec3 eye{0, 0, 2};
    Vec3 target{0, 0, 0};
    Vec3 up{0, 1, 0};
    Projection projection = Projection::Perspective;
    float fovYDeg = 30.0f;     // perspective: full vertical field of view
    float orthoHalfHeight = 1; // orthographic: half the visible height in world units
};

struct Ray {
    Vec3 origin;
    Vec3 dir; // unit length
};

// The camera's orthonormal frame: forward, right, true up.
struct CameraFrame {
    Vec3 forward, right, up;
};

EP_HOST_DEVICE EP_INLINE CameraFrame cameraFrame(const Camera& c) {
    Vec3 f = normalize(c.target - c.eye);
    Vec3 r = cross(f, c.up);
    if (length(r) < 1e-6f) r = cross(f, Vec3{1, 0, 0}); // looking straight along `up`
    r = normalize(r);
    return {f, r, cross(r, f)};
}

// tan(fovYDeg / 2), the one transcendental of cameraRay (see cameraRayUV).
EP_HOST_DEVICE EP_INLINE float cameraTanHalfFov(const Camera& c) {
    return std::tan(degToRad(c.fovYDeg) * 0.5f);
}

// The image-plane coordinates of cameraRay: u (right) of column px, v (up) of row py.
EP_HOST_DEVICE EP_INLINE float cameraU(int px, int width, int height, float sx = 0.5f) {
    float aspect = float(width) / float(height);
    return (2.0f * (float(px) + sx) / float(width) - 1.0f) * aspect;
}
EP_HOST_DEVICE EP_INLINE float cameraV(int py, int height, float sy = 0.5f) {
    return 1.0f - 2.0f * (float(py) + sy) / float(height);
}

// The ray through image-plane point (u, v) (cameraU, cameraV) with tanHalfFov = cameraTanHalfFov(c)
// (unused for orthographic cameras): image loops compute the transcendental once and u / v once per
// column / row. The same ray as cameraRay, bit for bit.
EP_HOST_DEVICE EP_INLINE Ray cameraRayUV(const Camera& c, const CameraFrame& fr, float tanHalfFov, float u,
                                         float v) {
    if (c.projection == Projection::Orthographic) {
        Vec3 o = c.eye + fr.right * (u * c.orthoHalfHeight) + fr.up * (v * c.orthoHalfHeight);
        return {o, fr.forward};
    }
    const float t = tanHalfFov;
    Vec3 d = normalize(fr.forward + fr.right * (u * t) + fr.up * (v * t));
    return {c.eye, d};
}

// The ray through the centre of pixel (px, py) of a width x height image; py = 0 is the top row.
// (sx, sy) in [0,1) offsets inside the pixel; 0.5 is the centre.
EP_HOST_DEVICE EP_INLINE Ray cameraRay(const Camera& c, const CameraFrame& fr, int px, int py, int width,
                                       int height, float sx = 0.5f, float sy = 0.5f) {
    return cameraRayUV(c, fr, c.projection == Projection::Orthographic ? 0.0f : cameraTanHalfFov(c),
                       cameraU(px, width, height, sx), cameraV(py, height, sy));
}

// A camera on a sphere around the origin that frames a bounding sphere of `radius`.
// Azimuth turns about +Y starting at +Z; elevation lifts towards +Y (degrees).
Camera orbitCamera(float azimuthDeg, float elevationDeg, float radius, Projection projection,
                   float fovYDeg = 30.0f, float margin = 1.05f);

} // namespace eigenpack
