#include "../../renderer/src/RayMarchPaths.h"
#include "../data/golden/GoldenRenderScene.h"
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/renderer/RayCasterShared.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <string>
#include <vector>

using namespace eigenpack;

using eigenpack::test::expectErrorContaining;

namespace {

Volume makeVolume(int n, float fill = 0.0f) {
    Volume v;
    v.dims = {n, n, n};
    v.spacing = {1, 1, 1};
    v.data.assign(v.voxelCount(), fill);
    v.name = "test";
    return v;
}

// World position of voxel (i, j, k)'s centre (cube of side 1 centred at the origin).
Vec3 voxelCentre(const Volume& v, int i, int j, int k) {
    Vec3 e = v.worldExtent();
    return {(float(i) + 0.5f) / float(v.dims[0]) * e.x - 0.5f * e.x,
            (float(j) + 0.5f) / float(v.dims[1]) * e.y - 0.5f * e.y,
            (float(k) + 0.5f) / float(v.dims[2]) * e.z - 0.5f * e.z};
}

// A few Gaussian blobs in empty space, values in [0, 1]; widthScale 1 gives sigma of 1.6-2.6 voxels at n
// = 32.
Volume blobVolume(int n, float widthScale = 1.0f) {
    Volume v = makeVolume(n);
    const Vec3 centres[3] = {{-0.2f, -0.15f, 0.1f}, {0.18f, 0.2f, -0.1f}, {0.1f, -0.2f, -0.2f}};
    const float widths[3] = {0.08f, 0.06f, 0.05f};
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                Vec3 p = voxelCentre(v, i, j, k);
                float val = 0;
                for (int b = 0; b < 3; ++b) {
                    Vec3 d = p - centres[b];
                    float w = widths[b] * widthScale;
                    val += std::exp(-dot(d, d) / (2 * w * w));
                }
                v.data[(size_t(k) * n + j) * n + i] = std::min(val, 1.0f);
            }
    return v;
}

TransferFunction constantTf(float r, float g, float b, float a, float refStep) {
    return TransferFunction({{0.0f, r, g, b, a}, {1.0f, r, g, b, a}}, refStep);
}

// Opacity 0 up to `threshold`, then a coloured ramp.
TransferFunction thresholdTf(float threshold, float maxAlpha, float refStep = 1.0f / 32.0f) {
    return TransferFunction({{0.0f, 0, 0, 0, 0},
                             {threshold, 0.2f, 0.4f, 0.9f, 0},
                             {0.6f, 0.9f, 0.6f, 0.3f, 0.5f * maxAlpha},
                             {1.0f, 1.0f, 1.0f, 1.0f, maxAlpha}},
                            refStep);
}

Camera axisOrtho(float halfHeight) {
    Camera c;
    c.eye = {0, 0, 2};
    c.target = {0, 0, 0};
    c.up = {0, 1, 0};
    c.projection = Projection::Orthographic;
    c.orthoHalfHeight = halfHeight;
    return c;
}

float maxAbsDiff(const ImageRGBA& a, const ImageRGBA& b) {
    float m = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i)
        m = std::max(m, std::fabs(a.rgba[i] - b.rgba[i]));
    return m;
}

double meanChannel(const ImageRGBA& im, int c) {
    double s = 0;
    for (size_t p = 0; p < im.pixelCount(); ++p)
        s += im.rgba[p * 4 + size_t(c)];
    return s / double(im.pixelCount());
}

bool sameBytes(const ImageRGBA& a, const ImageRGBA& b) {
    return a.width == b.width && a.height == b.height &&
           std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

// Independent chord length of a world ray through the box [-e/2, e/2].
float chordLength(const Ray& r, Vec3 e) {
    float t0 = 0, t1 = 1e30f;
    const float o[3] = {r.origin.x, r.origin.y, r.origin.z}, d[3] = {r.dir.x, r.dir.y, r.dir.z},
                h[3] = {0.5f * e.x, 0.5f * e.y, 0.5f * e.z};
    for (int k = 0; k < 3; ++k) {
        if (std::fabs(d[k]) < 1e-12f) {
            if (std::fabs(o[k]) > h[k]) return 0;
            continue;
        }
        float a = (-h[k] - o[k]) / d[k], b = (h[k] - o[k]) / d[k];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
    }
    return std::max(t1 - t0, 0.0f);
}

// The volume as an integer file of N levels loads it: values rounded to k / N (in double, as the
// loaders compute them), typed as 8- or 16-bit data under the window [0, N].
Volume quantisedVolume(const Volume& floats, int levels) {
    Volume v = floats;
    for (float& x : v.data)
        x = float(std::nearbyint(double(x) * levels) * (1.0 / double(levels)));
    v.sourceType = levels <= 255 ? VoxelType::UInt8 : VoxelType::UInt16;
    v.window = {0.0, double(levels)};
    v.sourceRange = {0.0, double(levels)};
    return v;
}

} // namespace

// C = c * (1 - exp(-sigma * L)), alpha = 1 - exp(-sigma * L) per pixel, L the exact chord, for a
// homogeneous volume seen in perspective from an oblique orbit; tolerance 2e-4 absolute (float accumulation).
TEST(RayCaster, ConstantDensitySlabMatchesAnalyticIntegral_Tol2e4) {
    Volume slab = makeVolume(32, 0.5f);
    slab.dims = {32, 32, 16}; // a slab: half as thick in z (spacing 1 -> world 1 x 1 x 0.5)
    slab.data.assign(slab.voxelCount(), 0.5f);
    Volume aniso = makeVolume(32, 0.5f);
    aniso.dims = {24, 32, 10};
    aniso.spacing = {1.0f, 0.5f, 1.3f}; // anisotropic voxels: world 1 x 0.667 x 0.542
    aniso.data.assign(aniso.voxelCount(), 0.5f);
    const float a = 0.05f, ref = 1.0f / 32.0f;
    const float c[3] = {0.8f, 0.5f, 0.2f};
    RenderSettings s;
    s.earlyTermination = false;
    for (auto [vp, stepVoxels] : {std::pair{&slab, 0.5f}, std::pair{&slab, 0.37f}, std::pair{&aniso, 0.5f}}) {
        const Volume& vol = *vp;
        s.stepVoxels = stepVoxels;
        RayCaster rc(vol, constantTf(c[0], c[1], c[2], a, ref), s);
        Camera cam = orbitCamera(30, 20, vol.boundingRadius(), Projection::Perspective);
        ImageRGBA im = rc.render(cam, 48, 48);
        CameraFrame fr = cameraFrame(cam);
        const float sigma = -std::log(1.0f - a) / ref;
        int hits = 0;
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x) {
                float L = chordLength(cameraRay(cam, fr, x, y, im.width, im.height), vol.worldExtent());
                float alpha = 1.0f - std::exp(-sigma * L);
                const float* p = im.pixel(x, y);
                hits += L > 0;
                for (int k = 0; k < 3; ++k)
                    EXPECT_NEAR(p[k], c[k] * alpha, 2e-4f) << x << "," << y;
                EXPECT_NEAR(p[3], alpha, 2e-4f) << x << "," << y;
            }
        EXPECT_GT(hits, 500);
    }
}

// A sphere of radius R (iso-surface 0.5 of a linear edge ramp) with a step TF: alpha per pixel
// = 1 - exp(-sigma * 2 sqrt(R^2 - d^2)); tolerance 0.01 absolute inside 0.9 R (edge position +-0.1 voxel).
TEST(RayCaster, ConstantDensitySphereMatchesAnalyticChord_Tol1e2) {
    const int n = 48;
    Volume vol = makeVolume(n);
    const float R = 0.35f, h = 1.0f / float(n);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                float r = length(voxelCentre(vol, i, j, k));
                vol.data[(size_t(k) * n + j) * n + i] = std::clamp(0.5f + (R - r) / (2.0f * h), 0.0f, 1.0f);
            }
    const float a = 0.06f, ref = h;
    TransferFunction tf({{0.0f, 1, 1, 1, 0}, {0.499f, 1, 1, 1, 0}, {0.5f, 1, 1, 1, a}, {1.0f, 1, 1, 1, a}},
                        ref);
    RenderSettings s;
    s.stepVoxels = 0.1f;
    s.earlyTermination = false;
    RayCaster rc(vol, tf, s);
    Camera cam = axisOrtho(0.5f);
    ImageRGBA im = rc.render(cam, 40, 40);
    CameraFrame fr = cameraFrame(cam);
    const float sigma = -std::log(1.0f - a) / ref;
    int checked = 0;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
            Ray ray = cameraRay(cam, fr, x, y, im.width, im.height);
            float d2 = ray.origin.x * ray.origin.x + ray.origin.y * ray.origin.y;
            if (d2 > 0.81f * R * R) {
                if (d2 > 1.21f * R * R) {
                    EXPECT_EQ(im.pixel(x, y)[3], 0.0f); // clearly outside: nothing
                }
                continue;
            }
            float alpha = 1.0f - std::exp(-sigma * 2.0f * std::sqrt(R * R - d2));
            EXPECT_NEAR(im.pixel(x, y)[3], alpha, 0.01f) << x << "," << y;
            ++checked;
        }
    EXPECT_GT(checked, 300);
}

// Opacity correction: step 0.25 vs 1.0 voxel on smooth blobs (sigma 3-5 voxels) agree within 0.01
// per channel and their mean opacity within 0.5 %.
TEST(RayCaster, OpacityCorrectionMakesStepSizeIrrelevant_Tol1e2) {
    Volume vol = blobVolume(32, 2.0f);
    TransferFunction tf = thresholdTf(0.05f, 0.3f);
    RenderSettings fine, coarse;
    fine.stepVoxels = 0.25f;
    coarse.stepVoxels = 1.0f;
    fine.earlyTermination = coarse.earlyTermination = false;
    Camera cam = orbitCamera(40, 25, vol.boundingRadius(), Projection::Perspective);
    ImageRGBA a = RayCaster(vol, tf, fine).render(cam, 64, 64);
    ImageRGBA b = RayCaster(vol, tf, coarse).render(cam, 64, 64);
    EXPECT_LT(maxAbsDiff(a, b), 0.01f);
    double ma = meanChannel(a, 3), mb = meanChannel(b, 3);
    EXPECT_GT(ma, 0.02); // something is visible
    EXPECT_NEAR(mb / ma, 1.0, 0.005);
    // Without the correction (same per-sample opacity at 4x the samples) the images would differ a lot:
    TransferFunction uncorrected = tf;
    uncorrected.referenceStep = tf.referenceStep * 4.0f; // what ignoring the step would amount to
    ImageRGBA c = RayCaster(vol, uncorrected, coarse).render(cam, 64, 64);
    EXPECT_GT(maxAbsDiff(a, c), 0.05f);
}

// Skipping only drops samples of exactly zero opacity, so the image is bit-identical (tolerance 0),
// for several brick sizes, with jitter and in both projections; it must also take fewer samples.
TEST(RayCaster, EmptySpaceSkippingIsBitIdentical_Tol0) {
    Volume vol = blobVolume(32);
    TransferFunction tf = thresholdTf(0.3f, 0.6f);
    for (int brick : {1, 3, 8, 16}) {
        for (Projection proj : {Projection::Perspective, Projection::Orthographic}) {
            RenderSettings on, off;
            on.brickSize = off.brickSize = brick;
            on.jitter = off.jitter = brick == 3;
            on.shading = off.shading = brick == 8; // gradients read outside bricks, only where alpha > 0
            off.emptySpaceSkipping = false;
            Camera cam = orbitCamera(30, 20, vol.boundingRadius(), proj);
            RenderStats sOn, sOff;
            ImageRGBA a = RayCaster(vol, tf, on).render(cam, 64, 64, &sOn);
            ImageRGBA b = RayCaster(vol, tf, off).render(cam, 64, 64, &sOff);
            EXPECT_TRUE(sameBytes(a, b)) << "brick " << brick << " max diff " << maxAbsDiff(a, b);
            EXPECT_LT(sOn.samples, sOff.samples) << "brick " << brick;
            if (brick <= 8) {
                EXPECT_LT(sOn.samples * 2, sOff.samples) << "brick " << brick;
            }
            EXPECT_EQ(sOn.rays, sOff.rays);
            EXPECT_GT(meanChannel(a, 3), 0.01);
        }
    }
}

// One small bright cube far from everything: brick distances reach the clamp (32 bricks of one
// voxel), the jumps are long, and the image is still bit-identical.
TEST(RayCaster, LongSkipsPastALoneFeatureAreBitIdentical_Tol0) {
    const int n = 72;
    Volume vol = makeVolume(n);
    for (int k = 60; k < 64; ++k)
        for (int j = 8; j < 12; ++j)
            for (int i = 30; i < 34; ++i)
                vol.data[(size_t(k) * n + j) * n + i] = 1.0f;
    TransferFunction tf = thresholdTf(0.2f, 0.8f);
    for (int brick : {1, 2}) {
        RenderSettings on, off;
        on.brickSize = off.brickSize = brick;
        off.emptySpaceSkipping = false;
        for (Camera cam :
             {orbitCamera(15, 35, vol.boundingRadius(), Projection::Perspective), axisOrtho(0.5f)}) {
            RenderStats sOn, sOff;
            ImageRGBA a = RayCaster(vol, tf, on).render(cam, 48, 48, &sOn);
            ImageRGBA b = RayCaster(vol, tf, off).render(cam, 48, 48, &sOff);
            EXPECT_TRUE(sameBytes(a, b)) << "brick " << brick << " max diff " << maxAbsDiff(a, b);
            EXPECT_GT(meanChannel(a, 3), 1e-4);
            EXPECT_LT(sOn.samples * 20, sOff.samples);
        }
    }
}

// Early termination drops at most (1 - terminationAlpha) of any channel (premultiplied colours <= 1).
TEST(RayCaster, EarlyTerminationChangesPixelsByAtMostOneMinusThreshold) {
    Volume vol = blobVolume(32);
    TransferFunction tf = thresholdTf(0.1f, 1.0f);
    RenderSettings on, off;
    on.terminationAlpha = 0.98f;
    off.earlyTermination = false;
    Camera cam = orbitCamera(30, 20, vol.boundingRadius(), Projection::Perspective);
    RenderStats sOn, sOff;
    ImageRGBA a = RayCaster(vol, tf, on).render(cam, 64, 64, &sOn);
    ImageRGBA b = RayCaster(vol, tf, off).render(cam, 64, 64, &sOff);
    EXPECT_LE(maxAbsDiff(a, b), 1.0f - on.terminationAlpha + 1e-6f);
    EXPECT_LT(sOn.samples, sOff.samples); // it did terminate somewhere
    int opaque = 0;
    for (size_t p = 0; p < a.pixelCount(); ++p)
        opaque += a.rgba[p * 4 + 3] >= on.terminationAlpha;
    EXPECT_GT(opaque, 10);
}

// Axis-aligned orthographic view, pixels on voxel columns, step = 1 voxel, tiny opacity:
// pixel = sum over the column of a_tf(v); tolerance 1e-3 relative (neglected alpha^2 terms) plus
// n * k / 8190 absolute (nearest-entry LUT: value error <= 1 / (2 * 4095) per sample).
TEST(RayCaster, OrthographicEmissionOnlyEqualsAxisSum_RelTol1e3) {
    const int n = 32;
    Volume vol = blobVolume(n);
    const float k = 1e-4f;
    TransferFunction tf({{0.0f, 1, 1, 1, 0.0f}, {1.0f, 1, 1, 1, k}}, 1.0f / float(n));
    RenderSettings s;
    s.stepVoxels = 1.0f;
    RayCaster rc(vol, tf, s);
    ImageRGBA im = rc.render(axisOrtho(0.5f), n, n);
    double maxSum = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            double sum = 0;
            int j = n - 1 - y; // top row is +y
            for (int z = 0; z < n; ++z)
                sum += k * vol.at(x, j, z);
            const float* p = im.pixel(x, y);
            const double tol = 1e-3 * sum + n * k / 8190.0;
            EXPECT_NEAR(p[3], sum, tol) << x << "," << y;
            EXPECT_NEAR(p[0], sum, tol);
            maxSum = std::max(maxSum, sum);
        }
    EXPECT_GT(maxSum, 100 * n * k / 8190.0); // the sums dwarf the LUT allowance
}

TEST(RayCaster, DeterministicAcrossRunsAndThreadCounts_Bitwise) {
    Volume vol = blobVolume(32);
    TransferFunction tf = thresholdTf(0.1f, 0.5f);
    RenderSettings s;
    s.jitter = true;
    s.shading = true;
    Camera cam = orbitCamera(70, -30, vol.boundingRadius(), Projection::Perspective);
    s.threads = 1;
    ImageRGBA ref = RayCaster(vol, tf, s).render(cam, 64, 48);
    for (int t : {1, 2, 3, 0}) {
        s.threads = t;
        RayCaster rc(vol, tf, s);
        EXPECT_TRUE(sameBytes(ref, rc.render(cam, 64, 48))) << "threads " << t;
        EXPECT_TRUE(sameBytes(ref, rc.render(cam, 64, 48))) << "threads " << t << ", second run";
    }
}

// A band of rows is those rows of the full render, bit for bit, with jitter and shading on (both
// depend on the pixel's position in the whole image), for bands that cross tile borders (16 px),
// the last partial band, single rows and thread counts 1 and 3.
TEST(RayCaster, RenderRowsEqualsTheRowsOfTheFullRender_Bitwise) {
    Volume vol = blobVolume(32);
    TransferFunction tf = thresholdTf(0.1f, 0.5f);
    RenderSettings s;
    s.jitter = true;
    s.shading = true;
    s.jitterSeed = 5;
    const int w = 53, h = 47;
    for (Projection p : {Projection::Perspective, Projection::Orthographic}) {
        Camera cam = orbitCamera(40, 25, vol.boundingRadius(), p);
        for (int threads : {1, 3}) {
            s.threads = threads;
            RayCaster rc(vol, tf, s);
            ImageRGBA full = rc.render(cam, w, h);
            double coverage = 0;
            for (size_t i = 0; i < full.pixelCount(); ++i)
                coverage += full.rgba[i * 4 + 3];
            ASSERT_GT(coverage, 10.0); // the volume is in view: the comparison is not of empty images
            const int bands[][2] = {{0, 10}, {10, 10}, {13, 7}, {40, 7}, {46, 1}, {0, h}, {15, 2}};
            for (const auto& band : bands) {
                RenderStats stats;
                ImageRGBA rows = rc.renderRows(cam, w, h, band[0], band[1], &stats);
                ASSERT_EQ(rows.width, w);
                ASSERT_EQ(rows.height, band[1]);
                EXPECT_EQ(
                    std::memcmp(rows.rgba.data(), full.pixel(0, band[0]), rows.rgba.size() * sizeof(float)),
                    0)
                    << "rows " << band[0] << " + " << band[1] << ", threads " << threads;
                EXPECT_GT(stats.seconds, 0.0);
            }
        }
    }
}

TEST(RayCaster, RenderRowsRejectsRowsOutsideTheImage) {
    Volume vol = makeVolume(8, 0.5f);
    RayCaster rc(vol, TransferFunction{}, RenderSettings{});
    Camera cam = orbitCamera(0, 0, vol.boundingRadius(), Projection::Perspective);
    expectErrorContaining([&] { rc.renderRows(cam, 16, 16, 10, 7); },
                          "rows 10 + 7 do not lie inside the 16 rows");
    expectErrorContaining([&] { rc.renderRows(cam, 16, 16, -1, 2); }, "rows -1 + 2");
    expectErrorContaining([&] { rc.renderRows(cam, 16, 16, 0, 0); }, "rows 0 + 0");
    expectErrorContaining([&] { rc.renderRows(cam, 0, 16, 0, 1); }, "image size");
}

// Jitter moves samples inside their segments: pixels change, the image mean stays within 1 %.
TEST(RayCaster, JitterChangesPixelsButKeepsTheMean_Tol1pc) {
    Volume vol = blobVolume(32);
    TransferFunction tf = thresholdTf(0.05f, 0.4f);
    RenderSettings plain, jit, jit2;
    plain.stepVoxels = jit.stepVoxels = jit2.stepVoxels = 1.0f;
    jit.jitter = jit2.jitter = true;
    jit2.jitterSeed = 7;
    Camera cam = orbitCamera(20, 10, vol.boundingRadius(), Projection::Perspective);
    ImageRGBA a = RayCaster(vol, tf, plain).render(cam, 64, 64);
    ImageRGBA b = RayCaster(vol, tf, jit).render(cam, 64, 64);
    ImageRGBA c = RayCaster(vol, tf, jit2).render(cam, 64, 64);
    int changed = 0, covered = 0;
    for (size_t p = 0; p < a.pixelCount(); ++p) {
        covered += a.rgba[p * 4 + 3] > 1e-3f;
        changed += std::fabs(a.rgba[p * 4 + 3] - b.rgba[p * 4 + 3]) > 1e-5f;
    }
    EXPECT_GT(changed, covered / 2);
    EXPECT_FALSE(sameBytes(b, c)); // the seed matters
    for (int ch = 0; ch < 4; ++ch) {
        EXPECT_NEAR(meanChannel(b, ch) / meanChannel(a, ch), 1.0, 0.01) << ch;
        EXPECT_NEAR(meanChannel(c, ch) / meanChannel(a, ch), 1.0, 0.01) << ch;
    }
}

// With ambient 1 and no diffuse / specular term, shading is the identity (bitwise); with a real
// light, a sphere is brightest where its normal faces the headlight (image centre).
TEST(RayCaster, ShadingIsIdentityWithPureAmbientAndLightsFacingSurfaces) {
    const int n = 32;
    Volume vol = makeVolume(n);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                vol.data[(size_t(k) * n + j) * n + i] =
                    std::clamp(0.5f + (0.3f - length(voxelCentre(vol, i, j, k))) * float(n), 0.0f, 1.0f);
    TransferFunction tf({{0.0f, 1, 1, 1, 0}, {0.45f, 1, 1, 1, 0}, {0.5f, 1, 1, 1, 1}, {1.0f, 1, 1, 1, 1}},
                        1.0f / n);
    RenderSettings plain, ambientOnly, lit;
    ambientOnly.shading = lit.shading = true;
    ambientOnly.ambient = 1.0f;
    ambientOnly.diffuse = ambientOnly.specular = 0.0f;
    lit.ambient = 0.1f;
    lit.diffuse = 0.9f;
    lit.specular = 0.0f;
    Camera cam = axisOrtho(0.5f);
    ImageRGBA a = RayCaster(vol, tf, plain).render(cam, 32, 32);
    ImageRGBA b = RayCaster(vol, tf, ambientOnly).render(cam, 32, 32);
    ImageRGBA c = RayCaster(vol, tf, lit).render(cam, 32, 32);
    EXPECT_TRUE(sameBytes(a, b));
    float centre = c.pixel(16, 16)[0], rim = c.pixel(16, 16 - 8)[0], rim2 = c.pixel(16 + 9, 16)[0];
    EXPECT_GT(centre, 0.9f); // normal along the view: ambient + diffuse = 1
    EXPECT_LT(rim, centre - 0.05f);
    EXPECT_LT(rim2, rim);
    EXPECT_NEAR(c.pixel(16, 16)[3], a.pixel(16, 16)[3], 1e-6f); // shading never changes opacity
}

TEST(RayCaster, SetTransferFunctionMatchesAFreshRayCaster_Bitwise) {
    Volume vol = blobVolume(32);
    RenderSettings s;
    RayCaster rc(vol, thresholdTf(0.6f, 0.9f), s);
    const double emptyBefore = rc.emptyBrickFraction();
    TransferFunction tf2 = thresholdTf(0.05f, 0.3f);
    rc.setTransferFunction(tf2);
    EXPECT_LT(rc.emptyBrickFraction(), emptyBefore);
    Camera cam = orbitCamera(10, 45, vol.boundingRadius(), Projection::Orthographic);
    EXPECT_TRUE(sameBytes(rc.render(cam, 48, 48), RayCaster(vol, tf2, s).render(cam, 48, 48)));
}

TEST(RayCaster, RaysMissingTheBoxLeaveTransparentPixels) {
    Volume vol = makeVolume(16, 1.0f);
    RayCaster rc(vol, constantTf(1, 1, 1, 0.5f, 1.0f / 16), RenderSettings{});
    Camera cam = axisOrtho(0.5f);
    cam.eye = {5, 0, 2}; // looking down -z beside the box
    cam.target = {5, 0, 0};
    RenderStats st;
    ImageRGBA im = rc.render(cam, 16, 16, &st);
    EXPECT_EQ(st.rays, 0u);
    EXPECT_EQ(st.samples, 0u);
    for (float v : im.rgba)
        EXPECT_EQ(v, 0.0f);
    // Camera inside the volume: rays start at the eye.
    Camera inside = orbitCamera(0, 0, 0.01f, Projection::Perspective);
    ImageRGBA in = rc.render(inside, 16, 16, &st);
    EXPECT_EQ(st.rays, 256u);
    EXPECT_GT(in.pixel(8, 8)[3], 0.9f);
}

TEST(RayCaster, InvalidInputThrowsNamingTheProblem) {
    Volume vol = makeVolume(8, 0.5f);
    TransferFunction tf;
    RenderSettings bad;
    bad.stepVoxels = 0;
    expectErrorContaining([&] { RayCaster rc(vol, tf, bad); }, "stepVoxels");
    bad = RenderSettings{};
    bad.brickSize = 0;
    expectErrorContaining([&] { RayCaster rc(vol, tf, bad); }, "brickSize");
    bad.brickSize = 5000;
    expectErrorContaining([&] { RayCaster rc(vol, tf, bad); }, "brickSize");
    bad = RenderSettings{};
    bad.terminationAlpha = 1.5f;
    expectErrorContaining([&] { RayCaster rc(vol, tf, bad); }, "terminationAlpha");
    bad = RenderSettings{};
    bad.threads = -2;
    expectErrorContaining([&] { RayCaster rc(vol, tf, bad); }, "threads");

    Volume wrong = vol;
    wrong.data.resize(10);
    expectErrorContaining([&] { RayCaster rc(wrong, tf, RenderSettings{}); }, "holds 10 values");
    Volume empty;
    expectErrorContaining([&] { RayCaster rc(empty, tf, RenderSettings{}); }, "no voxels");
    Volume flat = vol;
    flat.spacing[1] = 0;
    expectErrorContaining([&] { RayCaster rc(flat, tf, RenderSettings{}); }, "spacing");

    RayCaster rc(vol, tf, RenderSettings{});
    expectErrorContaining([&] { rc.render(Camera{}, 0, 10); }, "image size");
    TransferFunction badRef = tf;
    badRef.referenceStep = -1;
    expectErrorContaining([&] { rc.setTransferFunction(badRef); }, "referenceStep");
    EXPECT_EQ(rc.transferFunction().referenceStep, tf.referenceStep); // unchanged after the throw
    expectErrorContaining([&] { RayCaster bad(vol, badRef, RenderSettings{}); }, "referenceStep");
}

TEST(RayCasterShared, PixelJitterIsInUnitIntervalAndSpread) {
    double sum = 0;
    for (uint32_t y = 0; y < 64; ++y)
        for (uint32_t x = 0; x < 64; ++x) {
            float j = pixelJitter(x, y, 3);
            ASSERT_GE(j, 0.0f);
            ASSERT_LT(j, 1.0f);
            sum += j;
        }
    EXPECT_NEAR(sum / 4096.0, 0.5, 0.02);
    EXPECT_NE(pixelJitter(1, 2, 3), pixelJitter(2, 1, 3));
    EXPECT_EQ(pixelJitter(5, 9, 1), pixelJitter(5, 9, 1));
}

// Real data: headsq_ct with the CT presets renders something, and skipping stays bit-identical.
TEST(RayCaster, HeadsqCtPresetsRenderAndSkipExactly) {
    auto path = test::sharedVolume("headsq_ct");
    if (path.empty()) GTEST_SKIP() << "shared volumes absent";
    Volume vol = loadVolume(path);
    for (TfPreset p : {TfPreset::CtSkin, TfPreset::CtBone}) {
        RenderSettings on, off;
        off.emptySpaceSkipping = false;
        on.shading = off.shading = true;
        Camera cam = orbitCamera(200, 10, vol.boundingRadius(), Projection::Perspective);
        RayCaster rc(vol, TransferFunction::preset(p), on);
        RenderStats sOn, sOff;
        ImageRGBA a = rc.render(cam, 64, 64, &sOn);
        ImageRGBA b = RayCaster(vol, TransferFunction::preset(p), off).render(cam, 64, 64, &sOff);
        EXPECT_TRUE(sameBytes(a, b)) << toString(p);
        EXPECT_LT(sOn.samples, sOff.samples) << toString(p);
        EXPECT_GT(rc.emptyBrickFraction(), 0.1) << toString(p);
        EXPECT_GT(meanChannel(a, 3), 0.05) << toString(p);
        for (float v : a.rgba)
            ASSERT_TRUE(std::isfinite(v));
    }
}

// Regression (../shared/repro/ub_float_to_int_raw_*, found by UBSan): an empty block that reaches
// the box faces made brickBlockExit return its 3e38 sentinel, and `int(next)` overflowed. The
// images stay bit-identical to a render without skipping, and a ray looks up the occupancy at
// most once per brick it enters plus a few (before the fix: once per sample in such a block).
TEST(RayCaster, EmptyBlocksReachingTheBoxFacesSkipWithoutOverflow_Tol0) {
    std::vector<std::filesystem::path> volumes = {
        test::sourceDir() / "../shared/repro/ub_float_to_int_raw_u16_12x10x6/volume.json",
        test::sourceDir() / "../shared/repro/ub_float_to_int_raw_f32_4x3x2/volume.json"};
    for (const char* name : {"headsq_ct", "hydrogen"})
        if (auto p = test::sharedVolume(name); !p.empty()) volumes.push_back(p);
    int checked = 0;
    for (const auto& path : volumes) {
        if (!std::filesystem::exists(path)) continue;
        ++checked;
        Volume vol = loadVolume(path);
        for (float threshold : {0.3f, 0.7f}) {
            TransferFunction tf = thresholdTf(threshold, 0.8f);
            RenderSettings on, off;
            on.brickSize = off.brickSize = 4;
            off.emptySpaceSkipping = false;
            for (float az : {0.0f, 37.0f, 200.0f}) {
                Camera cam = orbitCamera(az, 25, vol.boundingRadius(), Projection::Perspective);
                RenderStats sOn, sOff;
                ImageRGBA a = RayCaster(vol, tf, on).render(cam, 48, 40, &sOn);
                ImageRGBA b = RayCaster(vol, tf, off).render(cam, 48, 40, &sOff);
                EXPECT_TRUE(sameBytes(a, b)) << path << " max diff " << maxAbsDiff(a, b);
                EXPECT_EQ(sOn.samples <= sOff.samples, true) << path;
                uint64_t bricksAcross = 3;
                for (int d : vol.dims)
                    bricksAcross += uint64_t(d + 4) / 4;
                EXPECT_LE(sOn.brickLookups, sOn.rays * bricksAcross)
                    << path << " az " << az << ": " << sOn.brickLookups << " lookups for " << sOn.rays
                    << " rays (" << sOff.samples << " samples without skipping)";
            }
        }
    }
    EXPECT_GE(checked, 2) << "../shared/repro is absent";
}

// The sharpest form of the same regression: a transfer function that hides everything makes every
// brick empty, the first lookup's block reaches all box faces (the 3e38 sentinel), and each ray
// must end after exactly one lookup (before the fix: one lookup per sample, the overflowing
// conversion giving INT_MIN on x86).
TEST(RayCaster, AllEmptyBricksTakeOneLookupPerRay_Tol0) {
    std::vector<Volume> volumes = {blobVolume(24)};
    for (const char* dir : {"ub_float_to_int_raw_u16_12x10x6", "ub_float_to_int_raw_f32_4x3x2"})
        if (auto p = test::reproFile(std::string(dir) + "/volume.json"); !p.empty())
            volumes.push_back(loadVolume(p));
    const TransferFunction hidden = constantTf(0.5f, 0.5f, 0.5f, 0.0f, 1.0f / 32.0f);
    for (const Volume& vol : volumes) {
        for (float step : {0.5f, 0.2f}) {
            RenderSettings s;
            s.stepVoxels = step;
            s.brickSize = 2;
            RenderStats stats;
            Camera cam = orbitCamera(33, 21, vol.boundingRadius(), Projection::Perspective);
            ImageRGBA im = RayCaster(vol, hidden, s).render(cam, 32, 32, &stats);
            EXPECT_GT(stats.rays, 0u);
            EXPECT_EQ(stats.samples, 0u);
            EXPECT_EQ(stats.brickLookups, stats.rays)
                << vol.dims[0] << "x" << vol.dims[1] << "x" << vol.dims[2] << " step " << step;
            EXPECT_EQ(meanChannel(im, 3), 0.0);
        }
    }
}

// The CPU's reorganised march (renderer/src/RayMarchCpu.h: a brick walk, 16 samples per vector
// step) against the reference marchRay (what the CUDA caster runs): the same image bit for bit,
// for floats, 16-bit and 8-bit levels, every projection, jitter, shading, brick sizes, steps,
// with early termination off and skipping off; the same rays, and samples within 10 % (the walk
// takes a few more samples of zero opacity near brick faces).
TEST(RayCaster, CpuMarchEqualsTheReferenceMarch_Bitwise) {
    const Volume floats = blobVolume(40);
    const Volume volumes[3] = {floats, quantisedVolume(floats, 4095), quantisedVolume(floats, 255)};
    const TransferFunction tf = thresholdTf(0.3f, 0.6f, 1.0f / 40.0f);
    struct Case {
        const char* name;
        RenderSettings settings;
        Projection projection;
    };
    std::vector<Case> cases;
    auto add = [&cases](const char* name, Projection p, auto change) {
        RenderSettings s;
        change(s);
        cases.push_back({name, s, p});
    };
    add("default", Projection::Perspective, [](RenderSettings&) {});
    add("ortho jitter", Projection::Orthographic, [](RenderSettings& s) { s.jitter = true; });
    add("shading", Projection::Perspective, [](RenderSettings& s) { s.shading = true; });
    add("brick 1", Projection::Perspective, [](RenderSettings& s) { s.brickSize = 1; });
    add("brick 3 step 0.3", Projection::Orthographic, [](RenderSettings& s) {
        s.brickSize = 3;
        s.stepVoxels = 0.3f;
    });
    add("step 1.7 no termination", Projection::Perspective, [](RenderSettings& s) {
        s.stepVoxels = 1.7f;
        s.earlyTermination = false;
    });
    add("termination 0.5", Projection::Perspective, [](RenderSettings& s) { s.terminationAlpha = 0.5f; });
    add("no skipping", Projection::Perspective, [](RenderSettings& s) { s.emptySpaceSkipping = false; });
    for (int vi = 0; vi < 3; ++vi)
        for (const Case& c : cases)
            for (float az : {30.0f, 161.0f, 270.0f}) {
                RenderSettings ref = c.settings;
                ref.referenceMarch = true;
                const Camera cam =
                    orbitCamera(az, az > 100 ? -40.0f : 25.0f, floats.boundingRadius(), c.projection);
                RenderStats sFast, sRef;
                const ImageRGBA fast = RayCaster(volumes[vi], tf, c.settings).render(cam, 56, 48, &sFast);
                const ImageRGBA slow = RayCaster(volumes[vi], tf, ref).render(cam, 56, 48, &sRef);
                const std::string what = std::string(c.name) + ", volume " + std::to_string(vi) +
                                         ", azimuth " + std::to_string(int(az));
                EXPECT_TRUE(sameBytes(fast, slow)) << what << ": max diff " << maxAbsDiff(fast, slow);
                EXPECT_EQ(sFast.rays, sRef.rays) << what;
                EXPECT_NEAR(double(sFast.samples), double(sRef.samples), 0.1 * double(sRef.samples) + 2.0)
                    << what;
                EXPECT_GT(meanChannel(fast, 3), 0.005) << what;
            }
}

// The vector span samplers of the CPU march (renderer/src/RayMarchCpu.h: AVX2 + FMA and AVX-512,
// each where this build compiled it, so a -march=native build on an AVX-512 CPU tests both)
// against the scalar loop on the same rays: the colour bit for bit and the same terminating
// sample. The caster's LUT of 4096 entries hides most rounding differences (a value that rounds
// differently rarely changes its entry; the image test above passes with the trilinear weights
// applied by a multiply and an add instead of the FMA); here a LUT of 2^20 entries whose
// neighbours differ in colour and opacity turns almost any different float into another colour.
TEST(RayCaster, VectorSpansEqualTheScalarSpans_Bitwise) {
    using detail::MarchPath;
    std::vector<MarchPath> paths;
    for (MarchPath p : {MarchPath::Avx2, MarchPath::Avx512})
        if (detail::marchPathCompiled(p)) paths.push_back(p);
    EXPECT_TRUE(detail::marchPathCompiled(detail::marchPathUsed()));
    if (paths.empty()) GTEST_SKIP() << "this build compiled the scalar march only";
    constexpr int kEntries = 1 << 20;
    // Opacity 0 below value 0.02 (and, with gaps, in every third run of 64 entries: not one run, so
    // the vector code gathers the opacities instead of its range test), else 0.002 - 0.006.
    auto makeLut = [](bool gaps, std::vector<float>& rgba) {
        rgba.assign(size_t(kEntries) * 4, 0.0f);
        for (int i = kEntries / 50; i < kEntries; ++i) {
            if (gaps && (i >> 6) % 3 == 0) continue;
            float* e = &rgba[size_t(i) * 4];
            e[3] = 0.002f + 0.004f * pixelJitter(uint32_t(i), 0, 4);
            for (int c = 0; c < 3; ++c)
                e[c] = e[3] * pixelJitter(uint32_t(i), 0, uint32_t(c + 1));
        }
        TfLut lut;
        lut.rgba = rgba.data();
        lut.size = kEntries;
        lut.scale = float(kEntries - 1);
        lut.visibleFirst = gaps ? -1 : kEntries / 50;
        lut.visibleLast = gaps ? -1 : kEntries - 1;
        return lut;
    };
    std::vector<float> rampRgba, gapsRgba;
    const TfLut ramp = makeLut(false, rampRgba), gapped = makeLut(true, gapsRgba);
    const Volume floats = blobVolume(40);
    const Volume volumes[3] = {floats, quantisedVolume(floats, 4095), quantisedVolume(floats, 255)};
    struct Case {
        const char* name;
        const TfLut* lut;
        bool shading;
        float terminationAlpha; // 1: never reached by these opacities
    };
    const Case cases[3] = {{"ramp", &ramp, false, 1.0f},
                           {"gaps, shading, termination 0.05", &gapped, true, 0.05f},
                           {"ramp, termination 0.02", &ramp, false, 0.02f}};
    constexpr int kSize = 40;
    for (int vi = 0; vi < 3; ++vi) {
        const RayCaster caster(volumes[vi], thresholdTf(0.3f, 0.6f), RenderSettings{});
        const RayCaster::SharedViews views = caster.sharedViews();
        for (const Case& c : cases) {
            MarchParams mp = views.march;
            mp.shading = c.shading;
            mp.terminationAlpha = c.terminationAlpha;
            for (MarchPath path : paths) {
                const std::string what = std::string(detail::marchPathName(path)) + ", " + c.name +
                                         ", volume " + std::to_string(vi);
                int rays = 0, lit = 0, stopped = 0, mismatches = 0;
                std::string first;
                for (float az : {30.0f, 161.0f, 270.0f}) {
                    const Camera cam =
                        orbitCamera(az, az > 100 ? -40.0f : 25.0f, floats.boundingRadius(),
                                    az > 200 ? Projection::Orthographic : Projection::Perspective);
                    const CameraFrame frame = cameraFrame(cam);
                    for (int y = 0; y < kSize; ++y)
                        for (int x = 0; x < kSize; ++x) {
                            RaySetup s;
                            const float jitter = pixelJitter(uint32_t(x), uint32_t(y), 9);
                            if (!setupRay(views.volume, mp, cameraRay(cam, frame, x, y, kSize, kSize), jitter,
                                          s))
                                continue;
                            float want[4] = {0, 0, 0, 0}, got[4] = {0, 0, 0, 0};
                            const int end = s.count - 1;
                            const int stopWant = detail::marchRunOn(MarchPath::Scalar, views.volume, *c.lut,
                                                                    mp, s, 0, end, want);
                            const int stopGot =
                                detail::marchRunOn(path, views.volume, *c.lut, mp, s, 0, end, got);
                            ++rays;
                            lit += want[3] > 0.0f ? 1 : 0;
                            stopped += stopWant >= 0 ? 1 : 0;
                            if (stopGot != stopWant || std::memcmp(want, got, sizeof want) != 0) {
                                if (mismatches++ == 0)
                                    first = "azimuth " + std::to_string(int(az)) + " pixel (" +
                                            std::to_string(x) + ", " + std::to_string(y) + "): alpha " +
                                            std::to_string(got[3]) + " vs " + std::to_string(want[3]) +
                                            ", stop " + std::to_string(stopGot) + " vs " +
                                            std::to_string(stopWant);
                            }
                        }
                }
                EXPECT_EQ(mismatches, 0) << what << " (of " << rays << " rays), the first at " << first;
                // Enough work to see a difference: most rays composite samples; the terminating
                // cases stop many of them.
                EXPECT_GT(lit, rays / 10) << what;
                if (c.terminationAlpha < 1.0f) {
                    EXPECT_GT(stopped, lit / 4) << what;
                }
            }
        }
    }
}

// An 8- or 16-bit volume is held as its integer levels (VolumeView::levels8 / levels: a quarter or
// half of the bytes); it renders like the same values held as floats up to rounding: every value
// within (1 - terminationAlpha) + 2^-10 (rounding may move a ray's termination by one sample), the
// mean difference below 1e-5; and skipping stays bit-identical on levels too.
TEST(RayCaster, QuantisedVolumesRenderLikeTheirFloats_Tol) {
    const Volume floats = blobVolume(40);
    const TransferFunction tf = thresholdTf(0.3f, 0.6f, 1.0f / 40.0f);
    for (int levels : {255, 4095}) {
        const Volume q = quantisedVolume(floats, levels);
        Volume asFloats = q;
        asFloats.sourceType = VoxelType::Float32;
        RenderSettings s;
        s.shading = levels == 4095;
        const RayCaster onLevels(q, tf, s), onFloats(asFloats, tf, s);
        const VolumeView views[2] = {onLevels.sharedViews().volume, onFloats.sharedViews().volume};
        EXPECT_TRUE(levels == 255 ? views[0].levels8 != nullptr : views[0].levels != nullptr) << levels;
        EXPECT_TRUE(views[0].data == nullptr && views[1].data != nullptr && views[1].levels == nullptr &&
                    views[1].levels8 == nullptr)
            << levels;
        EXPECT_FLOAT_EQ(views[0].levelScale, float(1.0 / levels));
        for (float az : {10.0f, 135.0f}) {
            const Camera cam = orbitCamera(az, 30, floats.boundingRadius(), Projection::Perspective);
            const ImageRGBA a = onLevels.render(cam, 64, 64), b = onFloats.render(cam, 64, 64);
            double mean = 0;
            for (size_t i = 0; i < a.rgba.size(); ++i)
                mean += std::fabs(double(a.rgba[i]) - double(b.rgba[i]));
            mean /= double(a.rgba.size());
            EXPECT_LE(maxAbsDiff(a, b), 1.0f - s.terminationAlpha + 1.0f / 1024.0f) << levels;
            EXPECT_LT(mean, 1e-5) << levels;
            EXPECT_GT(meanChannel(a, 3), 0.01);
            RenderSettings off = s;
            off.emptySpaceSkipping = false;
            EXPECT_TRUE(sameBytes(a, RayCaster(q, tf, off).render(cam, 64, 64))) << levels;
        }
    }
    // Not quantised: a value off the k / N grid, or a window that is not whole numbers.
    Volume offGrid = quantisedVolume(floats, 255);
    offGrid.data[123] = 0.5f;
    EXPECT_NE(RayCaster(offGrid, tf, RenderSettings{}).sharedViews().volume.data, nullptr);
    Volume fractional = quantisedVolume(floats, 255);
    fractional.window = {0.5, 255.5};
    EXPECT_NE(RayCaster(fractional, tf, RenderSettings{}).sharedViews().volume.data, nullptr);
}

// Against the old path: tests/data/golden-render.u16 holds three views rendered by the ray caster
// of bec9278 (before the vectorised march, the quantised volumes and the fused multiply-adds
// written out; tests/data/make-golden-render.sh). Today's images may differ by rounding only:
// every value within (1 - terminationAlpha) + 2^-10 (a ray's termination may move by one sample),
// 99.9 % within 2^-10, the mean below 1e-5 (the golden file's own rounding is 2^-17).
TEST(RayCaster, MatchesTheGoldenRenderOfTheOldPath_Tol) {
    std::ifstream in(EIGENPACK_SOURCE_DIR "/tests/data/golden-render.u16", std::ios::binary);
    ASSERT_TRUE(in) << "tests/data/golden-render.u16 missing";
    const size_t perView = size_t(golden::kImageSize) * golden::kImageSize * 4;
    std::vector<uint16_t> gold(perView * golden::kViews);
    in.read(reinterpret_cast<char*>(gold.data()), std::streamsize(gold.size() * sizeof(uint16_t)));
    ASSERT_EQ(size_t(in.gcount()), gold.size() * sizeof(uint16_t));
    const Volume floats = golden::renderSceneVolume(false), bytes = golden::renderSceneVolume(true);
    for (int view = 0; view < golden::kViews; ++view) {
        const golden::RenderSceneView sv = golden::renderSceneView(view, floats);
        const ImageRGBA im = RayCaster(sv.quantised ? bytes : floats, golden::renderSceneTf(), sv.settings)
                                 .render(sv.camera, golden::kImageSize, golden::kImageSize);
        double maxDiff = 0, mean = 0;
        size_t far = 0;
        for (size_t i = 0; i < perView; ++i) {
            const double d =
                std::fabs(double(im.rgba[i]) - double(gold[size_t(view) * perView + i]) / 65535.0);
            maxDiff = std::max(maxDiff, d);
            mean += d;
            far += d > 1.0 / 1024.0 ? 1 : 0;
        }
        mean /= double(perView);
        EXPECT_LE(maxDiff, 1.0 - sv.settings.terminationAlpha + 1.0 / 1024.0) << "view " << view;
        EXPECT_LE(double(far), 0.001 * double(perView)) << "view " << view;
        EXPECT_LT(mean, 1e-5) << "view " << view;
        EXPECT_GT(meanChannel(im, 3), 0.005) << "view " << view;
    }
}
