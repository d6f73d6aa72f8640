// A spherical set of views of orbit cameras around the volume, in one of three layouts:
//  - azimuth x elevation grid (the default). Thesis default: 100 azimuths x 9 elevations = 900
//    views, 3.6 deg and 20 deg apart, elevations -80 ... +80 deg. Views are ordered
//    elevation-major: index = e * azimuthCount + a.
//  - octahedral / hemi-octahedral N x N grid (the game-impostor layout: whole sphere / upper
//    hemisphere through the octahedral map, ViewBlend.h), index = row * N + column.
//  - an arbitrary list (imported).
#pragma once

#include "eigenpack/core/Camera.h"
#include "eigenpack/player/NovelView.h" // SurroundingViews
#include "eigenpack/player/ViewBlend.h" // ViewLayout

#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace eigenpack {

struct View {
    int index = 0;
    float azimuthDeg = 0;   // [0, 360)
    float elevationDeg = 0; // [-90, 90]
    Camera camera;
};

// Most views a view set may hold (a grid's azimuths x elevations, or a list): far above any real
// bake (the thesis default is 900), far below what would exhaust memory in the set alone.
inline constexpr int kMaxViewCount = 1000000;

struct ViewSetSettings {
    ViewLayout layout = ViewLayout::AzimuthElevation; // JSON "layout"
    int octahedralSize = 30; // Octahedral / HemiOctahedral: N of the N x N grid (JSON "octahedral_size")
    int azimuthCount = 100;  // AzimuthElevation: the grid (the rest of the settings apply to all)
    int elevationCount = 9;
    bool hemisphere = false;    // elevations in [0, maxElevation] instead of [-max, +max]
    float maxElevationDeg = 80; // elevations are spread evenly, both ends included
    Projection projection = Projection::Perspective;
    float fovYDeg = 30;
    float boundingRadius = 0.8660254f; // half the diagonal of the unit-longest-side box
};

class ViewSet {
  public:
    ViewSet() = default;
    explicit ViewSet(const ViewSetSettings& settings);
    // An arbitrary list of (azimuth, elevation) views, e.g. imported from a layout file.
    // `surrounding` then falls back to the nearest views by angle.
    ViewSet(const ViewSetSettings& settings, const std::vector<std::array<float, 2>>& azimuthElevationDeg);

    const ViewSetSettings& settings() const { return mSettings; }
    const std::vector<View>& views() const { return mViews; }
    int size() const { return int(mViews.size()); }
    const View& operator[](int i) const { return mViews[size_t(i)]; }
    // An azimuth x elevation grid (what azimuth striding and ring-based tools need).
    bool isGrid() const { return mGrid && mSettings.layout == ViewLayout::AzimuthElevation; }
    // Generated from the settings (any layout), not a list.
    bool fromSettings() const { return mGrid; }
    ViewLayout layout() const { return mSettings.layout; }

    // Elevation angles of the grid rows (degrees), ascending (azimuth x elevation grids).
    std::vector<float> elevationsDeg() const;

    // The stored views surrounding a direction (azimuth/elevation in degrees): bilinear on an
    // azimuth x elevation grid, the grid triangle's three views on an octahedral one.
    SurroundingViews surrounding(float azimuthDeg, float elevationDeg) const;

    nlohmann::json toJson() const;
    static ViewSet fromJson(const nlohmann::json& j); // throws Error on malformed input

  private:
    ViewSetSettings mSettings;
    std::vector<View> mViews;
    bool mGrid = false;
};

// Settings <-> JSON (used by projects); throws Error with the offending key. The layout keys
// are written only for octahedral layouts, so azimuth x elevation documents stay as they were.
nlohmann::json toJson(const ViewSetSettings& s);
ViewSetSettings viewSetSettingsFromJson(const nlohmann::json& j);

// Views the settings give (azimuths x elevations, or N^2), without building the set.
int64_t viewSetViewCount(const ViewSetSettings& s);
// "100 azimuth x 9 elevation", "octahedral 30 x 30", "hemi-octahedral 16 x 16".
std::string describeViewSet(const ViewSetSettings& s);
// JSON names of the layouts: "azimuth-elevation", "octahedral", "hemi-octahedral".
const char* viewLayoutName(ViewLayout layout);

} // namespace eigenpack
