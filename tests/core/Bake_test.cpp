#include "BakeTestSupport.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/CellGrid.h"
#include "eigenpack/core/CellPca.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <cstring>
#include <gtest/gtest.h>
#include <limits>
#include <numeric>
#include <random>
#include <string>

using namespace eigenpack;
using eigenpack::test::expectIdentical;
using eigenpack::test::syntheticBakeSet;

namespace {

BakeSettings settings(ChannelMode mode, BudgetMode budget, int fixedK = 3, int threads = 1) {
    BakeSettings s;
    s.cellSize = 5;
    s.channelMode = mode;
    s.budget.mode = budget;
    s.budget.fixedK = fixedK;
    s.threads = threads;
    return s;
}

// Test-local reconstruction of view v: mean + sum score * basis per block, Empty -> 0.
ImageRGBA reconstruct(const PackModel& pack, int v) {
    ImageRGBA img(pack.imageWidth, pack.imageHeight);
    for (size_t b = 0; b < pack.blocks.size(); ++b) {
        const BlockModel& blk = pack.blocks[b];
        const int n = blk.valueCount();
        for (int i = 0; i < n; ++i) {
            double r = 0;
            if (blk.kind != BlockKind::Empty) r = blk.mean[size_t(i)];
            for (int c = 0; c < blk.k; ++c)
                r += double(pack.scores[size_t(v) * pack.scoresPerView + pack.scoreOffset[b] + size_t(c)]) *
                     double(blk.basis[size_t(c) * size_t(n) + size_t(i)]);
            const int pixel = i / blk.channelCount, channel = blk.firstChannel + i % blk.channelCount;
            img.pixel(blk.x + pixel % blk.width, blk.y + pixel / blk.width)[channel] = float(r);
        }
    }
    return img;
}

struct ErrorSums {
    double squared = 0, worst = 0, raw = 0;
};

// worst is over pixels with x >= worstFromX.
ErrorSums reconstructionError(const ImageSet& set, const PackModel& pack, int worstFromX = 0) {
    ErrorSums e;
    for (int v = 0; v < set.size(); ++v) {
        ImageRGBA r = reconstruct(pack, v);
        for (size_t i = 0; i < r.rgba.size(); ++i) {
            double d = double(set.images[size_t(v)].rgba[i]) - double(r.rgba[i]);
            e.squared += d * d;
            if (int(i / 4) % r.width >= worstFromX) e.worst = std::max(e.worst, std::abs(d));
            e.raw += double(set.images[size_t(v)].rgba[i]) * double(set.images[size_t(v)].rgba[i]);
        }
    }
    return e;
}

double discarded(const PackModel& pack) {
    double d = 0;
    for (const BlockModel& b : pack.blocks)
        d += b.discardedEnergy;
    return d;
}

void expectConsistentModel(const ImageSet& set, const PackModel& pack, const BakeSettings& s) {
    CellGrid grid = makeCellGrid(set.width(), set.height(), s.cellSize);
    EXPECT_EQ(pack.imageWidth, set.width());
    EXPECT_EQ(pack.imageHeight, set.height());
    EXPECT_EQ(pack.cellSize, s.cellSize);
    EXPECT_EQ(pack.channelMode, s.channelMode);
    EXPECT_EQ(pack.storage, s.storage);
    ASSERT_EQ(pack.viewCount(), set.size());
    for (int v = 0; v < set.size(); ++v) {
        EXPECT_EQ(pack.viewAzEl[size_t(v)][0], set.viewSet[v].azimuthDeg);
        EXPECT_EQ(pack.viewAzEl[size_t(v)][1], set.viewSet[v].elevationDeg);
    }
    ASSERT_EQ(pack.blocks.size(), blockLayout(grid, s.channelMode).size());
    ASSERT_EQ(pack.scoreOffset.size(), pack.blocks.size());
    uint32_t offset = 0;
    for (size_t b = 0; b < pack.blocks.size(); ++b) {
        const BlockModel& blk = pack.blocks[b];
        EXPECT_EQ(pack.scoreOffset[b], offset);
        offset += uint32_t(blk.k);
        const size_t n = size_t(blk.valueCount());
        switch (blk.kind) {
        case BlockKind::Empty:
            EXPECT_EQ(blk.k, 0);
            EXPECT_TRUE(blk.mean.empty());
            EXPECT_EQ(blk.discardedEnergy, blk.totalEnergy);
            break;
        case BlockKind::Constant:
            EXPECT_EQ(blk.k, 0);
            EXPECT_EQ(blk.mean.size(), n);
            EXPECT_EQ(blk.discardedEnergy, blk.totalEnergy);
            EXPECT_LT(blk.totalEnergy / double(n * size_t(set.size())), s.budget.constantThreshold);
            break;
        case BlockKind::Pca: {
            EXPECT_GE(blk.k, 1);
            EXPECT_EQ(blk.mean.size(), n);
            ASSERT_EQ(blk.basis.size(), size_t(blk.k) * n);
            ASSERT_EQ(blk.eigenvalues.size(), size_t(blk.k));
            double kept = std::accumulate(blk.eigenvalues.begin(), blk.eigenvalues.end(), 0.0);
            EXPECT_NEAR(kept + blk.discardedEnergy, blk.totalEnergy, 1e-9 * blk.totalEnergy);
            for (int i = 0; i < blk.k; ++i) {
                if (i > 0) {
                    EXPECT_LE(blk.eigenvalues[size_t(i)], blk.eigenvalues[size_t(i - 1)]);
                }
                for (int j = 0; j <= i; ++j) {
                    double dot = 0;
                    for (size_t t = 0; t < n; ++t)
                        dot += double(blk.basis[size_t(i) * n + t]) * double(blk.basis[size_t(j) * n + t]);
                    EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, 1e-5);
                }
            }
            break;
        }
        }
    }
    EXPECT_EQ(pack.scoresPerView, offset);
    EXPECT_EQ(pack.scores.size(), size_t(offset) * size_t(set.size()));

    KStats st = kStatistics(pack);
    EXPECT_EQ(st.blocks, int(pack.blocks.size()));
    EXPECT_EQ(st.empty + st.constant + st.pca, st.blocks);
    EXPECT_EQ(std::accumulate(st.histogram.begin(), st.histogram.end(), 0), st.pca);
    EXPECT_NEAR(meanK(pack) * st.blocks, double(offset), 1e-9)
        << "mean k over all blocks = scores per view / blocks";
    int w = 0, h = 0;
    std::vector<uint8_t> map = kMapRgb(pack, w, h);
    const int scale = s.channelMode == ChannelMode::PerChannel ? 2 : 1;
    EXPECT_EQ(w, grid.columns() * scale);
    EXPECT_EQ(h, grid.rows() * scale);
    EXPECT_EQ(map.size(), size_t(w) * size_t(h) * 3);
}

std::string bakeError(const ImageSet& set, const BakeSettings& s, const BakeProgress& p = {}) {
    try {
        bakePack(set, s, p);
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

} // namespace

TEST(Bake, ReconstructionErrorIsTheDiscardedEnergyInBothChannelModes) {
    const ImageSet set = syntheticBakeSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (BudgetMode budget : {BudgetMode::ExplainedVariance, BudgetMode::FixedK}) {
            SCOPED_TRACE(testing::Message() << "per channel " << (mode == ChannelMode::PerChannel)
                                            << ", fixed k " << (budget == BudgetMode::FixedK));
            BakeSettings s = settings(mode, budget);
            PackModel pack = bakePack(set, s);
            expectConsistentModel(set, pack, s);
            ErrorSums e = reconstructionError(set, pack);
            const double d = discarded(pack);
            EXPECT_GT(d, 0.0);
            // 1e-4 relative, plus the float floor of storing mean / basis / scores as floats.
            EXPECT_NEAR(e.squared, d, 1e-4 * d + 1e-11 * e.raw);
        }
}

TEST(Bake, ClassifiesTheSyntheticRegions) {
    const ImageSet set = syntheticBakeSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        PackModel pack = bakePack(set, settings(mode, BudgetMode::ExplainedVariance));
        for (const BlockModel& b : pack.blocks) {
            const int col = b.cell % 5, row = b.cell / 5;
            BlockKind expected = col == 0   ? BlockKind::Empty
                                 : row == 3 ? BlockKind::Constant
                                            : BlockKind::Pca;
            EXPECT_EQ(b.kind, expected) << "cell " << b.cell << " channel " << b.firstChannel;
        }
        KStats st = kStatistics(pack);
        const int perCell = mode == ChannelMode::PerChannel ? 4 : 1;
        EXPECT_EQ(st.empty, 4 * perCell);
        EXPECT_EQ(st.constant, 4 * perCell);
        EXPECT_EQ(st.pca, 12 * perCell);
    }
}

TEST(Bake, AllComponentsReconstructExactly) {
    const ImageSet set = syntheticBakeSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        BakeSettings s = settings(mode, BudgetMode::FixedK, 100);
        PackModel pack = bakePack(set, s);
        expectConsistentModel(set, pack, s);
        ErrorSums e = reconstructionError(set, pack, 5);
        double lost = 0, emptyEnergy = 0;
        for (const BlockModel& b : pack.blocks)
            (b.kind == BlockKind::Empty ? emptyEnergy : lost) += b.discardedEnergy;
        EXPECT_LT(lost, 1e-12 * e.raw);
        EXPECT_GT(emptyEnergy, 1e-5);
        EXPECT_NEAR(e.squared, emptyEnergy,
                    1e-4 * emptyEnergy + 1e-11 * e.raw); // Empty blocks drop their values
        EXPECT_LT(e.worst, 1e-5);
        for (const BlockModel& b : pack.blocks)
            if (b.kind == BlockKind::Pca) {
                EXPECT_LE(b.k, std::min(set.size() - 1, b.valueCount())); // clamped to the rank
            }
    }
}

// dropAlpha: the pack holds no alpha (every alpha entry of means and bases is 0, per-channel
// alpha blocks are Empty at no energy), still reproduces RGB exactly with all components, and
// classifies Empty cells by the views' alpha as before.
TEST(Bake, DroppedAlphaStoresRgbOnly) {
    const ImageSet set = syntheticBakeSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        SCOPED_TRACE(testing::Message() << "per channel " << (mode == ChannelMode::PerChannel));
        BakeSettings s = settings(mode, BudgetMode::FixedK, 100);
        const PackModel kept = bakePack(set, s);
        s.dropAlpha = true;
        const PackModel pack = bakePack(set, s);
        expectConsistentModel(set, pack, s);
        ASSERT_EQ(pack.blocks.size(), kept.blocks.size());
        int alphaValues = 0;
        for (size_t b = 0; b < pack.blocks.size(); ++b) {
            const BlockModel& blk = pack.blocks[b];
            if (blk.firstChannel == 3) {
                EXPECT_EQ(blk.kind, BlockKind::Empty) << "alpha block of cell " << blk.cell;
                EXPECT_EQ(blk.totalEnergy, 0.0);
                continue;
            }
            EXPECT_EQ(blk.kind == BlockKind::Empty, kept.blocks[b].kind == BlockKind::Empty)
                << "cell " << blk.cell;
            if (blk.channelCount != 4) continue;
            const size_t n = size_t(blk.valueCount());
            for (size_t i = 3; i < blk.mean.size(); i += 4, ++alphaValues)
                EXPECT_EQ(blk.mean[i], 0.0f);
            for (int j = 0; j < blk.k; ++j)
                for (size_t i = 3; i < n; i += 4, ++alphaValues)
                    EXPECT_EQ(blk.basis[size_t(j) * n + i], 0.0f);
        }
        if (mode == ChannelMode::JointRgba) {
            EXPECT_GT(alphaValues, 0);
        }
        double worstRgb = 0, worstAlpha = 0;
        for (int v = 0; v < set.size(); ++v) {
            const ImageRGBA r = reconstruct(pack, v);
            for (size_t i = 0; i < r.rgba.size(); ++i) {
                if (int(i / 4) % r.width < 5) continue; // column 0: Empty cells
                if (i % 4 == 3)
                    worstAlpha = std::max(worstAlpha, std::abs(double(r.rgba[i])));
                else
                    worstRgb = std::max(worstRgb,
                                        std::abs(double(set.images[size_t(v)].rgba[i]) - double(r.rgba[i])));
            }
        }
        EXPECT_LT(worstRgb, 1e-5);
        EXPECT_EQ(worstAlpha, 0.0);
    }
}

TEST(Bake, ThreadCountDoesNotChangeABit) {
    const ImageSet set = syntheticBakeSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        PackModel one = bakePack(set, settings(mode, BudgetMode::ExplainedVariance, 3, 1));
        PackModel two = bakePack(set, settings(mode, BudgetMode::ExplainedVariance, 3, 2));
        PackModel three = bakePack(set, settings(mode, BudgetMode::ExplainedVariance, 3, 3));
        expectIdentical(one, two);
        expectIdentical(one, three);
    }
}

TEST(Bake, EmptyAndConstantThresholdsAreSharp) {
    // 2 views of 4 x 4 images, 2 px cells: cell 0 alpha below 1/1024 (Empty), cell 1 alpha at
    // 1/1024 in one view (not Empty; tiny variance, so Constant), cell 2 per-value variance
    // 0.49e-6 (Constant), cell 3 1.44e-6 (Pca, rank 1).
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = 2, .elevationCount = 1});
    for (int v = 0; v < 2; ++v) {
        ImageRGBA img(4, 4);
        const float sign = v == 0 ? -1.0f : 1.0f;
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x) {
                float* p = img.pixel(x, y);
                float value = 0, alpha = 0;
                if (y < 2 && x < 2) alpha = (v == 0 ? 0.4f : 0.9f) / 1024, value = alpha * 0.5f;
                if (y < 2 && x >= 2) alpha = v == 0 ? 0.0f : 1.0f / 1024;
                if (y >= 2 && x < 2) alpha = value = 0.5f + sign * 0.7e-3f;
                if (y >= 2 && x >= 2) alpha = value = 0.5f + sign * 1.2e-3f;
                p[0] = p[1] = p[2] = value;
                p[3] = alpha;
            }
        set.images.push_back(std::move(img));
    }
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        BakeSettings s = settings(mode, BudgetMode::ExplainedVariance);
        s.cellSize = 2;
        PackModel pack = bakePack(set, s);
        const BlockKind expected[4] = {BlockKind::Empty, BlockKind::Constant, BlockKind::Constant,
                                       BlockKind::Pca};
        for (const BlockModel& b : pack.blocks) {
            EXPECT_EQ(b.kind, expected[b.cell]) << "cell " << b.cell << " channel " << b.firstChannel;
            if (b.kind == BlockKind::Pca) {
                EXPECT_EQ(b.k, 1);
            }
        }
        ErrorSums e = reconstructionError(set, pack);
        EXPECT_NEAR(e.squared, discarded(pack), 1e-4 * discarded(pack));

        s.budget.transparentAlpha = 0;  // nothing is below 0: no Empty blocks
        s.budget.constantThreshold = 0; // and nothing Constant unless exactly flat
        pack = bakePack(set, s);
        for (const BlockModel& b : pack.blocks) {
            // Cell 1's colour channels are exactly 0 in both views: flat, so Constant even now.
            const bool flat = b.cell == 1 && b.channelCount == 1 && b.firstChannel < 3;
            EXPECT_EQ(b.kind, flat ? BlockKind::Constant : BlockKind::Pca)
                << "cell " << b.cell << " channel " << b.firstChannel;
        }
    }
}

TEST(Bake, ReportsProgressPerBlock) {
    const ImageSet set = syntheticBakeSet();
    std::vector<int> done;
    BakeProgress progress;
    progress.report = [&](const char* stage, int d, int total) {
        EXPECT_STREQ(stage, "pca");
        EXPECT_EQ(total, 20);
        done.push_back(d);
    };
    bakePack(set, settings(ChannelMode::JointRgba, BudgetMode::FixedK, 3, 2), progress);
    ASSERT_EQ(done.size(), 20u);
    for (size_t i = 0; i < done.size(); ++i)
        EXPECT_EQ(done[i], int(i) + 1);
}

TEST(Bake, CancelStopsTheBake) {
    const ImageSet set = syntheticBakeSet();
    std::atomic<bool> cancel{true};
    BakeProgress progress;
    progress.cancel = &cancel;
    EXPECT_EQ(bakeError(set, settings(ChannelMode::JointRgba, BudgetMode::FixedK), progress),
              "bake cancelled");
    cancel = false;
    int calls = 0;
    progress.report = [&](const char*, int d, int) {
        ++calls;
        if (d == 3) cancel = true;
    };
    EXPECT_EQ(bakeError(set, settings(ChannelMode::JointRgba, BudgetMode::FixedK, 3, 2), progress),
              "bake cancelled");
    EXPECT_LT(calls, 20);
}

TEST(Bake, RejectsBadInputsNamingTheProblem) {
    const ImageSet good = syntheticBakeSet();
    const BakeSettings s = settings(ChannelMode::JointRgba, BudgetMode::FixedK);
    auto contains = [](const std::string& text, const std::string& part) {
        return text.find(part) != std::string::npos;
    };

    ImageSet resized = good;
    resized.images[5] = ImageRGBA(22, 17);
    std::string e = bakeError(resized, s);
    EXPECT_TRUE(contains(e, "view 5 (azimuth 150, elevation -80) is 22x17 but view 0 is 23x17")) << e;

    ImageSet nan = good;
    nan.images[7].pixel(3, 4)[1] = std::numeric_limits<float>::quiet_NaN();
    e = bakeError(nan, s);
    EXPECT_TRUE(contains(e, "view 7 (azimuth 210")) << e;
    EXPECT_TRUE(contains(e, "non-finite value (NaN) at pixel (3, 4) channel 1")) << e;

    ImageSet inf = good;
    inf.images[30].pixel(22, 16)[3] = std::numeric_limits<float>::infinity();
    e = bakeError(inf, s);
    EXPECT_TRUE(contains(e, "view 30 ")) << e;
    EXPECT_TRUE(contains(e, "(infinity) at pixel (22, 16) channel 3")) << e;

    BakeSettings big = s;
    big.cellSize = 18;
    e = bakeError(good, big);
    EXPECT_TRUE(contains(e, "cell size 18 is larger than the 23x17 image")) << e;

    ImageSet missing = good;
    missing.images.pop_back();
    e = bakeError(missing, s);
    EXPECT_TRUE(contains(e, "36 views but there are 35 images")) << e;

    e = bakeError(ImageSet{}, s);
    EXPECT_TRUE(contains(e, "no images")) << e;

    BakeSettings threads = s;
    threads.threads = -1;
    EXPECT_TRUE(contains(bakeError(good, threads), "thread count must not be negative"));

    BakeSettings budget = s;
    budget.budget.fixedK = 0;
    EXPECT_TRUE(contains(bakeError(good, budget), "fixed k must be at least 1"));
}

TEST(Bake, KeepsTheRequestedStorageWithoutQuantising) {
    const ImageSet set = syntheticBakeSet();
    BakeSettings half = settings(ChannelMode::JointRgba, BudgetMode::FixedK);
    half.storage = StorageType::Float16;
    BakeSettings full = half;
    full.storage = StorageType::Float32;
    PackModel a = bakePack(set, half), b = bakePack(set, full);
    EXPECT_EQ(a.storage, StorageType::Float16);
    EXPECT_EQ(b.storage, StorageType::Float32);
    a.storage = b.storage;
    expectIdentical(a, b);
}

TEST(Bake, LeadingEigenpairsPathAgreesWithTheFullSolver) {
    // 144 views, 10 px joint cells: 400 values, Gram 144 x 144, where the bake computes only
    // the leading pairs. k and the discarded energy must be what the full spectrum gives.
    const ImageSet set = syntheticBakeSet(16, 9, 20, 20);
    for (BudgetMode mode : {BudgetMode::ExplainedVariance, BudgetMode::FixedK}) {
        SCOPED_TRACE(testing::Message() << "fixed k " << (mode == BudgetMode::FixedK));
        BakeSettings s = settings(ChannelMode::JointRgba, mode, 5, 2);
        s.cellSize = 10;
        PackModel pack = bakePack(set, s);
        expectConsistentModel(set, pack, s);
        ErrorSums e = reconstructionError(set, pack);
        EXPECT_NEAR(e.squared, discarded(pack), 1e-4 * discarded(pack) + 1e-11 * e.raw);
        int pcaBlocks = 0;
        for (const BlockModel& b : pack.blocks) {
            if (b.kind != BlockKind::Pca) continue;
            ++pcaBlocks;
            std::vector<float> data(size_t(b.valueCount()) * size_t(set.size()));
            gatherBlock(set, b, data);
            BlockPcaSolver solver(data.data(), set.size(), b.valueCount());
            ASSERT_TRUE(solver.leadingPays(b.k));
            BlockPca full = solver.full(s.budget.maxK);
            EXPECT_EQ(b.k, chooseK(full.eigenvalues, full.totalEnergy, s.budget)) << "cell " << b.cell;
            double fullDiscarded = full.totalEnergy;
            for (int i = 0; i < b.k; ++i)
                fullDiscarded -= full.eigenvalues[size_t(i)];
            EXPECT_NEAR(b.discardedEnergy, fullDiscarded, 1e-8 * full.totalEnergy) << "cell " << b.cell;
            for (int i = 0; i < std::min(b.k, 3); ++i) {
                double diff = 0;
                for (int j = 0; j < b.valueCount(); ++j)
                    diff = std::max(diff,
                                    double(std::abs(b.basis[size_t(i) * size_t(b.valueCount()) + size_t(j)] -
                                                    full.basis(i, j))));
                EXPECT_LT(diff, 1e-4) << "cell " << b.cell << " component " << i;
            }
        }
        EXPECT_GE(pcaBlocks, 2);
    }
}
