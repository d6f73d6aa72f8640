// What the bake tests share (Bake_test, StreamingBake_test): a synthetic view set in which every
// block kind appears and the grid of 5 px cells has clipped edge cells, and a bit-exact
// comparison of two PackModels.
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/PackModel.h"

#include <cmath>
#include <cstring>
#include <gtest/gtest.h>
#include <random>

namespace eigenpack::test {

inline constexpr float kDegToRad = 3.14159265f / 180.0f;

// 36 views (12 azimuths x 3 elevations) of 23 x 17 images; with 5 px cells the grid is 5 x 4
// and the last column / row are clipped. Column of cells 0 (x < 5) is nearly transparent (alpha
// below 1/1024 but not zero, so Empty blocks drop real energy),
// the bottom row of cells (y >= 15) is the same in every view (Constant), the rest varies
// smoothly with the view plus a little noise (Pca).
inline ImageSet syntheticBakeSet(int azimuths = 12, int elevations = 3, int width = 23, int height = 17) {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = azimuths, .elevationCount = elevations});
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> noise(-1e-3f, 1e-3f);
    for (const View& v : set.viewSet.views()) {
        const float az = v.azimuthDeg * kDegToRad, el = v.elevationDeg * kDegToRad;
        ImageRGBA img(width, height);
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                float* p = img.pixel(x, y);
                if (x < 5) {
                    p[3] = 5e-4f * (1 + 0.5f * std::sin(az + float(x + y)));
                    p[0] = p[1] = p[2] = 0.5f * p[3];
                    continue;
                }
                if (y >= 15 && height == 17) {
                    p[0] = 0.3f, p[1] = 0.2f, p[2] = 0.1f, p[3] = 0.6f;
                    continue;
                }
                const float fx = float(x), fy = float(y);
                float a = 0.6f + 0.3f * std::sin(0.21f * fx + az) * std::cos(0.17f * fy - el);
                p[0] =
                    a * (0.5f + 0.4f * std::sin(0.3f * fx + 2 * az + el) * std::cos(0.25f * fy)) + noise(rng);
                p[1] = a * (0.5f + 0.3f * std::cos(0.02f * fx * fy + az - el)) + noise(rng);
                p[2] = a * (0.4f + 0.2f * std::sin(0.13f * (fx + fy) + 3 * az)) + noise(rng);
                p[3] = a;
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

template <class T> inline bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

inline void expectIdentical(const PackModel& a, const PackModel& b) {
    EXPECT_EQ(a.imageWidth, b.imageWidth);
    EXPECT_EQ(a.imageHeight, b.imageHeight);
    EXPECT_EQ(a.cellSize, b.cellSize);
    EXPECT_EQ(a.channelMode, b.channelMode);
    EXPECT_EQ(a.storage, b.storage);
    EXPECT_EQ(a.viewAzEl, b.viewAzEl);
    ASSERT_EQ(a.blocks.size(), b.blocks.size());
    for (size_t i = 0; i < a.blocks.size(); ++i) {
        const BlockModel &x = a.blocks[i], &y = b.blocks[i];
        EXPECT_EQ(x.cell, y.cell) << "block " << i;
        EXPECT_EQ(x.x, y.x) << "block " << i;
        EXPECT_EQ(x.y, y.y) << "block " << i;
        EXPECT_EQ(x.firstChannel, y.firstChannel) << "block " << i;
        EXPECT_EQ(x.kind, y.kind) << "block " << i;
        EXPECT_EQ(x.k, y.k) << "block " << i;
        EXPECT_TRUE(sameBits(x.mean, y.mean)) << "block " << i;
        EXPECT_TRUE(sameBits(x.basis, y.basis)) << "block " << i;
        EXPECT_TRUE(sameBits(x.eigenvalues, y.eigenvalues)) << "block " << i;
        EXPECT_EQ(std::memcmp(&x.totalEnergy, &y.totalEnergy, sizeof(double)), 0) << "block " << i;
        EXPECT_EQ(std::memcmp(&x.discardedEnergy, &y.discardedEnergy, sizeof(double)), 0) << "block " << i;
    }
    EXPECT_EQ(a.scoreOffset, b.scoreOffset);
    EXPECT_EQ(a.scoresPerView, b.scoresPerView);
    EXPECT_TRUE(sameBits(a.scores, b.scores));
}

} // namespace eigenpack::test
