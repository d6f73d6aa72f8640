// Which stored views a camera direction blends, from the pack's own list of view directions (no
// view-set settings needed, so a player finds it from the file alone).
//  - An elevation-major azimuth x elevation grid (azimuths a * 360 / A, evenly spaced elevations:
//    what the studio's ViewSet renders) blends bilinearly in azimuth x elevation.
//  - Any other set blends the (up to) four nearest stored views by inverse angular distance.
//  - Nearest: the single closest stored view (weight 1).
// Weights sum to 1. Angles are degrees; azimuth wraps, elevation is clamped to the stored range.
#pragma once

#include "eigenpack/player/NovelView.h" // SurroundingViews

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace eigenpack {

enum class BlendMode : uint8_t { Nearest = 0, Bilinear = 1 };

struct ViewGrid {
    int azimuthCount = 0;
    std::vector<float> elevationsDeg; // ascending, evenly spaced (one entry: a single ring)
};

// The grid the directions form, or nullopt when they are not one (within 1e-3 degrees).
std::optional<ViewGrid> detectViewGrid(std::span<const std::array<float, 2>> azimuthElevationDeg);

// Bilinear weights on a grid (views indexed e * azimuthCount + a).
SurroundingViews surroundingOnGrid(const ViewGrid& grid, float azimuthDeg, float elevationDeg);

// Up to four nearest views by great-circle angle, inverse-distance weights (one view, weight 1,
// when the direction is on a stored view).
SurroundingViews surroundingScattered(std::span<const std::array<float, 2>> azimuthElevationDeg,
                                      float azimuthDeg, float elevationDeg);

// The closest stored view, weight 1.
SurroundingViews nearestView(std::span<const std::array<float, 2>> azimuthElevationDeg, float azimuthDeg,
                             float elevationDeg);

// Great-circle angle (radians) between two directions given in degrees.
float viewAngleBetween(float azimuth0Deg, float elevation0Deg, float azimuth1Deg, float elevation1Deg);

// [0, 360)
float wrapAzimuthDeg(float azimuthDeg);

} // namespace eigenpack
