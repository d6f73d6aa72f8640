#include "PackTestModels.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/Estimate.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <gtest/gtest.h>
#include <random>

using namespace eigenpack;

namespace {

// 24 views of 14 x 11 images: a transparent strip (x < 4, alpha below the Empty threshold but not
// zero, so Empty blocks drop real energy), a static bottom band (Constant) and a smoothly varying
// rest with noise (Pca blocks whose spectrum does not end after a few components).
ImageSet estimateSet() {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = 8, .elevationCount = 3});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> noise(-0.02f, 0.02f);
    for (const View& v : set.viewSet.views()) {
        const float az = v.azimuthDeg * 0.0174533f, el = v.elevationDeg * 0.0174533f;
        ImageRGBA img(14, 11);
        for (int y = 0; y < 11; ++y)
            for (int x = 0; x < 14; ++x) {
                float* p = img.pixel(x, y);
                if (x < 4) {
                    p[3] = 4e-4f * (1 + 0.5f * std::sin(az + float(x)));
                    p[0] = p[1] = p[2] = 0.5f * p[3];
                } else if (y >= 8) {
                    p[0] = 0.2f, p[1] = 0.3f, p[2] = 0.4f, p[3] = 0.5f;
                } else {
                    const float a =
                        0.5f + 0.3f * std::sin(0.4f * float(x) + az) * std::cos(0.3f * float(y) - el);
                    p[0] = a * (0.5f + 0.3f * std::sin(0.5f * float(x) + 2 * az)) + noise(rng);
                    p[1] = a * (0.4f + 0.3f * std::cos(0.2f * float(x * y) + el)) + noise(rng);
                    p[2] = a * 0.5f + noise(rng);
                    p[3] = a;
                }
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

BakeSettings estimateBake(ChannelMode mode, int fixedK) {
    BakeSettings s;
    s.cellSize = 4;
    s.channelMode = mode;
    s.storage = StorageType::Float32;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = fixedK;
    s.threads = 1;
    return s;
}

// Mean over views of the RGBA (alpha included) MSE of the reconstruction.
double measuredRgbaMse(const ImageSet& set, const PackModel& model) {
    double sum = 0;
    for (int v = 0; v < set.size(); ++v)
        sum += mse(set.images[size_t(v)], reconstructView(model, v), true);
    return sum / set.size();
}

} // namespace

TEST(EstimateSectionBytes, EqualsTheWrittenPacksSections) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (StorageType storage : {StorageType::Float32, StorageType::Float16})
            for (int views : {1, 5, 17}) {
                const PackModel m = test::makeTestModel(mode, storage, 3, views);
                const std::vector<std::byte> bytes = serializePack(m);
                const std::vector<SectionBytes> written = bytesBySection(bytes);
                const std::vector<SectionBytes> estimated = estimateSectionBytes(m);
                ASSERT_EQ(estimated.size(), written.size());
                uint64_t sum = 0;
                for (size_t i = 0; i < written.size(); ++i) {
                    EXPECT_EQ(estimated[i].id, written[i].id);
                    EXPECT_EQ(estimated[i].bytes, written[i].bytes) << written[i].id << " views " << views;
                    sum += estimated[i].bytes;
                }
                EXPECT_EQ(sum, bytes.size());
                EXPECT_EQ(estimatePack(m).packBytes, bytes.size());
            }
}

TEST(EstimatePredictedMse, MatchesMeasuredRgbaMseOfTheReconstruction) {
    const ImageSet set = estimateSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (int k : {1, 2, 5}) {
            const PackModel m = bakePack(set, estimateBake(mode, k));
            const double predicted = predictedMse(m);
            const double measured = measuredRgbaMse(set, m);
            ASSERT_GT(measured, 1e-6) << "the budget must drop something for the test to mean anything";
            EXPECT_NEAR(predicted, measured, 1e-4 * measured) << "mode " << int(mode) << " k " << k;
            EXPECT_NEAR(estimatePack(m).predictedPsnr, psnrFromMse(measured), 1e-3);
        }
}

TEST(EstimatePredictedMse, IncludesAlphaSoItIsNotTheRgbMse) {
    // Documented choice: the prediction is over RGBA. On this set the RGB MSE differs from it by far
    // more than rounding, so a formula over RGB only (or a wrong channel count) would fail here.
    const ImageSet set = estimateSet();
    const PackModel m = bakePack(set, estimateBake(ChannelMode::JointRgba, 1));
    double rgb = 0;
    for (int v = 0; v < set.size(); ++v)
        rgb += mse(set.images[size_t(v)], reconstructView(m, v), false);
    rgb /= set.size();
    EXPECT_GT(std::abs(rgb - predictedMse(m)), 1e-2 * predictedMse(m));
}

TEST(EstimatePredictedMse, RebudgetedModelPredictsItsOwnError) {
    const ImageSet set = estimateSet();
    const PackModel full = bakePack(set, estimateBake(ChannelMode::JointRgba, 8));
    BudgetSettings b;
    b.mode = BudgetMode::ExplainedVariance;
    b.explainedVariance = 0.9;
    const PackModel cut = rebudget(full, b);
    EXPECT_NEAR(predictedMse(cut), measuredRgbaMse(set, cut), 1e-4 * measuredRgbaMse(set, cut));
    EXPECT_GT(predictedMse(cut), predictedMse(full));
}

TEST(EstimatePsnrFromMse, AnalyticValues) {
    EXPECT_DOUBLE_EQ(psnrFromMse(0.01), 20.0);
    EXPECT_DOUBLE_EQ(psnrFromMse(1e-4, 1.0), 40.0);
    EXPECT_NEAR(psnrFromMse(4.0, 2.0), 0.0, 1e-12);
    EXPECT_TRUE(std::isinf(psnrFromMse(0.0)));
    EXPECT_EQ(predictedMse(PackModel{}), 0.0);
}

TEST(EstimateQualityCurve, ExactSizesSortedAndMonotone) {
    const ImageSet set = estimateSet();
    const PackModel full = bakePack(set, estimateBake(ChannelMode::JointRgba, 10));
    for (BudgetMode mode : {BudgetMode::FixedK, BudgetMode::ExplainedVariance}) {
        BudgetSettings base;
        base.mode = mode;
        base.maxK = 10;
        const std::vector<QualityPoint> curve = qualityCurve(full, base);
        ASSERT_EQ(curve.size(), qualitySweep(full, base).size());
        ASSERT_GE(curve.size(), 5u);
        for (size_t i = 0; i < curve.size(); ++i) {
            const PackModel m = rebudget(full, curve[i].budget);
            EXPECT_EQ(curve[i].packBytes, packFileSize(m));
            EXPECT_DOUBLE_EQ(curve[i].predictedPsnr, psnrFromMse(predictedMse(m)));
            if (i > 0) {
                EXPECT_GE(curve[i].packBytes, curve[i - 1].packBytes);
                // More bytes means more components kept, so less discarded energy.
                EXPECT_GE(curve[i].predictedPsnr, curve[i - 1].predictedPsnr - 1e-9);
            }
        }
        EXPECT_GT(curve.back().packBytes, curve.front().packBytes);
    }
}

TEST(EstimateBakeTime, PcaCostByHand) {
    // 10 x 6 image, 4 px cells: cell value counts (x 4 channels) 64 64 32 / 32 32 16; 5 views.
    // cost = sum 5 * v * min(5, v) = 25 * 240.
    const BakeWorkload w{5, 10, 6, 4, ChannelMode::JointRgba};
    EXPECT_DOUBLE_EQ(pcaCost(w), 25.0 * 240.0);
    // Per channel: four blocks per cell of a quarter of the values each.
    const BakeWorkload p{5, 10, 6, 4, ChannelMode::PerChannel};
    EXPECT_DOUBLE_EQ(pcaCost(p), 4.0 * 5.0 * (16 * 5 + 16 * 5 + 8 * 5 + 8 * 5 + 8 * 5 + 4 * 4));
    EXPECT_EQ(pcaCost(BakeWorkload{}), 0.0);
}

TEST(EstimateBakeTime, ScalesWithRaysAndGramCost) {
    const BakeTiming t{2.0, 3.0};
    const BakeWorkload from{100, 64, 64, 8, ChannelMode::JointRgba};
    const BakeTiming same = extrapolateBakeTime(t, from, from);
    EXPECT_DOUBLE_EQ(same.renderSeconds, 2.0);
    EXPECT_DOUBLE_EQ(same.pcaSeconds, 3.0);
    BakeWorkload more = from;
    more.views = 400; // values per block (256) < views: the cost goes as views * values^2
    const BakeTiming scaled = extrapolateBakeTime(t, from, more);
    EXPECT_DOUBLE_EQ(scaled.renderSeconds, 8.0);
    EXPECT_NEAR(scaled.pcaSeconds, 3.0 * (400.0 * 256 * 256) / (100.0 * 256 * 100), 1e-9);
    const BakeTiming none = extrapolateBakeTime(t, BakeWorkload{}, more);
    EXPECT_EQ(none.renderSeconds, 0.0);
    EXPECT_EQ(none.pcaSeconds, 0.0);
}
