#include "eigenpack/core/Smoothing.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cstring>
#include <gtest/gtest.h>
#include <random>
#include <vector>

using namespace eigenpack;

namespace {

ImageRGBA randomImage(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    ImageRGBA img(w, h);
    for (size_t p = 0; p < img.pixelCount(); ++p) {
        float a = u(rng);
        for (int c = 0; c < 3; ++c)
            img.rgba[p * 4 + size_t(c)] = a * u(rng);
        img.rgba[p * 4 + 3] = a;
    }
    return img;
}

ImageRGBA constantImage(int w, int h, float r, float g, float b, float a) {
    ImageRGBA img(w, h);
    for (size_t p = 0; p < img.pixelCount(); ++p) {
        img.rgba[p * 4 + 0] = r;
        img.rgba[p * 4 + 1] = g;
        img.rgba[p * 4 + 2] = b;
        img.rgba[p * 4 + 3] = a;
    }
    return img;
}

bool bitEqual(const float* a, const float* b) {
    return std::memcmp(a, b, 4 * sizeof(float)) == 0;
}

// Median of the k x k neighbourhood, replicated borders, by a full sort (reference).
float referenceMedian(const ImageRGBA& img, int x, int y, int c, int k) {
    std::vector<float> v;
    for (int dy = -k / 2; dy <= k / 2; ++dy)
        for (int dx = -k / 2; dx <= k / 2; ++dx) {
            int sx = std::clamp(x + dx, 0, img.width - 1), sy = std::clamp(y + dy, 0, img.height - 1);
            v.push_back(img.pixel(sx, sy)[c]);
        }
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

template <class F> std::string errorMessage(F&& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "(no Error thrown)";
}

} // namespace

TEST(Smoothing, ConstantImageIsUnchanged) {
    for (SeamMode mode : {SeamMode::Off, SeamMode::Band, SeamMode::Whole})
        for (int kernel : {3, 5}) {
            ImageRGBA img = constantImage(17, 11, 0.1f, 0.2f, 0.3f, 0.4f);
            const ImageRGBA before = img;
            smoothSeams(img, 4, {mode, kernel, 2});
            EXPECT_EQ(img.rgba, before.rgba) << toString(mode) << " " << kernel;
        }
}

TEST(Smoothing, OffLeavesTheImageAlone) {
    ImageRGBA img = randomImage(16, 16, 1);
    const ImageRGBA before = img;
    smoothSeams(img, 4, {SeamMode::Off, 5, 3});
    EXPECT_EQ(img.rgba, before.rgba);
}

TEST(Smoothing, Kernel3RemovesASingleSaltPixel) {
    ImageRGBA img = constantImage(9, 9, 0.2f, 0.2f, 0.2f, 1.0f);
    const ImageRGBA clean = img;
    float* salt = img.pixel(4, 4);
    salt[0] = salt[1] = salt[2] = 1.0f;
    smoothSeams(img, 100, {SeamMode::Whole, 3, 1});
    EXPECT_EQ(img.rgba, clean.rgba);
    // Also in a corner, where the replicated border repeats the salt pixel 4 times of 9.
    ImageRGBA corner = clean;
    corner.pixel(0, 0)[0] = 1.0f;
    smoothSeams(corner, 100, {SeamMode::Whole, 3, 1});
    EXPECT_EQ(corner.rgba, clean.rgba);
}

TEST(Smoothing, Kernel5RemovesAClusterThatKernel3Keeps) {
    // A 3x3 salt block: its centre sees 9 of 9 salt with kernel 3, 9 of 25 with kernel 5.
    ImageRGBA img = constantImage(15, 15, 0.1f, 0.1f, 0.1f, 1.0f);
    const ImageRGBA clean = img;
    for (int y = 6; y <= 8; ++y)
        for (int x = 6; x <= 8; ++x)
            img.pixel(x, y)[0] = 0.9f;
    ImageRGBA k3 = img, k5 = img;
    smoothSeams(k3, 100, {SeamMode::Whole, 3, 1});
    smoothSeams(k5, 100, {SeamMode::Whole, 5, 1});
    EXPECT_EQ(k3.pixel(7, 7)[0], 0.9f);
    EXPECT_EQ(k3.pixel(6, 6)[0], 0.1f); // a corner of the block sees 4 of 9
    EXPECT_EQ(k5.rgba, clean.rgba);
}

TEST(Smoothing, WholeModeIsTheReplicatedBorderMedianPerChannel) {
    ImageRGBA src = randomImage(13, 10, 2);
    for (int kernel : {3, 5}) {
        ImageRGBA img = src;
        smoothSeams(img, 4, {SeamMode::Whole, kernel, 1});
        for (int y = 0; y < src.height; ++y)
            for (int x = 0; x < src.width; ++x)
                for (int c = 0; c < 4; ++c)
                    ASSERT_EQ(img.pixel(x, y)[c], referenceMedian(src, x, y, c, kernel))
                        << x << "," << y << " c" << c << " k" << kernel;
        // Premultiplied stays valid: the order statistic is monotone.
        for (size_t p = 0; p < img.pixelCount(); ++p)
            for (int c = 0; c < 3; ++c)
                EXPECT_LE(img.rgba[p * 4 + size_t(c)], img.rgba[p * 4 + 3]);
    }
}

TEST(Smoothing, MedianIsExactWithTies) {
    // Few distinct values: many ties inside every window (the 3x3 and 5x5 selection networks
    // must still return the exact order statistic).
    std::mt19937 rng(5);
    ImageRGBA src(23, 19);
    for (float& v : src.rgba)
        v = float(rng() % 4) / 3.0f;
    for (int kernel : {3, 5}) {
        ImageRGBA img = src;
        smoothSeams(img, 4, {SeamMode::Whole, kernel, 1});
        for (int y = 0; y < src.height; ++y)
            for (int x = 0; x < src.width; ++x)
                for (int c = 0; c < 4; ++c)
                    ASSERT_EQ(img.pixel(x, y)[c], referenceMedian(src, x, y, c, kernel))
                        << x << "," << y << " c" << c << " k" << kernel;
    }
}

TEST(Smoothing, BandModeTouchesOnlyPixelsNearInteriorCellBorders) {
    const int cell = 8, band = 2, w = 37, h = 29; // partial cells at the right and bottom
    const ImageRGBA src = randomImage(w, h, 3);
    ImageRGBA whole = src, banded = src;
    smoothSeams(whole, cell, {SeamMode::Whole, 3, band});
    smoothSeams(banded, cell, {SeamMode::Band, 3, band});
    auto near = [&](int v, int extent) {
        for (int line = cell; line < extent; line += cell)
            if (v >= line - band && v < line + band) return true;
        return false;
    };
    int changed = 0, inBand = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (near(x, w) || near(y, h)) {
                ++inBand;
                EXPECT_TRUE(bitEqual(banded.pixel(x, y), whole.pixel(x, y))) << x << "," << y;
                changed += !bitEqual(banded.pixel(x, y), src.pixel(x, y));
            } else {
                EXPECT_TRUE(bitEqual(banded.pixel(x, y), src.pixel(x, y))) << x << "," << y;
            }
        }
    EXPECT_GT(changed, inBand / 2);
    // The image's outer edge is no seam: the corner cell interior, e.g. (0,0) and (36,28), is kept.
    EXPECT_TRUE(bitEqual(banded.pixel(0, 0), src.pixel(0, 0)));
    EXPECT_TRUE(bitEqual(banded.pixel(w - 1, h - 1), src.pixel(w - 1, h - 1)));
    // Columns 6..9 straddle the first vertical border (x = 8); column 5 and 10 do not.
    EXPECT_TRUE(bitEqual(banded.pixel(5, 3), src.pixel(5, 3)));
    EXPECT_TRUE(bitEqual(banded.pixel(10, 3), src.pixel(10, 3)));
    EXPECT_FALSE(bitEqual(banded.pixel(6, 3), src.pixel(6, 3)) &&
                 bitEqual(banded.pixel(9, 3), src.pixel(9, 3)));
}

TEST(Smoothing, BandModeRemovesASeamBetweenCells) {
    // Two cells with an off-by-one-pixel column of wrong values at the seam (x = 8).
    ImageRGBA img = constantImage(16, 8, 0.3f, 0.3f, 0.3f, 1.0f);
    const ImageRGBA clean = img;
    for (int y = 0; y < 8; ++y)
        img.pixel(8, y)[1] = 0.8f;
    smoothSeams(img, 8, {SeamMode::Band, 3, 1});
    EXPECT_EQ(img.rgba, clean.rgba);
}

TEST(Smoothing, BadParametersThrowNamingTheProblem) {
    ImageRGBA img = randomImage(8, 8, 4);
    for (SeamMode mode : {SeamMode::Off, SeamMode::Band, SeamMode::Whole}) {
        EXPECT_NE(errorMessage([&] {
                      smoothSeams(img, 4, {mode, 4, 2});
                  }).find("kernel must be 3 or 5, got 4"),
                  std::string::npos);
        EXPECT_NE(errorMessage([&] {
                      smoothSeams(img, 4, {mode, 7, 2});
                  }).find("kernel must be 3 or 5"),
                  std::string::npos);
        EXPECT_NE(errorMessage([&] {
                      smoothSeams(img, 4, {mode, 3, 0});
                  }).find("band must be >= 1 px, got 0"),
                  std::string::npos);
        EXPECT_NE(errorMessage([&] {
                      smoothSeams(img, 0, {mode, 3, 2});
                  }).find("cellSize must be >= 1 px"),
                  std::string::npos);
    }
}

TEST(Smoothing, ModeNamesRoundTrip) {
    for (SeamMode mode : {SeamMode::Off, SeamMode::Band, SeamMode::Whole}) {
        EXPECT_EQ(seamModeFromName(toString(mode)), mode);
    }
    EXPECT_STREQ(toString(SeamMode::Band), "band");
    EXPECT_FALSE(seamModeFromName("median").has_value());
    EXPECT_FALSE(seamModeFromName("").has_value());
}
