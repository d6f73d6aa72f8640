#include "eigenpack/core/ViewSet.h"

#include "eigenpack/core/JsonInt.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/ViewBlend.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>

namespace eigenpack {

namespace {

void validate(const ViewSetSettings& s) {
    if (s.layout != ViewLayout::AzimuthElevation && s.layout != ViewLayout::Octahedral &&
        s.layout != ViewLayout::HemiOctahedral)
        throw Error("view set: unknown layout " + std::to_string(int(s.layout)));
    if (s.layout != ViewLayout::AzimuthElevation &&
        (s.octahedralSize < minOctahedralSide(s.layout) || s.octahedralSize > kMaxOctahedralSide))
        throw Error(std::string("view set: ") + viewLayoutName(s.layout) + " size must be " +
                    std::to_string(minOctahedralSide(s.layout)) + ".." + std::to_string(kMaxOctahedralSide) +
                    ", got " + std::to_string(s.octahedralSize));
    if (s.azimuthCount < 1 || s.azimuthCount > 100000)
        throw Error("view set: azimuth count must be 1..100000, got " + std::to_string(s.azimuthCount));
    if (s.elevationCount < 1 || s.elevationCount > 100000)
        throw Error("view set: elevation count must be 1..100000, got " + std::to_string(s.elevationCount));
    const int64_t views = int64_t(s.azimuthCount) * s.elevationCount;
    if (views > kMaxViewCount)
        throw Error("view set: " + std::to_string(s.azimuthCount) + " x " + std::to_string(s.elevationCount) +
                    " = " + std::to_string(views) + " views exceed the limit of " +
                    std::to_string(kMaxViewCount));
    if (!(s.maxElevationDeg >= 0 && s.maxElevationDeg <= 90))
        throw Error("view set: max elevation must be in [0, 90] degrees");
    if (!(s.fovYDeg > 0 && s.fovYDeg < 179))
        throw Error("view set: field of view must be in (0, 179) degrees");
    if (!(s.boundingRadius > 0 && std::isfinite(s.boundingRadius)))
        throw Error("view set: bounding radius must be positive");
}

View makeView(const ViewSetSettings& s, int index, float az, float el) {
    return View{index, az, el, orbitCamera(az, el, s.boundingRadius, s.projection, s.fovYDeg)};
}

} // namespace

ViewSet::ViewSet(const ViewSetSettings& settings) : mSettings(settings), mGrid(true) {
    validate(settings);
    if (settings.layout != ViewLayout::AzimuthElevation) {
        const std::vector<std::array<float, 2>> azEl =
            octahedralViewDirections(settings.layout, settings.octahedralSize);
        mViews.reserve(azEl.size());
        for (auto [az, el] : azEl)
            mViews.push_back(makeView(settings, int(mViews.size()), az, el));
        return;
    }
    std::vector<float> elevations = elevationsDeg();
    mViews.reserve(size_t(settings.azimuthCount) * elevations.size());
    for (size_t e = 0; e < elevations.size(); ++e)
        for (int a = 0; a < settings.azimuthCount; ++a)
            mViews.push_back(makeView(settings, int(mViews.size()),
                                      360.0f * float(a) / float(settings.azimuthCount), elevations[e]));
}

ViewSet::ViewSet(const ViewSetSettings& settings, const std::vector<std::array<float, 2>>& azEl)
    : mSettings(settings), mGrid(false) {
    validate(settings);
    if (azEl.empty()) throw Error("view set: no views");
    if (azEl.size() > size_t(kMaxViewCount))
        throw Error("view set: " + std::to_string(azEl.size()) + " views exceed the limit of " +
                    std::to_string(kMaxViewCount));
    mViews.reserve(azEl.size());
    for (auto [az, el] : azEl) {
        if (!std::isfinite(az) || !std::isfinite(el) || el < -90 || el > 90)
            throw Error("view set: invalid view direction (azimuth " + std::to_string(az) + ", elevation " +
                        std::to_string(el) + ")");
        mViews.push_back(makeView(settings, int(mViews.size()), wrapAzimuthDeg(az), el));
    }
    mSettings.azimuthCount = int(mViews.size());
    mSettings.elevationCount = 1;
    mSettings.layout = ViewLayout::AzimuthElevation; // a list (a subset of an octahedral set too)
}

std::vector<float> ViewSet::elevationsDeg() const {
    const auto& s = mSettings;
    std::vector<float> out;
    int n = s.elevationCount;
    float lo = s.hemisphere ? 0.0f : -s.maxElevationDeg;
    float hi = s.maxElevationDeg;
    if (n == 1) {
        out.push_back(s.hemisphere ? hi * 0.5f : 0.0f);
        return out;
    }
    for (int e = 0; e < n; ++e)
        out.push_back(lo + (hi - lo) * float(e) / float(n - 1));
    return out;
}

SurroundingViews ViewSet::surrounding(float azimuthDeg, float elevationDeg) const {
    if (mViews.empty()) return {};
    if (!mGrid) {
        std::vector<std::array<float, 2>> azEl;
        azEl.reserve(mViews.size());
        for (const View& v : mViews)
            azEl.push_back({v.azimuthDeg, v.elevationDeg});
        return surroundingScattered(azEl, azimuthDeg, elevationDeg);
    }
    if (mSettings.layout != ViewLayout::AzimuthElevation)
        return surroundingOnOctahedron(mSettings.layout, mSettings.octahedralSize, azimuthDeg, elevationDeg);
    ViewGrid grid;
    grid.azimuthCount = mSettings.azimuthCount;
    grid.elevationsDeg = elevationsDeg();
    return surroundingOnGrid(grid, azimuthDeg, elevationDeg);
}

const char* viewLayoutName(ViewLayout layout) {
    switch (layout) {
    case ViewLayout::Octahedral:
        return "octahedral";
    case ViewLayout::HemiOctahedral:
        return "hemi-octahedral";
    case ViewLayout::AzimuthElevation:
        break;
    }
    return "azimuth-elevation";
}

int64_t viewSetViewCount(const ViewSetSettings& s) {
    if (s.layout != ViewLayout::AzimuthElevation) return int64_t(s.octahedralSize) * s.octahedralSize;
    return int64_t(s.azimuthCount) * s.elevationCount;
}

std::string describeViewSet(const ViewSetSettings& s) {
    if (s.layout != ViewLayout::AzimuthElevation)
        return std::string(viewLayoutName(s.layout)) + " " + std::to_string(s.octahedralSize) + " x " +
               std::to_string(s.octahedralSize);
    return std::to_string(s.azimuthCount) + " azimuth x " + std::to_string(s.elevationCount) + " elevation";
}

nlohmann::json toJson(const ViewSetSettings& s) {
    nlohmann::json j = {
        {"azimuth_count", s.azimuthCount},
        {"elevation_count", s.elevationCount},
        {"hemisphere", s.hemisphere},
        {"max_elevation_deg", s.maxElevationDeg},
        {"projection", s.projection == Projection::Perspective ? "perspective" : "orthographic"},
        {"fov_y_deg", s.fovYDeg},
        {"bounding_radius", s.boundingRadius}};
    if (s.layout != ViewLayout::AzimuthElevation) {
        j["layout"] = viewLayoutName(s.layout);
        j["octahedral_size"] = s.octahedralSize;
    }
    return j;
}

ViewSetSettings viewSetSettingsFromJson(const nlohmann::json& j) {
    if (!j.is_object()) throw Error("view set: expected a JSON object");
    ViewSetSettings s;
    try {
        // Any int here; validate() gives the range its own message.
        s.azimuthCount =
            jsonIntOr<int>(j, "azimuth_count", s.azimuthCount, INT_MIN, INT_MAX, "azimuth_count");
        s.elevationCount =
            jsonIntOr<int>(j, "elevation_count", s.elevationCount, INT_MIN, INT_MAX, "elevation_count");
        s.hemisphere = j.value("hemisphere", s.hemisphere);
        s.maxElevationDeg =
            jsonNumberOr<float>(j, "max_elevation_deg", s.maxElevationDeg, "max_elevation_deg");
        s.fovYDeg = jsonNumberOr<float>(j, "fov_y_deg", s.fovYDeg, "fov_y_deg");
        s.boundingRadius = jsonNumberOr<float>(j, "bounding_radius", s.boundingRadius, "bounding_radius");
        const std::string layout = j.value("layout", std::string("azimuth-elevation"));
        if (layout == "azimuth-elevation")
            s.layout = ViewLayout::AzimuthElevation;
        else if (layout == "octahedral")
            s.layout = ViewLayout::Octahedral;
        else if (layout == "hemi-octahedral")
            s.layout = ViewLayout::HemiOctahedral;
        else
            throw Error("view set: unknown layout '" + layout +
                        "' (azimuth-elevation, octahedral or hemi-octahedral)");
        s.octahedralSize =
            jsonIntOr<int>(j, "octahedral_size", s.octahedralSize, INT_MIN, INT_MAX, "octahedral_size");
        std::string p = j.value("projection", std::string("perspective"));
        if (p == "perspective")
            s.projection = Projection::Perspective;
        else if (p == "orthographic")
            s.projection = Projection::Orthographic;
        else
            throw Error("view set: unknown projection '" + p + "' (perspective or orthographic)");
    } catch (const nlohmann::json::exception& e) {
        throw Error(std::string("view set: ") + e.what());
    } catch (const Error& e) {
        if (std::string_view(e.what()).starts_with("view set: ")) throw;
        throw Error(std::string("view set: ") + e.what());
    }
    validate(s);
    return s;
}

nlohmann::json ViewSet::toJson() const {
    nlohmann::json j = eigenpack::toJson(mSettings);
    j["grid"] = mGrid;
    if (!mGrid) {
        auto& list = j["views"] = nlohmann::json::array();
        for (const auto& v : mViews)
            list.push_back({v.azimuthDeg, v.elevationDeg});
    }
    return j;
}

ViewSet ViewSet::fromJson(const nlohmann::json& j) {
    ViewSetSettings s = viewSetSettingsFromJson(j);
    bool grid = true;
    if (auto it = j.find("grid"); it != j.end()) {
        // value("grid", true) threw json::type_error past every reader's catch (fuzz_imageset_manifest).
        if (!it->is_boolean()) throw Error("view set: 'grid' must be true or false, got " + it->dump());
        grid = it->get<bool>();
    }
    if (grid) return ViewSet(s);
    std::vector<std::array<float, 2>> azEl;
    try {
        const nlohmann::json& views = j.at("views");
        if (views.is_array() && views.size() > size_t(kMaxViewCount))
            throw Error("view set: " + std::to_string(views.size()) + " views exceed the limit of " +
                        std::to_string(kMaxViewCount));
        auto angle = [](const nlohmann::json& a) {
            const double d = a.get<double>(); // a non-number throws json::type_error
            // Out of float range is undefined in the conversion; ViewSet rejects the infinity.
            return std::fabs(d) <= 3.0e38 ? float(d) : std::numeric_limits<float>::infinity();
        };
        for (const auto& v : views)
            azEl.push_back({angle(v.at(0)), angle(v.at(1))});
    } catch (const nlohmann::json::exception& e) {
        throw Error(std::string("view set: bad 'views' list: ") + e.what());
    }
    return ViewSet(s, azEl);
}

} // namespace eigenpack
