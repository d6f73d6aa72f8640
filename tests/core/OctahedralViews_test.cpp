// Octahedral and hemi-octahedral view sets (ViewBlend.h, ViewSet.h): the grid's directions, the
// barycentric blend of a grid triangle's three views (weights >= 0 summing to 1, a stored
// direction alone with weight 1, continuous across triangle edges and the fold of the square's
// border), the JSON and the pack's VSET section, and a bake -> pack -> player round trip.
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

using namespace eigenpack;

namespace {

constexpr float kDeg = 3.14159265f / 180.0f;

ViewSet octahedralSet(ViewLayout layout, int side) {
    ViewSetSettings s;
    s.layout = layout;
    s.octahedralSize = side;
    return ViewSet(s);
}

std::array<double, 3> dirOf(float az, float el) {
    const double a = double(az) * kDeg, e = double(el) * kDeg;
    return {std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)};
}

double chord(float az0, float el0, float az1, float el1) {
    const auto a = dirOf(az0, el0), b = dirOf(az1, el1);
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                     (a[2] - b[2]) * (a[2] - b[2]));
}

// The weights keyed by the stored views' directions (rounded), so the two mirrored copies of a
// fold point count as one: what continuity across the fold means for the blended image.
std::map<std::array<long, 3>, double> weightsByDirection(const ViewSet& vs, const SurroundingViews& s) {
    std::map<std::array<long, 3>, double> out;
    for (int k = 0; k < s.count; ++k) {
        const View& v = vs[s.index[size_t(k)]];
        const auto d = dirOf(v.azimuthDeg, v.elevationDeg);
        out[{std::lround(d[0] * 1e4), std::lround(d[1] * 1e4), std::lround(d[2] * 1e4)}] +=
            s.weight[size_t(k)];
    }
    return out;
}

double l1Distance(const std::map<std::array<long, 3>, double>& a,
                  const std::map<std::array<long, 3>, double>& b) {
    double d = 0;
    for (const auto& [key, w] : a) {
        auto it = b.find(key);
        d += std::fabs(w - (it == b.end() ? 0.0 : it->second));
    }
    for (const auto& [key, w] : b)
        if (!a.count(key)) d += w;
    return d;
}

} // namespace

TEST(OctahedralViews, GridDirectionsCoverTheSphereOrTheUpperHemisphere) {
    for (int side : {3, 4, 9, 16}) {
        const ViewSet full = octahedralSet(ViewLayout::Octahedral, side);
        ASSERT_EQ(full.size(), side * side);
        EXPECT_FALSE(full.isGrid()) << "not an azimuth x elevation grid";
        // Corners: straight down; the centre (odd sides): straight up.
        for (int i : {0, side - 1, side * (side - 1), side * side - 1})
            EXPECT_NEAR(full[i].elevationDeg, -90.0f, 1e-4f) << side;
        if (side % 2 == 1) {
            EXPECT_NEAR(full[side * side / 2].elevationDeg, 90.0f, 1e-4f);
        }
        float lowest = 90, highest = -90;
        for (const View& v : full.views()) {
            lowest = std::min(lowest, v.elevationDeg);
            highest = std::max(highest, v.elevationDeg);
            EXPECT_GE(v.azimuthDeg, 0.0f);
            EXPECT_LT(v.azimuthDeg, 360.0f);
            // The camera looks at the origin from the view's direction.
            const Vec3 e = normalize(v.camera.eye);
            const auto d = dirOf(v.azimuthDeg, v.elevationDeg);
            EXPECT_NEAR(e.x, d[0], 1e-5);
            EXPECT_NEAR(e.y, d[1], 1e-5);
            EXPECT_NEAR(e.z, d[2], 1e-5);
        }
        EXPECT_LT(lowest, -89.9f);
        const ViewSet hemi = octahedralSet(ViewLayout::HemiOctahedral, side);
        for (const View& v : hemi.views())
            EXPECT_GE(v.elevationDeg, -1e-4f);
        if (side % 2 == 1) {
            EXPECT_NEAR(hemi[side * side / 2].elevationDeg, 90.0f, 1e-4f);
        }
    }
}

TEST(OctahedralViews, BorderPointsOfTheFullOctahedronComeInMirroredPairs) {
    const int n = 7;
    const ViewSet vs = octahedralSet(ViewLayout::Octahedral, n);
    auto same = [&](int a, int b) {
        const auto da = dirOf(vs[a].azimuthDeg, vs[a].elevationDeg),
                   db = dirOf(vs[b].azimuthDeg, vs[b].elevationDeg);
        return std::fabs(da[0] - db[0]) + std::fabs(da[1] - db[1]) + std::fabs(da[2] - db[2]) < 1e-5;
    };
    for (int c = 0; c < n; ++c) {
        EXPECT_TRUE(same(c, n - 1 - c)) << "bottom row, column " << c;
        EXPECT_TRUE(same((n - 1) * n + c, (n - 1) * n + n - 1 - c)) << "top row";
        EXPECT_TRUE(same(c * n, (n - 1 - c) * n)) << "left column";
    }
    EXPECT_FALSE(same(n + 1, n + 2)) << "inner points are distinct";
}

TEST(OctahedralViews, AStoredDirectionIsThatViewAloneWithWeightOne) {
    for (ViewLayout layout : {ViewLayout::Octahedral, ViewLayout::HemiOctahedral})
        for (int side : {3, 8, 30, 101}) {
            const ViewSet vs = octahedralSet(layout, side);
            for (const View& v : vs.views()) {
                const SurroundingViews s = vs.surrounding(v.azimuthDeg, v.elevationDeg);
                ASSERT_EQ(s.count, 1) << viewLayoutName(layout) << " " << side << " view " << v.index;
                EXPECT_EQ(s.weight[0], 1.0f);
                // Itself, or its mirrored twin on the fold (the same direction).
                const View& got = vs[s.index[0]];
                EXPECT_LT(chord(got.azimuthDeg, got.elevationDeg, v.azimuthDeg, v.elevationDeg), 1e-6);
                if (got.index != v.index) {
                    EXPECT_EQ(layout, ViewLayout::Octahedral);
                    const int c = v.index % side, r = v.index / side;
                    EXPECT_TRUE(c == 0 || r == 0 || c == side - 1 || r == side - 1) << "only border points";
                }
            }
        }
}

TEST(OctahedralViews, WeightsAreBarycentricOverThreeNeighbouringViews) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> az(-400.0f, 400.0f), el(-90.0f, 90.0f);
    for (ViewLayout layout : {ViewLayout::Octahedral, ViewLayout::HemiOctahedral}) {
        const int side = 9;
        const ViewSet vs = octahedralSet(layout, side);
        const double cellAngle = 2.0 * 3.14159265 / double(side - 1) * 1.5; // generous: cells are not uniform
        for (int i = 0; i < 3000; ++i) {
            const float a = az(rng), e = el(rng);
            const SurroundingViews s = vs.surrounding(a, e);
            ASSERT_GE(s.count, 1);
            ASSERT_LE(s.count, 3);
            float sum = 0;
            for (int k = 0; k < s.count; ++k) {
                EXPECT_GE(s.weight[size_t(k)], 0.0f);
                sum += s.weight[size_t(k)];
                const int idx = s.index[size_t(k)];
                ASSERT_GE(idx, 0);
                ASSERT_LT(idx, vs.size());
                // Below the horizon a hemi set blends the horizon, the nearest it has.
                const float target = layout == ViewLayout::HemiOctahedral ? std::max(e, 0.0f) : e;
                EXPECT_LT(viewAngleBetween(vs[idx].azimuthDeg, vs[idx].elevationDeg, a, target), cellAngle);
            }
            EXPECT_NEAR(sum, 1.0f, 1e-6f);
            // The three views lie in one grid cell.
            if (s.count > 1) {
                int cMin = side, cMax = -1, rMin = side, rMax = -1;
                for (int k = 0; k < s.count; ++k) {
                    cMin = std::min(cMin, s.index[size_t(k)] % side),
                    cMax = std::max(cMax, s.index[size_t(k)] % side);
                    rMin = std::min(rMin, s.index[size_t(k)] / side),
                    rMax = std::max(rMax, s.index[size_t(k)] / side);
                }
                EXPECT_LE(cMax - cMin, 1);
                EXPECT_LE(rMax - rMin, 1);
            }
            // Barycentric: the weighted map positions of the three views give the direction's own.
            const auto uv = octahedralMapOf(layout, a, e);
            double u = 0, v = 0;
            for (int k = 0; k < s.count; ++k) {
                u += s.weight[size_t(k)] * (2.0 * (s.index[size_t(k)] % side) / (side - 1) - 1.0);
                v += s.weight[size_t(k)] * (2.0 * (s.index[size_t(k)] / side) / (side - 1) - 1.0);
            }
            EXPECT_NEAR(u, uv[0], 1e-4) << a << " " << e;
            EXPECT_NEAR(v, uv[1], 1e-4) << a << " " << e;
        }
    }
}

TEST(OctahedralViews, BlendIsContinuousAcrossEdgesAndTheFold) {
    // Small steps along many great circles: the weights (per stored direction) change by at most a
    // small multiple of the step, on triangle edges, cell edges, the equator and the border fold.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    for (ViewLayout layout : {ViewLayout::Octahedral, ViewLayout::HemiOctahedral}) {
        const int side = 7;
        const ViewSet vs = octahedralSet(layout, side);
        const double stepRad = 1e-4;
        double worst = 0;
        for (int path = 0; path < 60; ++path) {
            // A great circle through two random points.
            std::array<double, 3> p{unit(rng), unit(rng), unit(rng)}, q{unit(rng), unit(rng), unit(rng)};
            auto norm = [](std::array<double, 3>& x) {
                const double n = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
                for (double& c : x)
                    c /= n;
            };
            norm(p);
            const double dot = p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
            for (int c = 0; c < 3; ++c)
                q[size_t(c)] -= dot * p[size_t(c)];
            norm(q);
            std::map<std::array<long, 3>, double> previous;
            for (int i = 0; i <= int(2 * 3.14159265 / stepRad / 50); ++i) {
                const double t = double(i) * stepRad * 50; // sample every 50 steps ...
                for (int j = 0; j < 2; ++j) {              // ... as a pair one step apart
                    const double tt = t + j * stepRad;
                    const double x = std::cos(tt) * p[0] + std::sin(tt) * q[0];
                    const double y = std::cos(tt) * p[1] + std::sin(tt) * q[1];
                    const double z = std::cos(tt) * p[2] + std::sin(tt) * q[2];
                    // Below the horizon a hemi set blends the horizon point towards the direction's
                    // azimuth: continuous everywhere but at the nadir itself.
                    if (layout == ViewLayout::HemiOctahedral && y < -0.99) {
                        previous.clear();
                        break;
                    }
                    const float a = float(std::atan2(x, z) / kDeg);
                    const float e = float(std::asin(std::clamp(y, -1.0, 1.0)) / kDeg);
                    const auto w = weightsByDirection(vs, vs.surrounding(a, e));
                    if (j == 1 && !previous.empty()) worst = std::max(worst, l1Distance(w, previous));
                    previous = w;
                }
            }
        }
        // A step of 1e-4 rad is 1/1000 of a cell or less here: weights may move by a few 1e-3.
        EXPECT_LT(worst, 0.01) << viewLayoutName(layout);
    }
}

TEST(OctahedralViews, SettingsRoundTripThroughJsonAndBadOnesAreRejected) {
    ViewSetSettings s;
    s.layout = ViewLayout::HemiOctahedral;
    s.octahedralSize = 12;
    const nlohmann::json j = toJson(s);
    EXPECT_EQ(j["layout"], "hemi-octahedral");
    const ViewSetSettings back = viewSetSettingsFromJson(j);
    EXPECT_EQ(back.layout, ViewLayout::HemiOctahedral);
    EXPECT_EQ(back.octahedralSize, 12);
    EXPECT_EQ(viewSetViewCount(back), 144);
    const ViewSet vs = ViewSet::fromJson(ViewSet(s).toJson());
    ASSERT_EQ(vs.size(), 144);
    EXPECT_EQ(vs.layout(), ViewLayout::HemiOctahedral);
    EXPECT_EQ(vs[17].azimuthDeg, ViewSet(s)[17].azimuthDeg);
    // Azimuth x elevation settings are written without the new keys.
    EXPECT_FALSE(toJson(ViewSetSettings{}).contains("layout"));

    EXPECT_THROW(viewSetSettingsFromJson(nlohmann::json{{"layout", "icosahedral"}}), Error);
    EXPECT_THROW(viewSetSettingsFromJson(nlohmann::json{{"layout", "octahedral"}, {"octahedral_size", 2}}),
                 Error);
    EXPECT_NO_THROW(
        viewSetSettingsFromJson(nlohmann::json{{"layout", "hemi-octahedral"}, {"octahedral_size", 2}}));
    EXPECT_THROW(viewSetSettingsFromJson(nlohmann::json{{"layout", "octahedral"}, {"octahedral_size", 1001}}),
                 Error);
    EXPECT_THROW(viewSetSettingsFromJson(nlohmann::json{{"layout", 3}}), Error);
}

TEST(OctahedralViews, DirectionsAloneRevealTheGrid) {
    for (ViewLayout layout : {ViewLayout::Octahedral, ViewLayout::HemiOctahedral}) {
        const std::vector<std::array<float, 2>> azEl = octahedralViewDirections(layout, 6);
        const auto grid = detectViewGrid(azEl);
        ASSERT_TRUE(grid);
        EXPECT_EQ(grid->layout, layout);
        EXPECT_EQ(grid->side, 6);
        std::vector<std::array<float, 2>> moved = azEl;
        moved[7][0] += 0.01f;
        EXPECT_FALSE(detectViewGrid(moved) && detectViewGrid(moved)->layout == layout);
        EXPECT_EQ(firstViewOffOctahedralGrid(moved, layout, 6), 7);
    }
    // An azimuth x elevation grid stays one.
    ViewSetSettings s;
    s.azimuthCount = 6;
    s.elevationCount = 6;
    const ViewSet grid(s);
    std::vector<std::array<float, 2>> azEl;
    for (const View& v : grid.views())
        azEl.push_back({v.azimuthDeg, v.elevationDeg});
    const auto detected = detectViewGrid(azEl);
    ASSERT_TRUE(detected);
    EXPECT_EQ(detected->layout, ViewLayout::AzimuthElevation);
}

namespace {

// Views of a smooth, direction-dependent pattern over an octahedral set (not a render: the
// round trip is about the bake, the pack and the player, not the ray caster).
ImageSet octahedralImages(ViewLayout layout, int side, int w, int h) {
    ImageSet set;
    ViewSetSettings s;
    s.layout = layout;
    s.octahedralSize = side;
    set.viewSet = ViewSet(s);
    for (const View& v : set.viewSet.views()) {
        const auto d = dirOf(v.azimuthDeg, v.elevationDeg);
        ImageRGBA img(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                float* p = img.pixel(x, y);
                const double fx = double(x) / w, fy = double(y) / h;
                p[3] = float(0.5 + 0.4 * std::sin(3 * fx + 2 * d[0]) * std::cos(2 * fy - d[1]));
                p[0] = p[3] * float(0.5 + 0.4 * std::sin(5 * fx * d[2] + d[1]));
                p[1] = p[3] * float(0.5 + 0.3 * std::cos(4 * fy + d[0] * d[2]));
                p[2] = p[3] * float(0.4 + 0.3 * d[1] * fx);
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

} // namespace

TEST(OctahedralViews, BakePackPlayerRoundTrip) {
    for (ViewLayout layout : {ViewLayout::Octahedral, ViewLayout::HemiOctahedral}) {
        SCOPED_TRACE(viewLayoutName(layout));
        const int side = 5;
        const ImageSet images = octahedralImages(layout, side, 20, 16);
        BakeSettings settings;
        settings.cellSize = 8;
        settings.storage = StorageType::Float32;
        settings.budget.mode = BudgetMode::FixedK;
        settings.budget.fixedK = 4;
        const PackModel baked = bakePack(images, settings);
        EXPECT_EQ(baked.viewLayout, layout);
        EXPECT_EQ(baked.viewLayoutSide, uint32_t(side));

        const std::vector<std::byte> bytes = serializePack(baked);
        EXPECT_TRUE(readPackLayout(bytes, "oct.epk").find(kSectionViewSet)) << "the pack says its layout";
        EXPECT_EQ(uint64_t(bytes.size()), packFileSize(baked));
        const PackModel model = parsePack(bytes, "oct.epk");
        EXPECT_EQ(model.viewLayout, layout);
        EXPECT_EQ(model.viewLayoutSide, uint32_t(side));
        EXPECT_EQ(serializePack(model), bytes);

        const PlayerPack player = PlayerPack::fromBytes(bytes, "oct.epk", StorageType::Float32);
        ASSERT_TRUE(player.grid());
        EXPECT_EQ(player.grid()->layout, layout);
        std::vector<float> blended(player.scoresPerView()), one(player.scoresPerView());
        ImageRGBA got, want;
        // A stored direction: exactly that view's reconstruction.
        for (int v = 0; v < player.viewCount(); ++v) {
            const auto& d = model.viewAzEl[size_t(v)];
            const SurroundingViews around = player.surrounding(d[0], d[1], BlendMode::Bilinear);
            ASSERT_EQ(around.count, 1);
            player.blendScores(around, blended);
            player.decodeScores(v, one);
            reconstructFromScores(model, blended, got);
            reconstructFromScores(model, one, want);
            ASSERT_EQ(got.rgba, want.rgba) << "view " << v;
            const ImageRGBA reference = reconstructView(model, v);
            for (size_t i = 0; i < reference.rgba.size(); ++i)
                ASSERT_NEAR(got.rgba[i], reference.rgba[i], 1e-5f) << "view " << v;
        }
        // In between: the barycentric blend of the three views' reconstructions.
        std::mt19937 rng(3);
        std::uniform_real_distribution<float> az(0.0f, 360.0f),
            el(layout == ViewLayout::HemiOctahedral ? 5.0f : -85.0f, 85.0f);
        int threeViews = 0;
        for (int i = 0; i < 40; ++i) {
            const SurroundingViews around = player.surrounding(az(rng), el(rng), BlendMode::Bilinear);
            threeViews += around.count == 3;
            player.blendScores(around, blended);
            reconstructFromScores(model, blended, got);
            ImageRGBA sum(model.imageWidth, model.imageHeight);
            for (int k = 0; k < around.count; ++k) {
                const ImageRGBA r = reconstructView(model, around.index[size_t(k)]);
                for (size_t j = 0; j < r.rgba.size(); ++j)
                    sum.rgba[j] += around.weight[size_t(k)] * r.rgba[j];
            }
            for (size_t j = 0; j < sum.rgba.size(); ++j)
                ASSERT_NEAR(got.rgba[j], sum.rgba[j], 1e-5f) << "direction " << i;
        }
        EXPECT_GT(threeViews, 30);
    }
}

TEST(OctahedralViews, ThePackRefusesALayoutItsDirectionsDoNotHave) {
    const ImageSet images = octahedralImages(ViewLayout::Octahedral, 4, 8, 8);
    BakeSettings settings;
    settings.cellSize = 8;
    settings.budget.mode = BudgetMode::FixedK;
    settings.budget.fixedK = 2;
    PackModel model = bakePack(images, settings);
    model.viewLayout = ViewLayout::HemiOctahedral; // same count, other directions
    try {
        serializePack(model);
        FAIL() << "the writer validates the model";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("not the hemi-octahedral grid's"), std::string::npos)
            << e.what();
    }
    model.viewLayout = ViewLayout::Octahedral;
    model.viewLayoutSide = 5;
    EXPECT_THROW(serializePack(model), Error);

    // A VSET that lies, sealed with valid CRCs: the reader says which view is off the grid.
    model.viewLayoutSide = 4;
    std::vector<std::byte> bytes = serializePack(model);
    const PackLayout layout = readPackLayout(bytes, "oct.epk");
    const PackSectionEntry* set = layout.find(kSectionViewSet);
    ASSERT_TRUE(set);
    storeLe32(bytes.data() + set->offset, uint32_t(ViewLayout::HemiOctahedral));
    // Re-seal: the section's CRC in its table entry, then the table's and the header's.
    for (uint32_t i = 0; i < layout.header.sectionCount; ++i) {
        std::byte* entry = bytes.data() + kPackHeaderSize + i * kPackSectionEntrySize;
        PackSectionEntry e = decodePackSectionEntry(entry);
        if (e.id != kSectionViewSet) continue;
        e.crc = crc32(std::span<const std::byte>(bytes.data() + e.offset, size_t(e.size)));
        encodePackSectionEntry(entry, e);
    }
    PackHeader h = decodePackHeader(bytes.data());
    h.tableCrc = crc32(std::span<const std::byte>(bytes.data() + kPackHeaderSize,
                                                  size_t(h.sectionCount) * kPackSectionEntrySize));
    encodePackHeader(bytes.data(), h);
    try {
        parsePack(bytes, "oct.epk");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("oct.epk: section VIEW: view "), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("hemi-octahedral"), std::string::npos) << e.what();
    }
    storeLe32(bytes.data() + set->offset, 7); // unknown layout
    for (uint32_t i = 0; i < h.sectionCount; ++i) {
        std::byte* entry = bytes.data() + kPackHeaderSize + i * kPackSectionEntrySize;
        PackSectionEntry e = decodePackSectionEntry(entry);
        if (e.id != kSectionViewSet) continue;
        e.crc = crc32(std::span<const std::byte>(bytes.data() + e.offset, size_t(e.size)));
        encodePackSectionEntry(entry, e);
    }
    h.tableCrc = crc32(std::span<const std::byte>(bytes.data() + kPackHeaderSize,
                                                  size_t(h.sectionCount) * kPackSectionEntrySize));
    encodePackHeader(bytes.data(), h);
    EXPECT_THROW(parsePack(bytes, "oct.epk"), Error);

    // An azimuth x elevation pack has no VSET and reads as before.
    PackModel plain = model;
    plain.viewLayout = ViewLayout::AzimuthElevation;
    plain.viewLayoutSide = 0;
    EXPECT_FALSE(readPackLayout(serializePack(plain), "plain.epk").find(kSectionViewSet));
}

TEST(OctahedralViews, ANonFiniteDirectionStillGivesAValidView) {
    const ViewSet vs = octahedralSet(ViewLayout::Octahedral, 6);
    for (float bad : {std::nanf(""), std::numeric_limits<float>::infinity()}) {
        const SurroundingViews s = vs.surrounding(bad, 10.0f);
        ASSERT_GE(s.count, 1);
        for (int k = 0; k < s.count; ++k) {
            EXPECT_GE(s.index[size_t(k)], 0);
            EXPECT_LT(s.index[size_t(k)], vs.size());
        }
    }
}
