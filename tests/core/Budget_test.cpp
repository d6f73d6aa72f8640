#include "eigenpack/core/Budget.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>
#include <numeric>
#include <random>
#include <string>

using namespace eigenpack;

namespace {

BudgetSettings fixed(int k) {
    BudgetSettings s;
    s.mode = BudgetMode::FixedK;
    s.fixedK = k;
    return s;
}

BudgetSettings explained(double f, int maxK = 64) {
    BudgetSettings s;
    s.mode = BudgetMode::ExplainedVariance;
    s.explainedVariance = f;
    s.maxK = maxK;
    return s;
}

std::string errorOf(const BudgetSettings& s) {
    try {
        validateBudget(s);
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

BlockModel block(int cell, BlockKind kind, int k, int channel = 0, int channels = 4) {
    BlockModel b;
    b.cell = cell;
    b.kind = kind;
    b.k = k;
    b.firstChannel = channel;
    b.channelCount = channels;
    return b;
}

} // namespace

TEST(Budget, FixedKClampsToTheRank) {
    std::vector<double> ev{5, 3, 1};
    EXPECT_EQ(chooseK(ev, 9, fixed(8)), 3);
    EXPECT_EQ(chooseK(ev, 9, fixed(2)), 2);
    EXPECT_EQ(chooseK(ev, 9, fixed(3)), 3);
    EXPECT_EQ(chooseK({}, 0, fixed(8)), 0);
    BudgetSettings s = fixed(100);
    s.maxK = 2; // maxK bounds only the explained-variance mode
    EXPECT_EQ(chooseK(std::vector<double>(50, 1.0), 50, s), 50);
}

TEST(Budget, ExplainedVariancePicksTheSmallestSufficientK) {
    std::vector<double> ev{50, 30, 15, 5};
    EXPECT_EQ(chooseK(ev, 100, explained(0.5)), 1);
    EXPECT_EQ(chooseK(ev, 100, explained(0.8)), 2); // 80 reaches 80 exactly
    EXPECT_EQ(chooseK(ev, 100, explained(0.81)), 3);
    EXPECT_EQ(chooseK(ev, 100, explained(0.95)), 3);
    EXPECT_EQ(chooseK(ev, 100, explained(1.0)), 4);
    EXPECT_EQ(chooseK(ev, 100, explained(1.0, 2)), 2);
    // Total energy above the retained spectrum (rank-dropped tail): never more than the rank.
    EXPECT_EQ(chooseK(ev, 100.5, explained(1.0)), 4);
    EXPECT_EQ(chooseK({}, 0, explained(0.99)), 0);

    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<double> e(size_t(1 + trial % 40));
        for (double& x : e)
            x = std::pow(u(rng), 3.0) * 100;
        std::sort(e.rbegin(), e.rend());
        double total = std::accumulate(e.begin(), e.end(), 0.0);
        double f = 0.05 + 0.95 * u(rng);
        int k = chooseK(e, total, explained(f));
        ASSERT_GE(k, 1);
        double upToK = std::accumulate(e.begin(), e.begin() + k, 0.0);
        double upToKMinus1 = upToK - e[size_t(k - 1)];
        if (k < int(e.size())) {
            EXPECT_GE(upToK, f * total) << "trial " << trial;
        }
        EXPECT_LT(upToKMinus1, f * total) << "trial " << trial;
    }
}

TEST(Budget, RejectsBadSettingsByName) {
    EXPECT_EQ(errorOf(BudgetSettings{}), "no error");
    EXPECT_NE(errorOf(fixed(0)).find("fixed k must be at least 1, got 0"), std::string::npos);
    EXPECT_NE(errorOf(explained(0.0)).find("explained variance must be in (0, 1]"), std::string::npos);
    EXPECT_NE(errorOf(explained(1.5)).find("explained variance must be in (0, 1]"), std::string::npos);
    EXPECT_NE(errorOf(explained(std::nan(""))).find("explained variance"), std::string::npos);
    EXPECT_NE(errorOf(explained(0.9, 0)).find("max k must be at least 1"), std::string::npos);
    BudgetSettings s;
    s.constantThreshold = -1;
    EXPECT_NE(errorOf(s).find("constant threshold"), std::string::npos);
    s = BudgetSettings{};
    s.transparentAlpha = std::nanf("");
    EXPECT_NE(errorOf(s).find("transparent alpha"), std::string::npos);
    EXPECT_THROW(chooseK({1.0}, 1.0, fixed(-2)), Error);
}

TEST(Budget, KStatisticsCountKindsAndSummariseK) {
    PackModel p;
    p.blocks = {block(0, BlockKind::Empty, 0),    block(1, BlockKind::Constant, 0),
                block(2, BlockKind::Pca, 4),      block(3, BlockKind::Pca, 1),
                block(4, BlockKind::Pca, 9),      block(5, BlockKind::Pca, 4),
                block(6, BlockKind::Constant, 0), block(7, BlockKind::Pca, 2)};
    KStats st = kStatistics(p);
    EXPECT_EQ(st.blocks, 8);
    EXPECT_EQ(st.empty, 1);
    EXPECT_EQ(st.constant, 2);
    EXPECT_EQ(st.pca, 5);
    EXPECT_DOUBLE_EQ(meanK(p), 20.0 / 8) << "the one mean k: over all blocks, Empty and Constant as 0";
    EXPECT_EQ(st.minK, 1);
    EXPECT_EQ(st.maxK, 9);
    EXPECT_EQ(st.medianK, 4);
    ASSERT_EQ(st.histogram.size(), 10u);
    EXPECT_EQ(st.histogram[4], 2);
    EXPECT_EQ(st.histogram[1], 1);
    EXPECT_EQ(st.histogram[0], 0);
    EXPECT_EQ(std::accumulate(st.histogram.begin(), st.histogram.end(), 0), st.pca);

    PackModel none;
    none.blocks = {block(0, BlockKind::Empty, 0)};
    KStats e = kStatistics(none);
    EXPECT_EQ(e.pca, 0);
    EXPECT_EQ(meanK(none), 0);
    EXPECT_EQ(meanK(PackModel{}), 0) << "no blocks";
    EXPECT_TRUE(e.histogram.empty());
}

TEST(Budget, KMapHasOnePixelPerCellAndTellsKindsApart) {
    PackModel p;
    p.imageWidth = 23;
    p.imageHeight = 17;
    p.cellSize = 10; // 3 x 2 cells
    p.blocks = {block(0, BlockKind::Empty, 0), block(1, BlockKind::Constant, 0), block(2, BlockKind::Pca, 1),
                block(3, BlockKind::Pca, 5),   block(4, BlockKind::Pca, 9),      block(5, BlockKind::Pca, 9)};
    int w = 0, h = 0;
    std::vector<uint8_t> rgb = kMapRgb(p, w, h);
    ASSERT_EQ(w, 3);
    ASSERT_EQ(h, 2);
    ASSERT_EQ(rgb.size(), 3u * 2u * 3u);
    auto px = [&](int x, int y) {
        size_t at = (size_t(y) * size_t(w) + size_t(x)) * 3;
        return std::array<int, 3>{rgb[at], rgb[at + 1], rgb[at + 2]};
    };
    EXPECT_EQ(px(0, 0), (std::array<int, 3>{kMapEmptyGrey, kMapEmptyGrey, kMapEmptyGrey}));
    EXPECT_EQ(px(1, 0), (std::array<int, 3>{kMapConstantGrey, kMapConstantGrey, kMapConstantGrey}));
    EXPECT_EQ(px(1, 1), px(2, 1)); // same k, same colour
    auto brightness = [](std::array<int, 3> c) { return c[0] + c[1] + c[2]; };
    EXPECT_LT(brightness(px(2, 0)), brightness(px(0, 1))); // the ramp brightens with k
    EXPECT_LT(brightness(px(0, 1)), brightness(px(1, 1)));
    for (auto c : {px(2, 0), px(0, 1), px(1, 1)})
        EXPECT_FALSE(c[0] == c[1] && c[1] == c[2]); // never grey

    PackModel split = p;
    split.channelMode = ChannelMode::PerChannel;
    split.blocks.clear();
    for (int cell = 0; cell < 6; ++cell)
        for (int c = 0; c < 4; ++c)
            split.blocks.push_back(
                block(cell, c == 3 ? BlockKind::Constant : BlockKind::Pca, 1 + cell, c, 1));
    rgb = kMapRgb(split, w, h);
    ASSERT_EQ(w, 6);
    ASSERT_EQ(h, 4);
    // Cell 4 (column 1, row 1): alpha (channel 3) at (3, 3) is constant grey, the others on the ramp.
    EXPECT_EQ(px(3, 3), (std::array<int, 3>{kMapConstantGrey, kMapConstantGrey, kMapConstantGrey}));
    EXPECT_EQ(px(2, 2), px(3, 2));
    EXPECT_EQ(px(2, 2), px(2, 3));
    EXPECT_NE(px(2, 2), px(0, 0));

    PackModel bad = p;
    bad.blocks.push_back(block(6, BlockKind::Pca, 1));
    EXPECT_THROW(kMapRgb(bad, w, h), Error);
}
