// A spherical set of views: azimuth x elevation grid of orbit cameras around the volume.
// Thesis default: 100 azimuths x 9 elevations = 900 views, 3.6 deg and 20 deg apart,
// elevations -80 ... +80 deg. Views are ordered elevation-major: index = e * azimuthCount + a.
#pragma once

#include "eigenpack/core/Camera.h"
#include "eigenpack/player/NovelView.h" // SurroundingViews

#include <array>
#include <nlohmann/json_fwd.hpp>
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
    int azimuthCount = 100;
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
    bool isGrid() const { return mGrid; }

    // Elevation angles of the grid rows (degrees), ascending.
    std::vector<float> elevationsDeg() const;

    // The stored views surrounding a direction (azimuth/elevation in degrees).
    SurroundingViews surrounding(float azimuthDeg, float elevationDeg) const;

    nlohmann::json toJson() const;
    static ViewSet fromJson(const nlohmann::json& j); // throws Error on malformed input

  private:
    ViewSetSettings mSettings;
    std::vector<View> mViews;
    bool mGrid = false;
};

// Settings <-> JSON (used by projects); throws Error with the offending key.
nlohmann::json toJson(const ViewSetSettings& s);
ViewSetSettings viewSetSettingsFromJson(const nlohmann::json& j);

} // namespace eigenpack
