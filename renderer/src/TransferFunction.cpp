#include "eigenpack/renderer/TransferFunction.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace eigenpack {

namespace {

bool inUnit(float v) {
    return std::isfinite(v) && v >= 0.0f && v <= 1.0f;
}

std::string pointLabel(size_t i, const TfPoint& p) {
    std::string s = "transfer function point ";
    s.append(std::to_string(i)).append(" (value ").append(std::to_string(p.value)).append(")");
    return s;
}

void validate(const std::vector<TfPoint>& points, float referenceStep) {
    if (points.empty()) throw Error("transfer function: no points");
    if (!std::isfinite(referenceStep) || referenceStep <= 0.0f)
        throw Error("transfer function: referenceStep must be a positive number, got " +
                    std::to_string(referenceStep));
    for (size_t i = 0; i < points.size(); ++i) {
        const TfPoint& p = points[i];
        if (!inUnit(p.value)) throw Error(pointLabel(i, p) + ": value must lie in [0, 1]");
        if (!inUnit(p.r) || !inUnit(p.g) || !inUnit(p.b))
            throw Error(pointLabel(i, p) + ": colour components must lie in [0, 1]");
        if (!inUnit(p.a)) throw Error(pointLabel(i, p) + ": opacity must lie in [0, 1]");
    }
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

float jsonFloat(const nlohmann::json& j, const char* what, size_t index) {
    if (!j.is_number()) {
        std::string msg = "transfer function JSON: point ";
        msg.append(std::to_string(index)).append(": '").append(what).append("' must be a number");
        throw Error(msg);
    }
    const double d = j.get<double>(); // beyond float range the conversion would be undefined
    return std::fabs(d) <= 3.0e38 ? float(d) : std::numeric_limits<float>::infinity();
}

} // namespace

const char* toString(TfPreset p) {
    switch (p) {
    case TfPreset::CtSkin:
        return "ct-skin";
    case TfPreset::CtBone:
        return "ct-bone";
    case TfPreset::Mri:
        return "mri";
    case TfPreset::Ramp:
        return "ramp";
    }
    return "?";
}

std::optional<TfPreset> tfPresetFromName(std::string_view name) {
    std::string n = lower(name);
    n.erase(std::remove_if(n.begin(), n.end(), [](char c) { return c == '-' || c == '_' || c == ' '; }),
            n.end());
    if (n == "ctskin") return TfPreset::CtSkin;
    if (n == "ctbone") return TfPreset::CtBone;
    if (n == "mri") return TfPreset::Mri;
    if (n == "ramp") return TfPreset::Ramp;
    return std::nullopt;
}

TransferFunction::TransferFunction() : TransferFunction(preset(TfPreset::Ramp)) {}

TransferFunction::TransferFunction(std::vector<TfPoint> points, float refStep)
    : referenceStep(refStep), mPoints(std::move(points)) {
    std::stable_sort(mPoints.begin(), mPoints.end(),
                     [](const TfPoint& a, const TfPoint& b) { return a.value < b.value; });
    validate(mPoints, referenceStep);
}

TfPoint TransferFunction::evaluate(float value) const {
    const TfPoint& first = mPoints.front();
    const TfPoint& last = mPoints.back();
    if (!(value > first.value)) return TfPoint{value, first.r, first.g, first.b, first.a};
    if (value >= last.value) return TfPoint{value, last.r, last.g, last.b, last.a};
    // First point strictly above `value`; its predecessor is at or below (equal values form a step).
    auto hi = std::upper_bound(mPoints.begin(), mPoints.end(), value,
                               [](float v, const TfPoint& p) { return v < p.value; });
    const TfPoint& p1 = *hi;
    const TfPoint& p0 = *(hi - 1);
    float span = p1.value - p0.value;
    float t = span > 0 ? (value - p0.value) / span : 1.0f;
    auto mix = [t](float a, float b) { return a + (b - a) * t; };
    return TfPoint{value, mix(p0.r, p1.r), mix(p0.g, p1.g), mix(p0.b, p1.b), mix(p0.a, p1.a)};
}

nlohmann::json TransferFunction::toJson() const {
    nlohmann::json pts = nlohmann::json::array();
    for (const TfPoint& p : mPoints)
        pts.push_back({{"value", p.value}, {"rgb", {p.r, p.g, p.b}}, {"alpha", p.a}});
    return {{"referenceStep", referenceStep}, {"points", pts}};
}

TransferFunction TransferFunction::fromJson(const nlohmann::json& j) {
    if (!j.is_object()) throw Error("transfer function JSON: expected an object");
    if (j.contains("preset")) {
        if (!j["preset"].is_string()) throw Error("transfer function JSON: 'preset' must be a string");
        std::string name = j["preset"].get<std::string>();
        auto p = tfPresetFromName(name);
        if (!p) throw Error("transfer function JSON: unknown preset '" + name + "'");
        return preset(*p);
    }
    float refStep = kDefaultReferenceStep;
    if (j.contains("referenceStep")) {
        if (!j["referenceStep"].is_number())
            throw Error("transfer function JSON: 'referenceStep' must be a number");
        refStep = jsonFloat(j["referenceStep"], "referenceStep", 0);
    }
    if (!j.contains("points") || !j["points"].is_array())
        throw Error("transfer function JSON: missing 'points' array");
    std::vector<TfPoint> points;
    size_t i = 0;
    for (const auto& jp : j["points"]) {
        if (!jp.is_object()) {
            throw Error("transfer function JSON: point " + std::to_string(i) + " must be an object");
        }
        if (!jp.contains("value") || !jp.contains("rgb") || !jp.contains("alpha")) {
            throw Error("transfer function JSON: point " + std::to_string(i) +
                        " needs 'value', 'rgb' and 'alpha'");
        }
        const auto& rgb = jp["rgb"];
        if (!rgb.is_array() || rgb.size() != 3) {
            throw Error("transfer function JSON: point " + std::to_string(i) + ": 'rgb' must be 3 numbers");
        }
        TfPoint p;
        p.value = jsonFloat(jp["value"], "value", i);
        p.r = jsonFloat(rgb[0], "rgb", i);
        p.g = jsonFloat(rgb[1], "rgb", i);
        p.b = jsonFloat(rgb[2], "rgb", i);
        p.a = jsonFloat(jp["alpha"], "alpha", i);
        points.push_back(p);
        ++i;
    }
    return TransferFunction(std::move(points), refStep);
}

TransferFunction TransferFunction::preset(TfPreset p) {
    // Values are normalised over the source range: headsq_ct (uint16 0..3926) has soft tissue /
    // skin at raw ~500-1200 (0.13-0.31) and bone above ~1200 (0.31+); engine (uint8) is raw / 255.
    switch (p) {
    case TfPreset::CtSkin:
        return TransferFunction({{0.00f, 0.0f, 0.0f, 0.0f, 0.0f},
                                 {0.11f, 0.80f, 0.50f, 0.40f, 0.0f},
                                 {0.15f, 0.90f, 0.65f, 0.55f, 0.10f},
                                 {0.28f, 0.95f, 0.75f, 0.65f, 0.12f},
                                 {0.32f, 1.00f, 0.98f, 0.92f, 0.60f},
                                 {1.00f, 1.00f, 1.00f, 1.00f, 0.85f}});
    case TfPreset::CtBone:
        return TransferFunction({{0.00f, 0.0f, 0.0f, 0.0f, 0.0f},
                                 {0.28f, 0.85f, 0.75f, 0.60f, 0.0f},
                                 {0.34f, 0.92f, 0.86f, 0.76f, 0.35f},
                                 {0.50f, 1.00f, 0.98f, 0.92f, 0.75f},
                                 {1.00f, 1.00f, 1.00f, 1.00f, 0.90f}});
    case TfPreset::Mri:
        return TransferFunction({{0.00f, 0.0f, 0.0f, 0.0f, 0.0f},
                                 {0.08f, 0.30f, 0.30f, 0.35f, 0.0f},
                                 {0.30f, 0.70f, 0.60f, 0.55f, 0.04f},
                                 {0.60f, 0.95f, 0.90f, 0.85f, 0.20f},
                                 {1.00f, 1.00f, 1.00f, 1.00f, 0.45f}});
    case TfPreset::Ramp:
        return TransferFunction({{0.0f, 0.0f, 0.0f, 0.0f, 0.0f}, {1.0f, 1.0f, 1.0f, 1.0f, 0.4f}});
    }
    throw Error("transfer function: unknown preset");
}

} // namespace eigenpack
