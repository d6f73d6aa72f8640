#include "eigenpack/player/ViewBlend.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace eigenpack {

namespace {

constexpr float kDegToRad = 3.14159265358979323846f / 180.0f;
constexpr float kGridTolerance = 1e-3f;

} // namespace

float wrapAzimuthDeg(float a) {
    const float w = std::fmod(a, 360.0f);
    return w < 0 ? w + 360.0f : w;
}

float viewAngleBetween(float az0, float el0, float az1, float el1) {
    auto dir = [](float az, float el, float out[3]) {
        const float a = az * kDegToRad, e = el * kDegToRad;
        out[0] = std::cos(e) * std::sin(a);
        out[1] = std::sin(e);
        out[2] = std::cos(e) * std::cos(a);
    };
    float d0[3], d1[3];
    dir(az0, el0, d0);
    dir(az1, el1, d1);
    const float c = std::clamp(d0[0] * d1[0] + d0[1] * d1[1] + d0[2] * d1[2], -1.0f, 1.0f);
    return std::acos(c);
}

std::optional<ViewGrid> detectViewGrid(std::span<const std::array<float, 2>> azEl) {
    if (azEl.empty()) return std::nullopt;
    // Azimuths per ring: the views before the elevation first changes.
    size_t perRing = 1;
    while (perRing < azEl.size() && std::fabs(azEl[perRing][1] - azEl[0][1]) <= kGridTolerance)
        ++perRing;
    if (azEl.size() % perRing != 0) return std::nullopt;
    ViewGrid grid;
    grid.azimuthCount = int(perRing);
    const size_t rings = azEl.size() / perRing;
    for (size_t e = 0; e < rings; ++e) {
        const float el = azEl[e * perRing][1];
        for (size_t a = 0; a < perRing; ++a) {
            const auto& v = azEl[e * perRing + a];
            const float expected = 360.0f * float(a) / float(perRing);
            if (std::fabs(v[1] - el) > kGridTolerance || std::fabs(v[0] - expected) > kGridTolerance)
                return std::nullopt;
        }
        grid.elevationsDeg.push_back(el);
    }
    for (size_t e = 1; e < rings; ++e) {
        const float step = (grid.elevationsDeg.back() - grid.elevationsDeg.front()) / float(rings - 1);
        if (!(step > 0) || std::fabs(grid.elevationsDeg[e] - (grid.elevationsDeg.front() + step * float(e))) >
                               kGridTolerance * 10)
            return std::nullopt;
    }
    return grid;
}

SurroundingViews surroundingOnGrid(const ViewGrid& grid, float azimuthDeg, float elevationDeg) {
    SurroundingViews r;
    const int nAz = grid.azimuthCount;
    if (nAz < 1 || grid.elevationsDeg.empty()) return r;
    const float aStep = 360.0f / float(nAz);
    const float af = wrapAzimuthDeg(azimuthDeg) / aStep;
    const int a0 = int(std::floor(af)) % nAz;
    const int a1 = (a0 + 1) % nAz;
    float ta = af - std::floor(af);
    if (nAz == 1) ta = 0;

    const std::vector<float>& el = grid.elevationsDeg;
    int e0 = 0, e1 = 0;
    float te = 0;
    if (el.size() > 1) {
        const float clamped = std::clamp(elevationDeg, el.front(), el.back());
        const float step = (el.back() - el.front()) / float(el.size() - 1);
        const float ef = (clamped - el.front()) / step;
        e0 = std::min(int(std::floor(ef)), int(el.size()) - 2);
        e1 = e0 + 1;
        te = std::clamp(ef - float(e0), 0.0f, 1.0f);
    }

    auto add = [&](int e, int a, float w) {
        if (w <= 0) return;
        const int idx = e * nAz + a;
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

SurroundingViews surroundingScattered(std::span<const std::array<float, 2>> azEl, float azimuthDeg,
                                      float elevationDeg) {
    SurroundingViews r;
    if (azEl.empty()) return r;
    std::vector<std::pair<float, int>> d;
    d.reserve(azEl.size());
    for (size_t i = 0; i < azEl.size(); ++i)
        d.push_back({viewAngleBetween(azimuthDeg, elevationDeg, azEl[i][0], azEl[i][1]), int(i)});
    const size_t n = std::min<size_t>(4, d.size());
    std::partial_sort(d.begin(), d.begin() + long(n), d.end());
    if (d[0].first < 1e-6f) {
        r.index[0] = d[0].second;
        r.weight[0] = 1;
        r.count = 1;
        return r;
    }
    float sum = 0;
    for (size_t i = 0; i < n; ++i)
        sum += 1.0f / d[i].first;
    for (size_t i = 0; i < n; ++i) {
        r.index[i] = d[i].second;
        r.weight[i] = (1.0f / d[i].first) / sum;
    }
    r.count = int(n);
    return r;
}

SurroundingViews nearestView(std::span<const std::array<float, 2>> azEl, float azimuthDeg,
                             float elevationDeg) {
    SurroundingViews r;
    float best = 1e30f;
    for (size_t i = 0; i < azEl.size(); ++i) {
        const float a = viewAngleBetween(azimuthDeg, elevationDeg, azEl[i][0], azEl[i][1]);
        if (a < best) {
            best = a;
            r.index[0] = int(i);
        }
    }
    if (!azEl.empty()) {
        r.weight[0] = 1;
        r.count = 1;
    }
    return r;
}

} // namespace eigenpack
