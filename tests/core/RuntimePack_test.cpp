#include "PackTestModels.h"
#include "TestSupport.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/RuntimePack.h"

#include <cmath>
#include <gtest/gtest.h>
#include <string>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

using eigenpack::test::expectErrorContaining;

namespace {} // namespace

TEST(RuntimePack, EveryBasisValueLandsInItsTile) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (StorageType storage : {StorageType::Float32, StorageType::Float16}) {
            const PackModel model = makeTestModel(mode, storage, 3, 4);
            const RuntimePack rt = buildRuntimePack(model, storage);
            ASSERT_EQ(rt.blocks.size(), model.blocks.size());
            size_t expectedBasis = 0;
            for (size_t b = 0; b < model.blocks.size(); ++b) {
                const BlockModel& block = model.blocks[b];
                const RuntimeBlock& rb = rt.blocks[b];
                const size_t n = size_t(block.valueCount());
                EXPECT_EQ(rb.valueCount(), int(n));
                EXPECT_EQ(rb.basisOffset, expectedBasis);
                EXPECT_EQ(rb.empty != 0, block.kind == BlockKind::Empty);
                EXPECT_EQ(rb.k, block.kind == BlockKind::Pca ? block.k : 0);
                EXPECT_EQ(rb.scoreOffset, model.scoreOffset[b]);
                const size_t tiles = (n + kTileWidth - 1) / kTileWidth;
                const size_t rows = rb.empty ? 0 : rb.k + 1u;
                EXPECT_EQ(rb.rows(), int(rows));
                expectedBasis += tiles * kTileWidth * rows;
                for (size_t i = 0; i < tiles * kTileWidth && !rb.empty; ++i) {
                    for (size_t r = 0; r < rows; ++r) {
                        const size_t at =
                            rb.basisOffset + ((i / kTileWidth) * rows + r) * kTileWidth + i % kTileWidth;
                        const float want = i >= n   ? 0.0f
                                           : r == 0 ? block.mean[i]
                                                    : block.basis[(r - 1) * n + i];
                        if (storage == StorageType::Float32)
                            EXPECT_EQ(rt.basis32[at], want);
                        else
                            EXPECT_EQ(rt.basis16[at], floatToHalf(want));
                    }
                }
            }
            EXPECT_EQ(rt.basisElements(), expectedBasis);
            EXPECT_TRUE(rt.coversImage);
            EXPECT_EQ(rt.scores, model.scores);
            EXPECT_EQ(rt.bytesPerFrame(),
                      rt.basisBytes() + rt.scoresPerView * 4 + rt.blocks.size() * sizeof(RuntimeBlock));
        }
}

TEST(RuntimePack, NoticesPixelsNoBlockCovers) {
    PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 3, 2);
    model.blocks.pop_back();
    model.scoreOffset.pop_back();
    EXPECT_FALSE(buildRuntimePack(model, StorageType::Float16).coversImage);
    PackModel twice = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 3, 2);
    twice.blocks.back() = twice.blocks[2]; // a pixel written twice, another never
    EXPECT_FALSE(buildRuntimePack(twice, StorageType::Float16).coversImage);
}

TEST(RuntimePack, RejectsInconsistentModels) {
    const PackModel good = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 3, 2);
    PackModel m = good;
    m.blocks[3].mean.pop_back();
    expectErrorContaining([&] { buildRuntimePack(m, StorageType::Float16); }, "block 3 has a mean");
    m = good;
    m.blocks[4].basis.resize(2);
    expectErrorContaining([&] { buildRuntimePack(m, StorageType::Float16); },
                          "block 4 has fewer basis values");
    m = good;
    m.blocks[2].x = 9;
    expectErrorContaining([&] { buildRuntimePack(m, StorageType::Float32); }, "block 2 leaves the image");
    m = good;
    m.scores.pop_back();
    expectErrorContaining([&] { buildRuntimePack(m, StorageType::Float32); }, "fewer scores");
    m = good;
    m.scoreOffset.back() = m.scoresPerView;
    expectErrorContaining([&] { buildRuntimePack(m, StorageType::Float32); }, "scores beyond scoresPerView");
    m = good;
    m.viewAzEl.clear();
    expectErrorContaining([&] { buildRuntimePack(m, StorageType::Float32); }, "no views");
}

TEST(RuntimePack, SyntheticModelsHaveOrthonormalBases) {
    const PackModel m = syntheticPackModel(37, 23, 10, 5, ChannelMode::JointRgba, 3);
    EXPECT_EQ(m.blocks.size(), 12u); // 4 x 3 cells, edge cells clipped
    EXPECT_EQ(m.scoresPerView, 60u);
    for (const BlockModel& b : m.blocks) {
        const int n = b.valueCount();
        ASSERT_EQ(b.k, 5);
        for (int i = 0; i < b.k; ++i)
            for (int j = 0; j < b.k; ++j) {
                double dot = 0;
                for (int v = 0; v < n; ++v)
                    dot += double(b.basis[size_t(i * n + v)]) * b.basis[size_t(j * n + v)];
                EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, 1e-5);
            }
    }
    EXPECT_NO_THROW(buildRuntimePack(m, StorageType::Float16));
}
