#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/Phantom.h"

#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>
#include <numeric>
#include <set>

using namespace eigenpack;

namespace {

float centre(int i, int n) {
    return float(2 * i + 1 - n) / float(n);
}

bool insideEllipsoid(const PhantomEllipsoid& e, Vec3 p, float grow = 0.0f) {
    float r = degToRad(e.rotationDeg);
    Vec3 d = p - e.centre;
    float xr = d.x * std::cos(r) + d.y * std::sin(r), yr = -d.x * std::sin(r) + d.y * std::cos(r);
    float u = xr / (e.semiAxes.x + grow), v = yr / (e.semiAxes.y + grow), w = d.z / (e.semiAxes.z + grow);
    return u * u + v * v + w * w <= 1.0f;
}

// True when the table holds the x -> -x mirror image of e (same axes and density, centre.x
// negated, rotation negated modulo 180 degrees).
bool hasMirrorPartner(const PhantomEllipsoid& e) {
    for (const auto& m : sheppLoganEllipsoids()) {
        float angle = std::fmod(e.rotationDeg + m.rotationDeg + 360.0f, 180.0f);
        if (m.centre.x == -e.centre.x && m.centre.y == e.centre.y && m.centre.z == e.centre.z &&
            m.semiAxes.x == e.semiAxes.x && m.semiAxes.y == e.semiAxes.y && m.semiAxes.z == e.semiAxes.z &&
            m.density == e.density && (angle < 1e-4f || angle > 180.0f - 1e-4f))
            return true;
    }
    return false;
}

} // namespace

TEST(Phantom, DimensionsRangeAndMetadata) {
    for (int n : {8, 9, 33, 64}) {
        Volume v = sheppLoganPhantom(n);
        EXPECT_EQ(v.dims, (std::array<int, 3>{n, n, n}));
        ASSERT_EQ(v.data.size(), size_t(n) * n * n);
        EXPECT_EQ(v.name, "shepp_logan");
        EXPECT_EQ(v.sourceType, VoxelType::Float32);
        EXPECT_DOUBLE_EQ(v.window.low, 0);
        EXPECT_DOUBLE_EQ(v.window.high, 1);
        for (float x : v.data) {
            ASSERT_GE(x, 0.0f);
            ASSERT_LE(x, 1.0f);
        }
        EXPECT_EQ(std::accumulate(v.histogram.begin(), v.histogram.end(), uint64_t(0)), v.voxelCount());
    }
}

TEST(Phantom, RejectsTooSmallOrAbsurdSizes) {
    for (int n : {7, 0, -5}) {
        try {
            sheppLoganPhantom(n);
            ADD_FAILURE() << "size " << n << " accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("size must be >= 8, got " + std::to_string(n)),
                      std::string::npos)
                << e.what();
        }
    }
    EXPECT_THROW(sheppLoganPhantom(100000), Error);
}

TEST(Phantom, EveryVoxelIsTheTableDensityAtItsCentre) {
    const int n = 40;
    Volume v = sheppLoganPhantom(n);
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                Vec3 p{centre(x, n), centre(y, n), centre(z, n)};
                ASSERT_FLOAT_EQ(v.at(x, y, z), std::clamp(sheppLoganDensity(p), 0.0f, 1.0f))
                    << x << " " << y << " " << z;
            }
}

TEST(Phantom, AnalyticValuesAtKnownPoints) {
    // Centre: skull + brain only (the ventricles and e miss the origin).
    EXPECT_NEAR(sheppLoganDensity({0, 0, 0}), 0.2f, 1e-6f);
    // Inside ventricle c: skull + brain + ventricle = 0.
    EXPECT_NEAR(sheppLoganDensity({-0.22f, 0, -0.25f}), 0.0f, 1e-6f);
    EXPECT_NEAR(sheppLoganDensity({0.22f, 0, -0.25f}), 0.0f, 1e-6f);
    // In the skull shell, and just outside the head.
    EXPECT_NEAR(sheppLoganDensity({0, 0.9f, 0}), 1.0f, 1e-6f);
    EXPECT_NEAR(sheppLoganDensity({0.68f, 0, 0}), 1.0f, 1e-6f);
    EXPECT_EQ(sheppLoganDensity({0, 0.95f, 0}), 0.0f);
    EXPECT_EQ(sheppLoganDensity({0.7f, 0, 0}), 0.0f);
    EXPECT_EQ(sheppLoganDensity({0, 0, 0.91f}), 0.0f);
    // Tumour e, and the odd-size centre voxel lands exactly on the origin.
    EXPECT_NEAR(sheppLoganDensity({0, 0.35f, -0.25f}), 0.4f, 1e-6f);
    Volume v = sheppLoganPhantom(33);
    EXPECT_NEAR(v.at(16, 16, 16), 0.2f, 1e-6f);
}

TEST(Phantom, OuterEllipsoidIsPresent) {
    const int n = 48;
    Volume v = sheppLoganPhantom(n);
    const PhantomEllipsoid& skull = sheppLoganEllipsoids()[0];
    const PhantomEllipsoid& brain = sheppLoganEllipsoids()[1];
    size_t shell = 0;
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                Vec3 p{centre(x, n), centre(y, n), centre(z, n)};
                if (!insideEllipsoid(skull, p, 1e-4f)) {
                    ASSERT_EQ(v.at(x, y, z), 0.0f) << "outside the skull";
                } else if (insideEllipsoid(skull, p, -1e-4f) && !insideEllipsoid(brain, p, 1e-4f)) {
                    ASSERT_FLOAT_EQ(v.at(x, y, z), 1.0f) << "in the skull shell";
                    ++shell;
                }
            }
    EXPECT_GT(shell, size_t(n) * n); // a closed shell: at least a slice's worth of voxels
}

TEST(Phantom, LeftRightMirrorHoldsWhereTheTableIsSymmetric) {
    const int n = 48;
    Volume v = sheppLoganPhantom(n);
    std::vector<PhantomEllipsoid> asymmetric;
    for (const auto& e : sheppLoganEllipsoids())
        if (!hasMirrorPartner(e)) asymmetric.push_back(e);
    // The table mirrors its outer ellipsoids, e, f and j; c/d, g/h and i differ left to right.
    EXPECT_EQ(asymmetric.size(), 5u);
    size_t differing = 0;
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                if (v.at(x, y, z) == v.at(n - 1 - x, y, z)) continue;
                ++differing;
                Vec3 p{centre(x, n), centre(y, n), centre(z, n)}, q{-p.x, p.y, p.z};
                bool explained = false;
                for (const auto& e : asymmetric)
                    explained = explained || insideEllipsoid(e, p, 1e-3f) || insideEllipsoid(e, q, 1e-3f);
                ASSERT_TRUE(explained) << "asymmetry at " << x << " " << y << " " << z;
            }
    EXPECT_GT(differing, 0u); // the asymmetric features are drawn
}

TEST(Phantom, HistogramShowsTheStructures) {
    Volume v = sheppLoganPhantom(64);
    std::set<float> levels(v.data.begin(), v.data.end());
    // Air / ventricles 0, brain 0.2, tumours 0.3 and 0.4, skull 1.
    for (float level : {0.0f, 0.2f, 0.3f, 0.4f, 1.0f}) {
        bool found =
            std::any_of(levels.begin(), levels.end(), [&](float l) { return std::fabs(l - level) < 1e-5f; });
        EXPECT_TRUE(found) << level;
    }
    size_t nonEmpty =
        size_t(std::count_if(v.histogram.begin(), v.histogram.end(), [](uint64_t c) { return c > 0; }));
    EXPECT_GE(nonEmpty, 5u);
    EXPECT_GT(v.histogram[0], 0u);
    EXPECT_GT(v.histogram[255], 0u);
    EXPECT_LT(*std::max_element(v.histogram.begin(), v.histogram.end()), v.voxelCount() * 3 / 4);
}

TEST(Phantom, IsDeterministic) {
    Volume a = sheppLoganPhantom(37), b = sheppLoganPhantom(37);
    EXPECT_EQ(a.data, b.data);
    EXPECT_EQ(a.histogram, b.histogram);
    EXPECT_EQ(a.sourceRange, b.sourceRange);
}

// Supersampling averages sub-voxel points: it keeps each voxel inside the range of the table
// densities, keeps the total "mass" (mean density) of the centre-sampled phantom within the
// partial-volume error of the edges, and turns binary steps into intermediate values.
TEST(Phantom, SupersamplingKeepsTheMassAndSoftensTheEdges) {
    const int n = 32;
    Volume centre = sheppLoganPhantom(n, 1);
    Volume soft = sheppLoganPhantom(n, 4);
    ASSERT_EQ(soft.voxelCount(), centre.voxelCount());
    double sumCentre = std::accumulate(centre.data.begin(), centre.data.end(), 0.0);
    double sumSoft = std::accumulate(soft.data.begin(), soft.data.end(), 0.0);
    EXPECT_NEAR(sumSoft / sumCentre, 1.0, 0.03);
    std::set<float> levelsCentre(centre.data.begin(), centre.data.end());
    std::set<float> levelsSoft(soft.data.begin(), soft.data.end());
    EXPECT_GT(levelsSoft.size(), 4 * levelsCentre.size());
    for (float v : soft.data) {
        EXPECT_GE(v, 0.0f);
        EXPECT_LE(v, 1.0f);
    }
    // Deep inside a structure nothing changes: the phantom's centre voxel.
    EXPECT_FLOAT_EQ(soft.at(n / 2, n / 2, n / 2), centre.at(n / 2, n / 2, n / 2));
    EXPECT_THROW(sheppLoganPhantom(n, 0), Error);
    EXPECT_THROW(sheppLoganPhantom(n, 9), Error);
}
