#include "PackTestModels.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

TEST(NovelView, OneViewWithWeightOneIsThatViewsReconstruction) {
    const PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 3, 6);
    for (int v = 0; v < m.viewCount(); ++v) {
        SurroundingViews around;
        around.count = 1;
        around.index[0] = v;
        around.weight[0] = 1.0f;
        const std::vector<float> s = interpolateScores(m, around);
        ImageRGBA img;
        reconstructFromScores(m, s, img);
        const ImageRGBA ref = reconstructView(m, v);
        ASSERT_EQ(img.width, ref.width);
        for (size_t i = 0; i < ref.rgba.size(); ++i)
            ASSERT_NEAR(img.rgba[i], ref.rgba[i], 1e-5f) << "view " << v;
    }
}

TEST(NovelView, BlendOfScoresIsTheBlendOfReconstructions) {
    // Reconstruction is affine in the scores with weights summing to 1.
    const PackModel m = makeTestModel(ChannelMode::PerChannel, StorageType::Float32, 4, 6);
    SurroundingViews around;
    around.count = 4;
    around.index = {0, 2, 3, 5};
    around.weight = {0.1f, 0.2f, 0.3f, 0.4f};
    ImageRGBA img;
    reconstructFromScores(m, interpolateScores(m, around), img);
    ImageRGBA blend(m.imageWidth, m.imageHeight);
    for (int i = 0; i < 4; ++i) {
        const ImageRGBA r = reconstructView(m, around.index[size_t(i)]);
        for (size_t j = 0; j < r.rgba.size(); ++j)
            blend.rgba[j] += around.weight[size_t(i)] * r.rgba[j];
    }
    for (size_t j = 0; j < blend.rgba.size(); ++j)
        ASSERT_NEAR(img.rgba[j], blend.rgba[j], 1e-5f);
}

TEST(NovelView, RejectsBadInputs) {
    const PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 5, 3);
    SurroundingViews around;
    EXPECT_THROW(interpolateScores(m, around), Error);
    around.count = 1;
    around.index[0] = 7;
    around.weight[0] = 1;
    try {
        interpolateScores(m, around);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("view 7 out of range"), std::string::npos);
    }
    std::vector<float> wrong(m.scoresPerView + 1);
    ImageRGBA img;
    try {
        reconstructFromScores(m, wrong, img);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("scores, the pack has"), std::string::npos);
    }
}
