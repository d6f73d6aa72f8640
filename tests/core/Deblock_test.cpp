#include "eigenpack/core/Deblock.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace eigenpack;

namespace {

// 16 x 12, 4 px cells; value = level of the cell column (a step at every vertical border).
ImageRGBA steps(float step) {
    ImageRGBA img(16, 12);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x)
            for (int c = 0; c < 4; ++c)
                img.pixel(x, y)[c] = 0.3f + step * float(x / 4);
    return img;
}

} // namespace

TEST(Deblock, SmallStepsAtCellBordersShrinkAndNothingElseMoves) {
    ImageRGBA img = steps(0.02f);
    const ImageRGBA before = img;
    deblockCells(img, 4);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x)
            for (int c = 0; c < 4; ++c) {
                const bool border = x % 4 == 3 || (x % 4 == 0 && x > 0);
                if (!border) {
                    ASSERT_EQ(img.pixel(x, y)[c], before.pixel(x, y)[c]) << x << "," << y;
                }
            }
    for (int x : {4, 8, 12}) {
        const float stepBefore = before.pixel(x, 5)[0] - before.pixel(x - 1, 5)[0];
        const float stepAfter = img.pixel(x, 5)[0] - img.pixel(x - 1, 5)[0];
        EXPECT_LT(std::fabs(stepAfter), 0.6f * std::fabs(stepBefore)) << x;
        EXPECT_GE(stepAfter, 0.0f) << "the filter must not overshoot";
    }
}

TEST(Deblock, RealEdgesAndConstantImagesAreLeftAlone) {
    ImageRGBA edge = steps(0.3f); // above alpha: an edge of the scene
    const ImageRGBA edgeBefore = edge;
    deblockCells(edge, 4);
    EXPECT_EQ(edge.rgba, edgeBefore.rgba);
    ImageRGBA flat = steps(0.0f);
    const ImageRGBA flatBefore = flat;
    deblockCells(flat, 4);
    EXPECT_EQ(flat.rgba, flatBefore.rgba);
}

TEST(Deblock, RejectsBadSettings) {
    ImageRGBA img = steps(0.01f);
    try {
        deblockCells(img, 0);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("cell size"), std::string::npos);
    }
    DeblockSettings bad;
    bad.alpha = -1;
    try {
        deblockCells(img, 4, bad);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("thresholds"), std::string::npos);
    }
}
