// PlayerPack keeps the scores coded and caches the last decoded views for blending: whatever the
// order of directions (evicting and re-decoding views), a blend equals the weighted sum of freshly
// decoded views, and a decoded view equals what the full reader decodes.
#include "GoldenPacks.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/PlayerPack.h"

#include <gtest/gtest.h>
#include <random>

using namespace eigenpack;
using namespace eigenpack::test;

namespace {

TEST(PlayerPack, DecodedViewsEqualTheReadersScores) {
    // spatial-v3.epk: transform-coded basis rows (basisStorage 6, BasisTransform_test writes it)
    for (const char* file : {"golden-v1.epk", "golden-v2.epk", "golden-v3.epk", "spatial-v3.epk"}) {
        SCOPED_TRACE(file);
        const std::vector<std::byte> bytes = readBytes(goldenDataDir() / file);
        const PackModel model = parsePack(bytes, file);
        const PlayerPack pack = PlayerPack::fromBytes(bytes, file);
        EXPECT_EQ(pack.scoresCoded(), model.scoreStep > 0);
        EXPECT_TRUE(pack.runtime().scores.empty()) << "the player keeps no float scores of all views";
        std::vector<float> s(pack.scoresPerView());
        for (int v = 0; v < pack.viewCount(); ++v) {
            pack.decodeScores(v, s);
            for (uint32_t j = 0; j < pack.scoresPerView(); ++j)
                ASSERT_EQ(s[j], model.scores[size_t(v) * model.scoresPerView + j]) << "view " << v;
        }
    }
}

TEST(PlayerPack, CachedBlendsEqualFreshOnes) {
    const std::vector<std::byte> bytes = readBytes(goldenDataDir() / "golden-v3.epk");
    const PlayerPack pack = PlayerPack::fromBytes(bytes, "golden-v3.epk");
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> az(-30.0f, 400.0f), el(-90.0f, 90.0f);
    std::vector<float> blended(pack.scoresPerView()), fresh(pack.scoresPerView()), one(pack.scoresPerView());
    for (int i = 0; i < 200; ++i) {
        for (BlendMode mode : {BlendMode::Bilinear, BlendMode::Nearest}) {
            const SurroundingViews around = pack.surrounding(az(rng), el(rng), mode);
            ASSERT_GE(around.count, 1);
            float weights = 0;
            for (int k = 0; k < around.count; ++k)
                weights += around.weight[size_t(k)];
            EXPECT_NEAR(weights, 1.0f, 1e-5f);
            pack.blendScores(around, blended);
            std::fill(fresh.begin(), fresh.end(), 0.0f);
            for (int k = 0; k < around.count; ++k) {
                pack.decodeScores(around.index[size_t(k)], one);
                for (size_t j = 0; j < fresh.size(); ++j)
                    fresh[j] += around.weight[size_t(k)] * one[j];
            }
            ASSERT_EQ(blended, fresh) << "direction " << i;
        }
    }
}

TEST(PlayerPack, ReleasingTheBasisKeepsDecoding) {
    const std::vector<std::byte> bytes = readBytes(goldenDataDir() / "golden-v2.epk");
    PlayerPack pack = PlayerPack::fromBytes(bytes, "golden-v2.epk");
    const size_t before = pack.cpuBytes(), basis = pack.runtime().basisBytes();
    ASSERT_GT(basis, 0u);
    pack.releaseBasis();
    EXPECT_TRUE(pack.basisReleased());
    EXPECT_EQ(before - pack.cpuBytes(), basis);
    EXPECT_EQ(pack.runtime().basis16.capacity() + pack.runtime().basis32.capacity(), 0u);
    std::vector<float> s(pack.scoresPerView());
    pack.decodeScores(pack.viewCount() - 1, s);
}

} // namespace

// predictSnorm8Cost (the player's choice between SNORM8 and fp16 textures): a transform-coded
// row's basisScale is its coefficients' step, not a grid its decoded values lie on, so its rows are
// costed as float rows, never as exact int8 levels.
TEST(PlayerPack, TransformCodedRowsAreCostedAsFloatRowsForSnorm8) {
    const PackModel m = readPack(goldenDataDir() / "spatial-v3.epk");
    ASSERT_TRUE(m.quantizedBasis && m.transformedBasis);
    PackModel asFloat = m;
    asFloat.quantizedBasis = false;
    const Snorm8Cost c = predictSnorm8Cost(m);
    EXPECT_GT(c.addedError, 0.0);
    EXPECT_EQ(c.addedError, predictSnorm8Cost(asFloat).addedError);
}
