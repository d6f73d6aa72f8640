#include "eigenpack/core/ViewSet.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/ViewBlend.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace eigenpack {

namespace {

void validate(const ViewSetSettings& s) {
    if (s.azimuthCount < 1 || s.azimuthCount > 100000)
        throw Error("view set: azimuth count must be 1..100000, got " + std::to_string(s.azimuthCount));
    if (s.elevationCount < 1 || s.elevationCount > 100000)
        throw Error("view set: elevation count must be 1..100000, got " + std::to_string(s.elevationCount));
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
    for (auto [az, el] : azEl) {
        if (!std::isfinite(az) || !std::isfinite(el) || el < -90 || el > 90)
            throw Error("view set: invalid view direction (azimuth " + std::to_string(az) + ", elevation " +
                        std::to_string(el) + ")");
        mViews.push_back(makeView(settings, int(mViews.size()), wrapAzimuthDeg(az), el));
    }
    mSettings.azimuthCount = int(mViews.size());
    mSettings.elevationCount = 1;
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
    return surroundingOnGrid(ViewGrid{mSettings.azimuthCount, elevationsDeg()}, azimuthDeg, elevationDeg);
}

nlohmann::json toJson(const ViewSetSettings& s) {
    return {{"azimuth_count", s.azimuthCount},
            {"elevation_count", s.elevationCount},
            {"hemisphere", s.hemisphere},
            {"max_elevation_deg", s.maxElevationDeg},
            {"projection", s.projection == Projection::Perspective ? "perspective" : "orthographic"},
            {"fov_y_deg", s.fovYDeg},
            {"bounding_radius", s.boundingRadius}};
}

ViewSetSettings viewSetSettingsFromJson(const nlohmann::json& j) {
    if (!j.is_object()) throw Error("view set: expected a JSON object");
    ViewSetSettings s;
    try {
        s.azimuthCount = j.value("azimuth_count", s.azimuthCount);
        s.elevationCount = j.value("elevation_count", s.elevationCount);
        s.hemisphere = j.value("hemisphere", s.hemisphere);
        s.maxElevationDeg = j.value("max_elevation_deg", s.maxElevationDeg);
        s.fovYDeg = j.value("fov_y_deg", s.fovYDeg);
        s.boundingRadius = j.value("bounding_radius", s.boundingRadius);
        std::string p = j.value("projection", std::string("perspective"));
        if (p == "perspective")
            s.projection = Projection::Perspective;
        else if (p == "orthographic")
            s.projection = Projection::Orthographic;
        else
            throw Error("view set: unknown projection '" + p + "' (perspective or orthographic)");
    } catch (const nlohmann::json::exception& e) {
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
    if (j.value("grid", true)) return ViewSet(s);
    std::vector<std::array<float, 2>> azEl;
    try {
        for (const auto& v : j.at("views"))
            azEl.push_back({v.at(0).get<float>(), v.at(1).get<float>()});
    } catch (const nlohmann::json::exception& e) {
        throw Error(std::string("view set: bad 'views' list: ") + e.what());
    }
    return ViewSet(s, azEl);
}

} // namespace eigenpack
