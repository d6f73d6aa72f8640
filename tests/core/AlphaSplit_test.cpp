#include "BakeTestSupport.h"
#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/player/RuntimePack.h"

#include <gtest/gtest.h>

namespace eigenpack {
namespace {

BakeSettings fullSettings() {
    BakeSettings s;
    s.cellSize = 5;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = 200; // every component (the rank of a 5 x 5 RGBA block is at most 100)
    s.budget.maxK = 200;
    s.threads = 2;
    return s;
}

// Largest |difference| over every value of every view between the pack and the views (the
// nearly transparent column is Empty: it reconstructs to 0 and differs by below 1e-3).
double largestError(const PackModel& pack, const ImageSet& set, bool alphaOnly) {
    double worst = 0;
    ImageRGBA out;
    for (int v = 0; v < set.size(); ++v) {
        reconstructView(pack, v, out);
        for (size_t i = alphaOnly ? 3 : 0; i < out.rgba.size(); i += alphaOnly ? 4 : 1)
            worst = std::max(worst, double(std::abs(out.rgba[i] - set.images[size_t(v)].rgba[i])));
    }
    return worst;
}

TEST(AlphaSplit, EveryComponentKeptReconstructsTheViews) {
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings drop = fullSettings();
    drop.dropAlpha = true;
    const PackModel rgb = bakePack(set, drop);
    for (AlphaRows rows : {AlphaRows::Regressed, AlphaRows::Zero}) {
        const PackModel pack = bakePackAlphaSeparate(set, fullSettings(), 0.5, rows);
        EXPECT_LT(largestError(pack, set, false), 2e-3);
        const AlphaMetrics m = measureAlpha(pack, set);
        EXPECT_LT(m.maxError, 1e-3);
        EXPECT_EQ(m.coverageAgreement, 1.0);
        // Without alpha, the alpha error is the views' alpha itself (> 0.3 inside the set).
        EXPECT_GT(measureAlpha(rgb, set).maxError, 0.3);
    }
}

// Growth (rdPlanGrowing) of a separate-alpha pack: regrown blocks are the RGB-only bake's with the
// larger k and alpha is fitted again, so the grown pack is bit for bit the merge of an RGB-only bake
// with that k.
TEST(AlphaSplit, RegrowEqualsTheMergeOfTheLargerRgbBake) {
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings s = fullSettings();
    s.budget.fixedK = s.budget.maxK = 2;
    BakeSettings drop = s;
    drop.dropAlpha = true;
    PackModel rgb = bakePack(set, drop);
    // Weight 0: no alpha components (-1), as the budgeted bakes merge.
    PackModel full = mergeAlphaComponents(rgb, set, 0.0, -1, AlphaRows::Regressed, 2);
    for (size_t b = 0; b < rgb.blocks.size(); ++b)
        EXPECT_EQ(full.blocks[b].k, rgb.blocks[b].k);
    std::vector<int> blocks, k;
    for (size_t b = 0; b < rgb.blocks.size(); ++b)
        if (rgb.blocks[b].kind == BlockKind::Pca) {
            blocks.push_back(int(b));
            k.push_back(5);
        }
    ASSERT_FALSE(blocks.empty());
    const PackModel before = full;
    alphaSeparateRegrow(set, s, rgb)(full, blocks, k);
    BakeSettings drop5 = drop;
    drop5.budget.fixedK = drop5.budget.maxK = 5;
    const PackModel expected =
        mergeAlphaComponents(bakePack(set, drop5), set, 0.0, -1, AlphaRows::Regressed, 2);
    test::expectIdentical(full, expected);
    int grownComponents = 0;
    for (size_t b = 0; b < full.blocks.size(); ++b)
        grownComponents += full.blocks[b].k - before.blocks[b].k;
    EXPECT_GT(grownComponents, 0);
}

TEST(AlphaSplit, RgbIsTheRgbOnlyBakesAndZeroRowsAreDisjoint) {
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings s = fullSettings();
    s.budget.fixedK = s.budget.maxK = 3; // truncated RGB and alpha parts
    BakeSettings drop = s;
    drop.dropAlpha = true;
    const PackModel rgb = bakePack(set, drop);
    const PackModel pack = bakePackAlphaSeparate(set, s, 2.0, AlphaRows::Zero);
    ASSERT_EQ(pack.blocks.size(), rgb.blocks.size());
    int alphaRows = 0;
    for (size_t b = 0; b < pack.blocks.size(); ++b) {
        const BlockModel &m = pack.blocks[b], &r = rgb.blocks[b];
        EXPECT_EQ(m.kind == BlockKind::Empty, r.kind == BlockKind::Empty) << b;
        if (m.kind == BlockKind::Empty) continue;
        const int n = m.valueCount();
        for (int i = 0; i < n; ++i) {
            if (i % 4 != 3) {
                EXPECT_EQ(m.mean[size_t(i)], r.mean[size_t(i)]) << b;
            }
        }
        // Every row is RGB only or alpha only, unit length; weighted eigenvalues descend.
        double previous = INFINITY;
        int rgbRows = 0;
        for (int j = 0; j < m.k; ++j) {
            double rgbSq = 0, alphaSq = 0;
            for (int i = 0; i < n; ++i) {
                const double x = m.basis[size_t(j) * size_t(n) + size_t(i)];
                (i % 4 == 3 ? alphaSq : rgbSq) += x * x;
            }
            EXPECT_TRUE(rgbSq == 0 || alphaSq == 0) << b << " " << j;
            EXPECT_NEAR(rgbSq + alphaSq, 1.0, 1e-4);
            const double w = (alphaSq > 0 ? 2.0 : 1.0) * m.eigenvalues[size_t(j)];
            EXPECT_LE(w, previous * (1 + 1e-12));
            previous = w;
            if (alphaSq > 0) {
                ++alphaRows;
                continue;
            }
            // RGB rows in the RGB bake's order, with its scores.
            for (int i = 0; i < n; ++i)
                EXPECT_EQ(m.basis[size_t(j) * size_t(n) + size_t(i)],
                          r.basis[size_t(rgbRows) * size_t(n) + size_t(i)]);
            for (int v = 0; v < pack.viewCount(); ++v)
                EXPECT_EQ(pack.scores[size_t(v) * pack.scoresPerView + pack.scoreOffset[b] + size_t(j)],
                          rgb.scores[size_t(v) * rgb.scoresPerView + rgb.scoreOffset[b] + size_t(rgbRows)]);
            ++rgbRows;
        }
        EXPECT_EQ(rgbRows, r.kind == BlockKind::Pca ? r.k : 0) << b;
    }
    EXPECT_GT(alphaRows, 0);
}

TEST(AlphaSplit, RegressedRowsExplainAlphaTheirEigenvaluesPrice) {
    // A row's alpha share times its eigenvalue is the alpha scatter the component explains: the
    // block's squared alpha error with only the RGB components kept is its alpha scatter less it.
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings s = fullSettings();
    s.budget.fixedK = s.budget.maxK = 2; // (all RGB components explain the synthetic alpha fully)
    PackModel pack = bakePackAlphaSeparate(set, s, 0.0, AlphaRows::Regressed); // weight 0: RGB rows first
    // Keep the leading RGB rows only (alpha rows, weight 0, sort last; a row is alpha only when it
    // has no RGB value).
    std::vector<int> k(pack.blocks.size(), 0);
    for (size_t b = 0; b < pack.blocks.size(); ++b) {
        const BlockModel& m = pack.blocks[b];
        const int n = m.valueCount();
        for (int j = 0; j < m.k; ++j) {
            double rgbSq = 0;
            for (int i = 0; i < n; ++i)
                if (i % 4 != 3)
                    rgbSq += double(m.basis[size_t(j) * size_t(n) + size_t(i)]) *
                             double(m.basis[size_t(j) * size_t(n) + size_t(i)]);
            if (rgbSq == 0) break;
            k[b] = j + 1;
        }
    }
    const PackModel rgbOnly = truncatePack(pack, k);
    double predicted = 0, measured = 0;
    ImageRGBA out;
    for (size_t b = 0; b < pack.blocks.size(); ++b) {
        const BlockModel& m = pack.blocks[b];
        if (m.kind == BlockKind::Empty) continue;
        // Alpha scatter about the block's alpha mean, over the views.
        double scatter = 0;
        const int px = m.width * m.height;
        std::vector<double> mu(size_t(px), 0.0);
        for (const ImageRGBA& img : set.images)
            for (int p = 0; p < px; ++p)
                mu[size_t(p)] += img.pixel(m.x + p % m.width, m.y + p / m.width)[3] / double(set.size());
        for (const ImageRGBA& img : set.images)
            for (int p = 0; p < px; ++p) {
                const double d = img.pixel(m.x + p % m.width, m.y + p / m.width)[3] - mu[size_t(p)];
                scatter += d * d;
            }
        predicted += scatter;
        for (int j = 0; j < k[b]; ++j) {
            double alphaSq = 0;
            for (int p = 0; p < px; ++p)
                alphaSq += double(m.basis[size_t(j) * size_t(m.valueCount()) + size_t(p) * 4 + 3]) *
                           double(m.basis[size_t(j) * size_t(m.valueCount()) + size_t(p) * 4 + 3]);
            predicted -= m.eigenvalues[size_t(j)] * alphaSq;
        }
    }
    for (int v = 0; v < set.size(); ++v) {
        reconstructView(rgbOnly, v, out);
        for (const BlockModel& m : rgbOnly.blocks) {
            if (m.kind == BlockKind::Empty) continue;
            for (int y = 0; y < m.height; ++y)
                for (int x = 0; x < m.width; ++x) {
                    const double d = double(out.pixel(m.x + x, m.y + y)[3]) -
                                     double(set.images[size_t(v)].pixel(m.x + x, m.y + y)[3]);
                    measured += d * d;
                }
        }
    }
    EXPECT_GT(predicted, 1e-3);
    EXPECT_NEAR(measured, predicted, 1e-4 * predicted + 1e-6);
}

TEST(AlphaSplit, WeightOneIsTheJointBakeAndTheViewsAreRestored) {
    ImageSet set = test::syntheticBakeSet();
    const ImageSet copy = set;
    BakeSettings s = fullSettings();
    s.budget.fixedK = s.budget.maxK = 4;
    test::expectIdentical(bakePackAlphaWeighted(set, s, 1.0), bakePack(set, s));
    const PackModel weighted = bakePackAlphaWeighted(set, fullSettings(), 0.2);
    for (int v = 0; v < set.size(); ++v)
        EXPECT_TRUE(test::sameBits(set.images[size_t(v)].rgba, copy.images[size_t(v)].rgba)) << v;
    EXPECT_LT(largestError(weighted, set, false), 2e-3);
    EXPECT_THROW(bakePackAlphaWeighted(set, s, 0.0), Error);
}

TEST(AlphaSplit, PlannedPackReadsBackAsTheModel) {
    // Rows that are not unit vectors (regressed alpha) go through the planner, the writer and the
    // reader as any joint RGBA pack: the file reconstructs what the planner's model does.
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings s = fullSettings();
    s.budget.fixedK = s.budget.maxK = 8;
    const PackModel full = bakePackAlphaSeparate(set, s, 1.0);
    RdOptions o;
    o.target = RdTargetKind::Bytes;
    o.bytes =
        double(serializePack(truncatePack(full, std::vector<int>(full.blocks.size(), 0))).size()) + 3000;
    o.alphaWeight = 1.0;
    const RdResult r = rateDistortionPack(full, o);
    const PackModel read = parsePack(r.file);
    // The runtime layout (fp32 basis) and the SIMD backend: the reference's values.
    const RuntimePack runtime = buildRuntimePack(read, StorageType::Float32);
    CpuSimdReconstructor simd(runtime, 1);
    ImageRGBA a, b, c;
    int alphaValues = 0;
    for (int v = 0; v < set.size(); v += 7) {
        reconstructView(r.pack, v, a);
        reconstructView(read, v, b);
        simd.reconstruct(v, c);
        ASSERT_EQ(a.rgba.size(), b.rgba.size());
        ASSERT_EQ(a.rgba.size(), c.rgba.size());
        for (size_t i = 0; i < a.rgba.size(); ++i) {
            ASSERT_NEAR(a.rgba[i], b.rgba[i], 2e-3) << v << " " << i;
            ASSERT_NEAR(b.rgba[i], c.rgba[i], 1e-5) << v << " " << i;
            alphaValues += i % 4 == 3 && c.rgba[i] > 0.3f;
        }
    }
    EXPECT_GT(alphaValues, 0); // alpha is reconstructed, not dropped
}

// Separate alpha at weight 0 codes its rows' alpha values coarser (basisAlphaFactor,
// basisStorage 7): a plan's RGB is bit for bit the same as with fine alpha rows, BASE is smaller,
// the planner prices the coarse rows (its estimate within 3 % of the file), and alpha moves by
// no more than the coarser rounding allows.
TEST(AlphaSplit, CoarseAlphaRowsChangeOnlyAlphaAndCostLess) {
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings s = fullSettings();
    s.budget.fixedK = s.budget.maxK = 12;
    const PackModel coarseFull = bakePackAlphaSeparate(set, s, 0.0);
    ASSERT_EQ(coarseFull.basisAlphaFactor, alphaSeparateRowFactor());
    ASSERT_GT(coarseFull.basisAlphaFactor, 1u);
    EXPECT_EQ(bakePackAlphaSeparate(set, s, 0.5).basisAlphaFactor, 1u); // alpha in the objective
    PackModel fineFull = coarseFull;
    fineFull.basisAlphaFactor = 1;
    const RdPlanner coarsePlanner(coarseFull), finePlanner(fineFull);
    RdOptions o;
    o.target = RdTargetKind::Psnr;
    o.psnrDb = 45;
    o.transformBasis = false;
    const RdPlan plan = finePlanner.plan(o);
    ASSERT_TRUE(plan.quantizedBasis);
    const PackModel fine = finePlanner.planModel(plan);
    const PackModel coarse = coarsePlanner.planModel(plan); // the same k and step, alpha coarser
    const std::vector<std::byte> fineFile = serializePack(fine), coarseFile = serializePack(coarse);
    EXPECT_EQ(readPackLayout(coarseFile, "c").header.basisStorage, kBasisStorageAlphaCoarse);
    EXPECT_LT(readPackLayout(coarseFile, "c").find(kSectionBasis)->size,
              readPackLayout(fineFile, "f").find(kSectionBasis)->size);
    const PackModel read = parsePack(coarseFile);
    ImageRGBA f, c;
    double worstAlpha = 0;
    for (int v = 0; v < set.size(); ++v) {
        reconstructView(fine, v, f);
        reconstructView(read, v, c);
        ASSERT_EQ(f.rgba.size(), c.rgba.size());
        for (size_t p = 0; p < f.rgba.size() / 4; ++p) {
            for (size_t ch = 0; ch < 3; ++ch)
                ASSERT_EQ(c.rgba[p * 4 + ch], f.rgba[p * 4 + ch]) << v << " " << p;
            worstAlpha = std::max(worstAlpha, double(std::abs(c.rgba[p * 4 + 3] - f.rgba[p * 4 + 3])));
        }
    }
    // A pixel's alpha moves by at most sum_j |score_j| (F / 2 + 1/2) scale_j (each stored level
    // rounded at F x scale, against the fine level's half step).
    double bound = 0;
    const double half = 0.5 * (double(coarse.basisAlphaFactor) + 1.0);
    for (int v = 0; v < set.size(); ++v)
        for (size_t b = 0; b < coarse.blocks.size(); ++b) {
            double sum = 0;
            for (int j = 0; j < coarse.blocks[b].k; ++j)
                sum += std::abs(double(coarse.scores[size_t(v) * coarse.scoresPerView +
                                                     coarse.scoreOffset[b] + size_t(j)])) *
                       half * double(coarse.blocks[b].basisScale[size_t(j)]);
            bound = std::max(bound, sum);
        }
    EXPECT_GT(worstAlpha, 0.0);
    EXPECT_LE(worstAlpha, bound * 1.001 + 1e-6);
    // The planner prices the coarse rows: its plans' estimates stay within 3 % of the files.
    for (double psnr : {35.0, 45.0}) {
        o.psnrDb = psnr;
        const RdPlan p = coarsePlanner.plan(o);
        const double coded = double(serializePack(coarsePlanner.planModel(p)).size());
        EXPECT_LE(std::abs(p.predicted.bytes - coded) / coded, 0.03) << psnr;
        EXPECT_LE(p.predicted.bytes, finePlanner.plan(o).predicted.bytes) << psnr;
    }
}

TEST(AlphaSplit, RefusesPerChannelAndMismatchedViews) {
    const ImageSet set = test::syntheticBakeSet();
    BakeSettings s = fullSettings();
    s.channelMode = ChannelMode::PerChannel;
    EXPECT_THROW(bakePackAlphaSeparate(set, s, 1.0), Error);
    BakeSettings drop = fullSettings();
    drop.dropAlpha = true;
    EXPECT_THROW(bakePackAlphaSeparate(set, drop, 1.0), Error);
    const PackModel rgb = bakePack(set, drop);
    EXPECT_THROW(mergeAlphaComponents(rgb, test::syntheticBakeSet(6, 3), 1.0), Error);
    EXPECT_THROW(mergeAlphaComponents(rgb, set, -1.0), Error);
}

} // namespace
} // namespace eigenpack
