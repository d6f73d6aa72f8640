// bakeBestCellSize (BestCellSize.h): the budget's choice of one cell size for the pack.
#include "SmallProject.h"
#include "TestSupport.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/pipeline/BestCellSize.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"

#include <gtest/gtest.h>

using namespace eigenpack;

namespace {

// The small default project (SmallProject.h), RGB only.
Project smallProject() {
    Project p = test::smallDefaultProject();
    setAlphaMode(p.bake, AlphaMode::Drop);
    return p;
}

double measured(const PackModel& pack, const ImageSet& views) {
    EvaluateOptions o;
    o.ssims = SsimSet::None;
    return evaluatePack(pack, views, o).psnrOverall;
}

} // namespace

// Bytes: every trial is bakeProject at its size measured over every view, and the kept pack is the
// trial of the highest measured PSNR, byte for byte.
TEST(BestCellSize, ABytesBudgetKeepsTheHighestMeasuredPsnr) {
    Project p = smallProject();
    p.rdBudget.mode = RdBudgetMode::Bytes;
    p.rdBudget.bytes = 30000.0;
    const ImageSet views = renderViews(p, loadProjectVolume(p));
    const BakeRequest request = bakeRequest(p);
    int told = 0;
    const BestCellSizeBake best =
        bakeBestCellSize(views, request, {4, 8, 20}, {}, [&](const CellSizeTrial&) { ++told; });
    ASSERT_EQ(best.trials.size(), 3u);
    EXPECT_EQ(told, 3);
    double top = -1;
    int topCell = 0;
    for (const CellSizeTrial& t : best.trials) {
        BakeRequest r = request;
        r.bake.cellSize = t.cellSize;
        const BakedPack one = bakeProject(views, r);
        EXPECT_EQ(one.bytes, t.bytes) << t.cellSize;
        EXPECT_LE(double(t.bytes), p.rdBudget.bytes);
        EXPECT_DOUBLE_EQ(measured(one.pack, views), t.psnr) << t.cellSize;
        EXPECT_DOUBLE_EQ(one.predicted.psnr, t.predictedPsnr) << t.cellSize;
        if (t.psnr > top) {
            top = t.psnr;
            topCell = t.cellSize;
        }
        if (t.cellSize == best.cellSize) {
            EXPECT_EQ(best.baked.file, one.file);
        }
    }
    EXPECT_EQ(best.cellSize, topCell);
    EXPECT_EQ(best.baked.pack.cellSize, topCell);
    EXPECT_EQ(serializePack(best.baked.pack), best.baked.file);
}

// PSNR target: the smallest pack that reaches it (measured); none reaching: the highest PSNR.
TEST(BestCellSize, APsnrTargetKeepsTheSmallestPackThatReachesIt) {
    Project p = smallProject();
    p.rdBudget.mode = RdBudgetMode::TargetPsnr;
    const ImageSet views = renderViews(p, loadProjectVolume(p));
    for (double target : {40.0, 500.0}) {
        p.rdBudget.targetPsnr = target;
        const BestCellSizeBake best = bakeBestCellSize(views, bakeRequest(p), {4, 8, 20});
        const CellSizeTrial* expect = nullptr;
        for (const CellSizeTrial& t : best.trials) {
            const bool reaches = t.psnr >= target;
            if (!expect) {
                expect = &t;
                continue;
            }
            const bool expectReaches = expect->psnr >= target;
            if (reaches != expectReaches ? reaches
                : reaches                ? t.bytes < expect->bytes
                                         : t.psnr > expect->psnr)
                expect = &t;
        }
        ASSERT_NE(expect, nullptr);
        EXPECT_EQ(best.cellSize, expect->cellSize) << target;
        EXPECT_EQ(best.baked.bytes, expect->bytes) << target;
        EXPECT_EQ(best.reached, expect->psnr >= target) << target;
        if (target == 40.0) {
            EXPECT_GE(expect->psnr, target); // reachable here
        }
    }
}

// A byte budget below one size's pack with no components (4 px: many more block records) but not
// another's: that size is a failed trial, the other is kept; when every size fails it is an error.
TEST(BestCellSize, ASizeThatCannotMeetTheBudgetIsSkipped) {
    Project p = smallProject();
    p.rdBudget.mode = RdBudgetMode::Bytes;
    const ImageSet views = renderViews(p, loadProjectVolume(p));
    bool found = false;
    for (double budget = 20000; budget > 500 && !found; budget *= 0.85) {
        p.rdBudget.bytes = budget;
        BakeRequest small = bakeRequest(p), large = small;
        small.bake.cellSize = 4;
        large.bake.cellSize = 20;
        bool smallFails = false, largeFits = true;
        try {
            bakeProject(views, small);
        } catch (const Error&) {
            smallFails = true;
        }
        try {
            bakeProject(views, large);
        } catch (const Error&) {
            largeFits = false;
        }
        if (!smallFails) continue;
        if (!largeFits) {
            test::expectErrorContaining(
                [&] {
                    bakeBestCellSize(views, bakeRequest(p), {4, 20});
                },
                "no size could be baked (4 px: ");
            break;
        }
        found = true;
        const BestCellSizeBake best = bakeBestCellSize(views, bakeRequest(p), {4, 20});
        ASSERT_EQ(best.trials.size(), 2u);
        EXPECT_FALSE(best.trials[0].failed.empty());
        EXPECT_TRUE(best.trials[1].failed.empty());
        EXPECT_EQ(best.cellSize, 20);
        EXPECT_LE(double(best.baked.bytes), budget);
    }
    EXPECT_TRUE(found) << "no budget between the two sizes' smallest packs";
}

TEST(BestCellSize, BadRequestsAreErrors) {
    Project p = smallProject();
    const ImageSet views = renderViews(p, loadProjectVolume(p));
    p.rdBudget.mode = RdBudgetMode::Off;
    test::expectErrorContaining([&] { bakeBestCellSize(views, bakeRequest(p), {4, 8}); }, "needs a budget");
    p.rdBudget.mode = RdBudgetMode::Bytes;
    p.rdBudget.bytes = 30000.0;
    test::expectErrorContaining([&] { bakeBestCellSize(views, bakeRequest(p), {}); }, "at least one");
    test::expectErrorContaining([&] { bakeBestCellSize(views, bakeRequest(p), {4, 0}); }, "not a size");
}
