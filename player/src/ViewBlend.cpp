#include "eigenpack/player/ViewBlend.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace eigenpack {

namespace {

constexpr float kDegToRad = 3.14159265358979323846f / 180.0f;
constexpr double kPiD = 3.14159265358979323846;
constexpr float kGridTolerance = 1e-3f;

std::array<double, 3> directionOf(float azimuthDeg, float elevationDeg) {
    const double a = double(azimuthDeg) * kPiD / 180.0, e = double(elevationDeg) * kPiD / 180.0;
    return {std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)};
}

double signOf(double x) {
    return x < 0 ? -1.0 : 1.0;
}

bool validSide(ViewLayout layout, int side) {
    return (layout == ViewLayout::Octahedral || layout == ViewLayout::HemiOctahedral) &&
           side >= minOctahedralSide(layout) && side <= kMaxOctahedralSide;
}

// Adds weight w of view idx, merging repeats and dropping zero weights.
void addWeight(SurroundingViews& r, int idx, float w) {
    if (!(w > 0)) return;
    for (int i = 0; i < r.count; ++i)
        if (r.index[size_t(i)] == idx) {
            r.weight[size_t(i)] += w;
            return;
        }
    r.index[size_t(r.count)] = idx;
    r.weight[size_t(r.count)] = w;
    ++r.count;
}

std::optional<ViewGrid> detectAzimuthElevation(std::span<const std::array<float, 2>> azEl);

// The octahedral grid that the directions form, when they are one of `layout`'s N x N grids.
std::optional<ViewGrid> detectOctahedral(std::span<const std::array<float, 2>> azEl, ViewLayout layout) {
    const int side = int(std::lround(std::sqrt(double(azEl.size()))));
    if (firstViewOffOctahedralGrid(azEl, layout, side) >= 0) return std::nullopt;
    ViewGrid grid;
    grid.layout = layout;
    grid.side = side;
    return grid;
}

} // namespace

int minOctahedralSide(ViewLayout layout) {
    return layout == ViewLayout::HemiOctahedral ? 2 : 3;
}

std::array<double, 3> octahedralGridDirection(ViewLayout layout, int side, int column, int row) {
    const double u = 2.0 * double(column) / double(side - 1) - 1.0;
    const double v = 2.0 * double(row) / double(side - 1) - 1.0;
    double x, y, z;
    if (layout == ViewLayout::HemiOctahedral) {
        x = (u + v) * 0.5;
        z = (u - v) * 0.5;
        y = 1.0 - std::fabs(x) - std::fabs(z);
    } else {
        x = u;
        z = v;
        y = 1.0 - std::fabs(u) - std::fabs(v);
        if (y < 0) { // the lower half, folded out to the square's corners
            x = (1.0 - std::fabs(v)) * signOf(u);
            z = (1.0 - std::fabs(u)) * signOf(v);
        }
    }
    const double n = std::sqrt(x * x + y * y + z * z);
    // +0 for exact zeros (a folded -0 would turn the pole's azimuth by 180 degrees, and with it
    // the camera's up vector there).
    return {x / n + 0.0, y / n + 0.0, z / n + 0.0};
}

std::vector<std::array<float, 2>> octahedralViewDirections(ViewLayout layout, int side) {
    if (!validSide(layout, side))
        throw Error("view set: octahedral size must be " + std::to_string(minOctahedralSide(layout)) + ".." +
                    std::to_string(kMaxOctahedralSide) + ", got " + std::to_string(side));
    std::vector<std::array<float, 2>> out;
    out.reserve(size_t(side) * size_t(side));
    for (int r = 0; r < side; ++r)
        for (int c = 0; c < side; ++c) {
            const std::array<double, 3> d = octahedralGridDirection(layout, side, c, r);
            const bool pole = std::fabs(d[0]) < 1e-12 && std::fabs(d[2]) < 1e-12;
            float az = pole ? 0.0f : float(std::atan2(d[0], d[2]) * 180.0 / kPiD);
            if (az < 0) az += 360.0f;
            if (az >= 360.0f) az = 0.0f;
            const float el = float(std::asin(std::clamp(d[1], -1.0, 1.0)) * 180.0 / kPiD);
            out.push_back({az, el});
        }
    return out;
}

int64_t firstViewOffOctahedralGrid(std::span<const std::array<float, 2>> azEl, ViewLayout layout, int side) {
    if (!validSide(layout, side) || int64_t(side) * side != int64_t(azEl.size())) return int64_t(azEl.size());
    // 1e-3 degrees as a chord, the tolerance detectViewGrid gives azimuth x elevation grids.
    const double tolerance = 1e-3 * kPiD / 180.0;
    for (int r = 0; r < side; ++r)
        for (int c = 0; c < side; ++c) {
            const size_t i = size_t(r) * size_t(side) + size_t(c);
            const std::array<double, 3> d = directionOf(azEl[i][0], azEl[i][1]);
            const std::array<double, 3> e = octahedralGridDirection(layout, side, c, r);
            const double dx = d[0] - e[0], dy = d[1] - e[1], dz = d[2] - e[2];
            if (!(dx * dx + dy * dy + dz * dz <= tolerance * tolerance)) return int64_t(i);
        }
    return -1;
}

std::array<double, 2> octahedralMapOf(ViewLayout layout, float azimuthDeg, float elevationDeg) {
    std::array<double, 3> d = directionOf(azimuthDeg, elevationDeg);
    double x = d[0], y = d[1], z = d[2];
    if (layout == ViewLayout::HemiOctahedral) {
        y = std::max(y, 0.0); // below the horizon: the horizon
        double s = std::fabs(x) + y + std::fabs(z);
        if (!(s > 1e-300)) return {0.0, 0.0};
        x /= s;
        z /= s;
        return {x + z, x - z};
    }
    const double s = std::fabs(x) + std::fabs(y) + std::fabs(z);
    x /= s;
    y /= s;
    z /= s;
    if (y >= 0) return {x, z};
    return {(1.0 - std::fabs(z)) * signOf(x), (1.0 - std::fabs(x)) * signOf(z)};
}

SurroundingViews surroundingOnOctahedron(ViewLayout layout, int side, float azimuthDeg, float elevationDeg) {
    SurroundingViews r;
    if (!validSide(layout, side)) return r;
    const std::array<double, 2> uv = octahedralMapOf(layout, azimuthDeg, elevationDeg);
    const double cells = double(side - 1);
    // A direction given as a stored view's float (azimuth, elevation) lands within about 5e-7 rad of
    // its grid point: snap that close so it comes back alone, weight exactly 1.
    const double snap = 1e-5 * cells;
    auto gridCoordinate = [&](double t, int& cell, double& f) {
        double g = (t + 1.0) * 0.5 * cells;
        g = g > 0 ? std::min(g, cells) : 0.0; // NaN (a NaN direction) too
        if (std::fabs(g - std::round(g)) < snap) g = std::round(g);
        cell = std::min(int(std::floor(g)), side - 2);
        f = std::clamp(g - double(cell), 0.0, 1.0);
    };
    int c = 0, w = 0;
    double fx = 0, fy = 0;
    gridCoordinate(uv[0], c, fx);
    gridCoordinate(uv[1], w, fy);
    // Split the cell along the diagonal parallel to the octahedron's edges in its quadrant: the
    // direction is linear in (u, v) on each face, so the triangles never straddle a fold.
    const double uc = 2.0 * (double(c) + 0.5) / cells - 1.0, vc = 2.0 * (double(w) + 0.5) / cells - 1.0;
    const bool sameSigns = uc * vc > 0;
    const bool antiDiagonal = layout == ViewLayout::Octahedral ? sameSigns : !sameSigns;
    const int i00 = w * side + c, i10 = i00 + 1, i01 = i00 + side, i11 = i01 + 1;
    if (antiDiagonal) { // corners (1, 0) and (0, 1) share the diagonal
        if (fx + fy <= 1.0) {
            addWeight(r, i00, float(1.0 - fx - fy));
            addWeight(r, i10, float(fx));
            addWeight(r, i01, float(fy));
        } else {
            addWeight(r, i11, float(fx + fy - 1.0));
            addWeight(r, i10, float(1.0 - fy));
            addWeight(r, i01, float(1.0 - fx));
        }
    } else if (fx >= fy) { // corners (0, 0) and (1, 1) share the diagonal
        addWeight(r, i00, float(1.0 - fx));
        addWeight(r, i10, float(fx - fy));
        addWeight(r, i11, float(fy));
    } else {
        addWeight(r, i00, float(1.0 - fy));
        addWeight(r, i01, float(fy - fx));
        addWeight(r, i11, float(fx));
    }
    if (r.count == 0) addWeight(r, i00, 1.0f);
    // Weights computed in double and rounded: renormalise so they sum to 1 in float too.
    float sum = 0;
    for (int i = 0; i < r.count; ++i)
        sum += r.weight[size_t(i)];
    for (int i = 0; i < r.count; ++i)
        r.weight[size_t(i)] /= sum;
    return r;
}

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
    if (auto grid = detectAzimuthElevation(azEl)) return grid;
    if (auto grid = detectOctahedral(azEl, ViewLayout::Octahedral)) return grid;
    return detectOctahedral(azEl, ViewLayout::HemiOctahedral);
}

namespace {

std::optional<ViewGrid> detectAzimuthElevation(std::span<const std::array<float, 2>> azEl) {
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

} // namespace

SurroundingViews surroundingOnGrid(const ViewGrid& grid, float azimuthDeg, float elevationDeg) {
    if (grid.layout != ViewLayout::AzimuthElevation)
        return surroundingOnOctahedron(grid.layout, grid.side, azimuthDeg, elevationDeg);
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

    auto add = [&](int e, int a, float w) { addWeight(r, e * nAz + a, w); };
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
