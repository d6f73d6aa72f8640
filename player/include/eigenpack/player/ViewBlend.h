// Which stored views a camera direction blends, from the pack's own list of view directions (no
// view-set settings needed, so a player finds it from the file alone).
//  - An elevation-major azimuth x elevation grid (azimuths a * 360 / A, evenly spaced elevations:
//    what the studio's ViewSet renders) blends bilinearly in azimuth x elevation.
//  - An octahedral or hemi-octahedral N x N grid (the game-impostor layout, below) blends the
//    three views of the grid triangle holding the direction, with barycentric weights.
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

// How a view set lays out its directions (ViewLayout; the pack's VSET section, docs/pack-format.md).
//  - AzimuthElevation: rings of equal elevation, elevation-major.
//  - Octahedral: the whole sphere through the octahedral map, as Amplify Impostors, Unreal's
//    ImpostorBaker and SideFX Labs bake impostors. A direction d (world +Y up) is scaled to
//    |x| + |y| + |z| = 1; the upper half maps to (u, v) = (x, z), the lower half is folded out
//    to (u, v) = ((1 - |z|) sign x, (1 - |x|) sign z), filling the square [-1, 1]^2. Grid point
//    (column c, row r) of an N x N grid is u = 2c / (N - 1) - 1, v = 2r / (N - 1) - 1, view index
//    r * N + c. The square's border folds about each side's midpoint, so border points come in
//    mirrored pairs of equal direction and the four corners are all straight down (-Y): such
//    duplicates are stored as the tools store them.
//  - HemiOctahedral: the upper hemisphere only, (u, v) = (x + z, x - z) of the scaled direction;
//    the square's border is the horizon. Directions below it blend as the horizon.
// (enum class ViewLayout is in PackModel.h: the pack model carries it.)

// Octahedral grid sizes N: 3 (the octahedron's six vertices) or 2 (hemi) up to this.
inline constexpr int kMaxOctahedralSide = 1000;
int minOctahedralSide(ViewLayout layout); // 3 for Octahedral, 2 for HemiOctahedral

struct ViewGrid {
    int azimuthCount = 0;             // AzimuthElevation
    std::vector<float> elevationsDeg; // AzimuthElevation: ascending, evenly spaced (one entry: a single ring)
    ViewLayout layout = ViewLayout::AzimuthElevation;
    int side = 0; // Octahedral / HemiOctahedral: N, views r * N + c
};

// The grid the directions form (azimuth x elevation, then octahedral, then hemi-octahedral), or
// nullopt when they are not one (within 1e-3 degrees).
std::optional<ViewGrid> detectViewGrid(std::span<const std::array<float, 2>> azimuthElevationDeg);

// Weights on a grid: bilinear on an azimuth x elevation grid (views indexed e * azimuthCount + a);
// on an octahedral grid the three corners of the grid triangle holding the direction, with
// barycentric weights in the map's (u, v) (surroundingOnOctahedron).
SurroundingViews surroundingOnGrid(const ViewGrid& grid, float azimuthDeg, float elevationDeg);

// The unit direction (x, y, z; +Y up, azimuth 0 at +Z) of octahedral grid point (column, row).
std::array<double, 3> octahedralGridDirection(ViewLayout layout, int side, int column, int row);
// (azimuth in [0, 360), elevation) degrees of every grid point, view order (row-major): what a
// view set stores and the pack's VIEW section holds. Throws Error for a side out of range.
std::vector<std::array<float, 2>> octahedralViewDirections(ViewLayout layout, int side);
// -1 when the directions are `layout`'s side x side grid (within 1e-3 degrees), else the first
// view that is off it (the view count when there are not side^2 views or the side is out of range).
int64_t firstViewOffOctahedralGrid(std::span<const std::array<float, 2>> azimuthElevationDeg,
                                   ViewLayout layout, int side);
// The map's (u, v) in [-1, 1]^2 of a direction given in degrees.
std::array<double, 2> octahedralMapOf(ViewLayout layout, float azimuthDeg, float elevationDeg);
// The triangle's three views (fewer when weights are 0; one, weight 1, on a grid point). Cells
// are split along the diagonal that follows the octahedron's edges, so the blend is continuous
// across triangle edges, cell edges and the fold of the square's border.
SurroundingViews surroundingOnOctahedron(ViewLayout layout, int side, float azimuthDeg, float elevationDeg);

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
