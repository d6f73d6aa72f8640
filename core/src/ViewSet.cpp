#include "eigenpack/core/ViewSet.h"

#include "eigenpack/player/Error.h"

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
    if (!(s.fovYDeg > 0 && s.fovYDeg < 179)) throw Error("view set: field of view must be in (0, 179) degrees");
    if (!(s.boundingRadius > 0 && std::isfinite(s.boundingRadius)))
        throw Error("view set: bounding radius must be positive");
}

float wrap360(float a) {
    float w = std::fmod(a, 360.0f);
    return w < 0 ? w + 360.0f : w;
}

// Great-circle angle between two directions given in degrees.
float angleBetween(float az0, float el0, float az1, float el1) {
    auto dir = [](float az, float el) {
        float a = degToRad(az), e = degToRad(el);
        return Vec3{std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)};
    };
    float c = std::clamp(dot(dir(az0, el0), dir(az1, el1)), -1.0f, 1.0f);
    return std::acos(c);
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
            mViews.push_back(makeView(settings, int(mViews.size()), 360.0f * float(a) / float(settings.azimuthCount),
                                      elevations[e]));
}

ViewSet::ViewSet(const ViewSetSettings& settings, const std::vector<std::array<float, 2>>& azEl)
    : mSettings(settings), mGrid(false) {
    validate(settings);
    if (azEl.empty()) throw Error("view set: no views");
    for (auto [az, el] : azEl) {
        if (!std::isfinite(az) || !std::isfinite(el) || el < -90 || el > 90)
            throw Error("view set: invalid view direction (azimuth " + std::to_string(az) + ", elevation " +
                        std::to_string(el) + ")");
        mViews.push_back(makeView(settings, int(mViews.size()), wrap360(az), el));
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
    for (int e = 0; e < n; ++e) out.push_back(lo + (hi - lo) * float(e) / float(n - 1));
    return out;
}

SurroundingViews ViewSet::surrounding(float azimuthDeg, float elevationDeg) const {
    SurroundingViews r;
    if (mViews.empty()) return r;
    if (!mGrid) {
        // Scattered views: the (up to) 4 nearest by angle, inverse-distance weights.
        std::vector<std::pair<float, int>> d;
        for (const auto& v : mViews)
            d.push_back({angleBetween(azimuthDeg, elevationDeg, v.azimuthDeg, v.elevationDeg), v.index});
        size_t n = std::min<size_t>(4, d.size());
        std::partial_sort(d.begin(), d.begin() + long(n), d.end());
        if (d[0].first < 1e-6f) {
            r.index[0] = d[0].second;
            r.weight[0] = 1;
            r.count = 1;
            return r;
        }
        float sum = 0;
        for (size_t i = 0; i < n; ++i) sum += 1.0f / d[i].first;
        for (size_t i = 0; i < n; ++i) {
            r.index[i] = d[i].second;
            r.weight[i] = (1.0f / d[i].first) / sum;
        }
        r.count = int(n);
        return r;
    }

    const int nAz = mSettings.azimuthCount;
    float aStep = 360.0f / float(nAz);
    float af = wrap360(azimuthDeg) / aStep;
    int a0 = int(std::floor(af)) % nAz;
    int a1 = (a0 + 1) % nAz;
    float ta = af - std::floor(af);
    if (nAz == 1) ta = 0;

    std::vector<float> el = elevationsDeg();
    int e0 = 0, e1 = 0;
    float te = 0;
    if (el.size() > 1) {
        float clamped = std::clamp(elevationDeg, el.front(), el.back());
        float step = (el.back() - el.front()) / float(el.size() - 1);
        float ef = (clamped - el.front()) / step;
        e0 = std::min(int(std::floor(ef)), int(el.size()) - 2);
        e1 = e0 + 1;
        te = std::clamp(ef - float(e0), 0.0f, 1.0f);
    }

    auto add = [&](int e, int a, float w) {
        if (w <= 0) return;
        int idx = e * nAz + a;
        for (int i = 0; i < r.count; ++i)
            if (r.index[size_t(i)] == idx) {
                r.weight[size_t(i)] += w;
                return;
            }
        r.index[size_t(r.count)] = idx;
        r.weight[size_t(r.count)] = w;
        ++r.count;
    };
    add(e0, a0, (1 - ta) * (1 - te));
    add(e0, a1, ta * (1 - te));
    add(e1, a0, (1 - ta) * te);
    add(e1, a1, ta * te);
    if (r.count == 0) add(e0, a0, 1.0f);
    return r;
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
        if (p == "perspective") s.projection = Projection::Perspective;
        else if (p == "orthographic") s.projection = Projection::Orthographic;
        else throw Error("view set: unknown projection '" + p + "' (perspective or orthographic)");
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
        for (const auto& v : mViews) list.push_back({v.azimuthDeg, v.elevationDeg});
    }
    return j;
}

ViewSet ViewSet::fromJson(const nlohmann::json& j) {
    ViewSetSettings s = viewSetSettingsFromJson(j);
    if (j.value("grid", true)) return ViewSet(s);
    std::vector<std::array<float, 2>> azEl;
    try {
        for (const auto& v : j.at("views")) azEl.push_back({v.at(0).get<float>(), v.at(1).get<float>()});
    } catch (const nlohmann::json::exception& e) {
        throw Error(std::string("view set: bad 'views' list: ") + e.what());
    }
    return ViewSet(s, azEl);
}

} // namespace eigenpack
