// Project settings of the pipeline's bakes (BakeProject.h): separate alpha (bake.alpha
// "separate": every bake -- the views in memory, the views released while planning, the views
// rendered in bands -- gives the pack the alpha split's own functions give, AlphaSplit.h, growth
// included) and the basis coding (bake.rate_distortion.basis_coding).
#include "SmallProject.h"
#include "TestSupport.h"
#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"

#include <gtest/gtest.h>
#include <string>

using namespace eigenpack;

namespace {

// The small default project (SmallProject.h) in 5 px cells with separate alpha.
Project smallProject() {
    Project p = test::smallDefaultProject();
    p.bake.cellSize = 5;
    setAlphaMode(p.bake, AlphaMode::Separate);
    return p;
}

} // namespace

TEST(BakeProjectAlpha, EveryPipelineBakeIsTheAlphaSplitsPackGrowthIncluded) {
    Project p = smallProject();
    ASSERT_EQ(p.rdBudget.mode, RdBudgetMode::Bytes) << "the default project has a byte budget";
    p.rdBudget.maxK = 2;        // few components baked: the plan caps cells and they grow
    p.rdBudget.bytes = 60000.0; // about a third of the every-component pack
    const Volume volume = loadProjectVolume(p);
    const ImageSet set = renderViews(p, volume);
    const BakeRequest request = bakeRequest(p);
    ASSERT_TRUE(request.bake.separateAlpha);

    // The alpha split's functions, as `eigenpack bake VIEWS --alpha separate` called them before
    // the setting: the RGB-only bake merged with its alpha fit, grown with its own re-bake.
    BakeSettings settings = fullBakeSettings(request);
    setAlphaMode(settings, AlphaMode::Keep);
    PackModel rgb;
    PackModel full = bakePackAlphaSeparateToGrow(set, settings, rgb);
    const BakedPack expected = planGrowing(alphaSeparateRegrow(set, settings, rgb), full, request);
    ASSERT_TRUE(expected.rd);
    EXPECT_GT(expected.growth.rounds, 0) << "the test wants capped cells grown";
    EXPECT_EQ(expected.pack.basisAlphaFactor, alphaSeparateRowFactor());
    EXPECT_LE(double(expected.bytes), p.rdBudget.bytes);

    const BakedPack inMemory = bakeProject(set, request);
    ImageSet owned = set;
    const BakedPack released = bakeProject(std::move(owned), request);
    const BakedPack streamed = bakeProjectStreamed(p, volume, request, StreamingBakeSettings{});
    for (const BakedPack* b : {&inMemory, &released, &streamed}) {
        EXPECT_EQ(b->growth.rounds, expected.growth.rounds);
        EXPECT_EQ(b->file, expected.file) << "the same pack, to the byte";
    }
}

TEST(BakeProjectAlpha, FixedKKeepsTheRgbOnlyPacksRgbAndFitsAlpha) {
    Project p = smallProject();
    p.rdBudget.mode = RdBudgetMode::Off;
    p.bake.budget.mode = BudgetMode::FixedK;
    p.bake.budget.fixedK = 3;
    const Volume volume = loadProjectVolume(p);
    const ImageSet set = renderViews(p, volume);
    const PackModel separate = bakeProject(set, bakeRequest(p)).pack;
    const PackModel streamed = bakeProjectStreamed(p, volume, bakeRequest(p), StreamingBakeSettings{}).pack;
    Project drop = p;
    setAlphaMode(drop.bake, AlphaMode::Drop);
    const PackModel rgb = bakeProject(set, bakeRequest(drop)).pack;
    // The pack is the merge without alpha components, bit for bit, in memory and streamed.
    EXPECT_EQ(serializePack(separate),
              serializePack(mergeAlphaComponents(rgb, set, 0.0, -1, AlphaRows::Regressed)));
    EXPECT_EQ(serializePack(streamed), serializePack(separate));
    // Same k and scores as the RGB-only pack, so RGB reconstructs to the same values; alpha is
    // the fit, far closer to the views' than the RGB-only pack's alpha of 0.
    ASSERT_EQ(separate.scores, rgb.scores);
    double alphaError = 0, rgbOnlyAlphaError = 0;
    int alphaValues = 0;
    for (int v = 0; v < set.size(); ++v) {
        const ImageRGBA a = reconstructView(separate, v), b = reconstructView(rgb, v);
        const ImageRGBA& truth = set.images[size_t(v)];
        for (size_t i = 0; i < a.rgba.size(); ++i) {
            if (i % 4 != 3) {
                ASSERT_EQ(a.rgba[i], b.rgba[i]) << "view " << v << " value " << i;
                continue;
            }
            alphaError += double(a.rgba[i] - truth.rgba[i]) * double(a.rgba[i] - truth.rgba[i]);
            rgbOnlyAlphaError += double(truth.rgba[i]) * double(truth.rgba[i]);
            ++alphaValues;
        }
    }
    ASSERT_GT(rgbOnlyAlphaError, 0) << "the phantom's views have alpha";
    EXPECT_LT(alphaError, 0.1 * rgbOnlyAlphaError);
}

TEST(BakeProjectAlpha, BadCombinationsAreErrors) {
    Project p = smallProject();
    p.bake.channelMode = ChannelMode::PerChannel;
    const ImageSet set = renderViews(p, loadProjectVolume(p));
    test::expectErrorContaining([&] { bakeProject(set, bakeRequest(p)); }, "separate alpha needs joint-rgba");
    // The bakes below the pipeline refuse the setting rather than ignore it.
    BakeSettings s = smallProject().bake;
    test::expectErrorContaining([&] { bakePack(set, s); }, "separate alpha");
}

TEST(BakeProjectBasisCoding, TheProjectsCodingIsThePlannersAndReadsBack) {
    Project p = smallProject();
    setAlphaMode(p.bake, AlphaMode::Drop);
    p.rdBudget.bytes = 40000.0;
    const ImageSet set = renderViews(p, loadProjectVolume(p));
    for (bool transform : {false, true}) {
        p.rdBudget.transformBasis = transform;
        const BakedPack baked = bakeProject(set, bakeRequest(p));
        ASSERT_TRUE(baked.rd);
        EXPECT_EQ(baked.pack.transformedBasis, transform);
        EXPECT_LE(double(baked.bytes), p.rdBudget.bytes);
        // The planner's own pack for these options: the same bytes.
        RdOptions options = rdOptions(p.rdBudget);
        EXPECT_EQ(options.transformBasis, transform);
        const PackModel read = parsePack(baked.file);
        EXPECT_EQ(read.transformedBasis, transform);
        EXPECT_EQ(serializePack(read), baked.file);
    }
}

// Cells clipped at the right and bottom edges and bands of several rows of cells (a block's rows
// then start inside its band): the streamed fit is still mergeAlphaComponents' pack, bit for bit.
TEST(BakeProjectAlpha, ClippedCellsAndTallBandsGiveTheMergesPack) {
    Project p = smallProject();
    p.imageWidth = 42;
    p.imageHeight = 37;
    p.rdBudget.mode = RdBudgetMode::Off;
    p.bake.budget.mode = BudgetMode::FixedK;
    p.bake.budget.fixedK = 4;
    const Volume volume = loadProjectVolume(p);
    const ImageSet set = renderViews(p, volume);
    Project drop = p;
    setAlphaMode(drop.bake, AlphaMode::Drop);
    const PackModel rgb = bakeProject(set, bakeRequest(drop)).pack;
    const std::vector<std::byte> expected =
        serializePack(mergeAlphaComponents(rgb, set, 0.0, -1, AlphaRows::Regressed));
    for (int bandCellRows : {1, 3}) {
        StreamingBakeSettings stream;
        stream.bandCellRows = bandCellRows;
        EXPECT_EQ(serializePack(bakeProjectStreamed(p, volume, bakeRequest(p), stream).pack), expected)
            << bandCellRows << " rows of cells per band";
    }
    ImageSet owned = set;
    EXPECT_EQ(serializePack(bakeProject(std::move(owned), bakeRequest(p)).pack), expected);
}

// A per-block budget with separate alpha chooses k on RGB, as the RGB-only bake does; the studio's
// estimate (Analysis.cpp) truncates a generous RGB-only bake and fits alpha after: the same k in
// every cell and the same file size as the bake.
TEST(BakeProjectAlpha, PerBlockBudgetIsTheTruncatedRgbBakeFitted) {
    Project p = smallProject();
    p.rdBudget.mode = RdBudgetMode::Off;
    p.bake.budget.mode = BudgetMode::ExplainedVariance;
    p.bake.budget.explainedVariance = 0.99;
    p.bake.budget.maxK = 12;
    const ImageSet set = renderViews(p, loadProjectVolume(p));
    const PackModel baked = bakeProject(set, bakeRequest(p)).pack;
    Project generous = p;
    setAlphaMode(generous.bake, AlphaMode::Drop);
    generous.bake.budget.mode = BudgetMode::FixedK;
    generous.bake.budget.fixedK = 64;
    generous.bake.budget.maxK = 64;
    PackModel estimate = rebudget(bakeProject(set, bakeRequest(generous)).pack, p.bake.budget);
    fitSeparateAlpha(estimate, set);
    ASSERT_EQ(estimate.blocks.size(), baked.blocks.size());
    int components = 0;
    for (size_t b = 0; b < baked.blocks.size(); ++b) {
        EXPECT_EQ(estimate.blocks[b].k, baked.blocks[b].k) << "cell " << b;
        components += baked.blocks[b].k;
    }
    EXPECT_GT(components, 0);
    EXPECT_EQ(serializePack(estimate).size(), serializePack(baked).size());
}
