// Procedural test volume: the 3D Shepp–Logan head phantom.
// Geometry: Kak & Slaney's 3D ellipsoid table (Principles of Computerized Tomographic Imaging,
// 1988, ch. 3, p. 102). Grey levels: the higher-contrast variant of Yu, Ye & Wang (Katsevich-type
// algorithms for variable radius spiral cone-beam CT, Proc. SPIE 5535, 2004), so the inner
// structures are visible (skull 1.0, brain 0.2, ventricles 0.0, tumours 0.3 / 0.4).
// Table coordinates span [-1, 1]^3: x left-right, y anterior-posterior, z the head's long axis.
#pragma once

#include "eigenpack/core/Math.h"
#include "eigenpack/renderer/Volume.h"

#include <span>

namespace eigenpack {

struct PhantomEllipsoid {
    Vec3 centre;       // table coordinates
    Vec3 semiAxes;     // along the ellipsoid's own x', y', z axes
    float rotationDeg; // of x' from x, counter-clockwise about z
    float density;     // added inside the ellipsoid
};

// The ten ellipsoids, outer skull first. Static table; the span never dangles.
std::span<const PhantomEllipsoid> sheppLoganEllipsoids();

// Sum of the densities of the ellipsoids containing p (table coordinates), not clamped.
float sheppLoganDensity(Vec3 p);

// size^3 voxels (size >= 8) sampling sheppLoganDensity at voxel centres; voxel i sits at
// (2i + 1 - size) / size on each axis, so the box [-1, 1]^3 is the volume's box. Window [0, 1],
// spacing 1, source type Float32, name "shepp_logan". Deterministic.
// supersample > 1 averages supersample^3 points per voxel (partial-volume edges instead of
// binary steps: far fewer sampling artefacts when ray cast); 1 samples the voxel centre.
Volume sheppLoganPhantom(int size, int supersample = 1);

} // namespace eigenpack
