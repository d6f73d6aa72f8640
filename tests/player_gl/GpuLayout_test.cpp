// GpuLayout: the texture plan reconstructs exactly what the float reference does when read the
// way the shader reads it (a CPU emulation of player/shaders/reconstruct.glsl's addressing), and
// its byte counts are the textures' sizes.
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <gtest/gtest.h>

namespace eigenpack {
namespace {

// What the fragment shader computes for pixel (x, y), channel c.
float emulateShader(const GpuLayout& g, const std::vector<float>& coef, int x, int y, int c) {
    const int cx = x / g.cellSize, cy = y / g.cellSize;
    const int slot = cx * g.blocksPerCell + (g.blocksPerCell == 4 ? c : 0);
    const uint32_t b = g.cellBlocks[size_t(cy) * size_t(g.cellMap.width) + size_t(slot)];
    if (b == kGpuNoBlock) return 0.0f;
    const uint32_t* t = &g.blockTexels[size_t(b) * 4];
    const int width = std::min(g.cellSize, g.imageWidth - cx * g.cellSize);
    const uint32_t p = uint32_t((y - cy * g.cellSize) * width + (x - cx * g.cellSize));
    const uint32_t tileTexels = uint32_t(16 / g.texelChannels);
    float sum = 0.0f;
    for (uint32_t r = 0; r < t[2]; ++r) {
        const size_t linear = t[0] + ((p / tileTexels) * t[2] + r) * tileTexels + p % tileTexels;
        const size_t value = linear * size_t(g.texelChannels) + (g.texelChannels == 4 ? size_t(c) : 0);
        const float v = g.format == GpuBasisFormat::Float16 ? halfToFloat(g.basisHalf[value])
                                                            : float(g.basisSnorm[value]) / 127.0f;
        sum += coef[t[1] + r] * v;
    }
    return sum;
}

void expectMatchesReference(ChannelMode mode, GpuBasisFormat format, int maxSide, float tolerance) {
    PackModel model = syntheticPackModel(37, 29, 8, 5, mode, 6, 7);
    const std::vector<std::byte> bytes = serializePack(model);
    const PlayerPack pack = PlayerPack::fromBytes(bytes, "synthetic");
    const GpuLayout g = buildGpuLayout(pack.runtime(), format, maxSide);
    ASSERT_LE(g.basis.width, std::max(64, maxSide));
    ASSERT_LE(g.basis.height, std::max(64, maxSide));
    EXPECT_EQ(g.basisBytes(),
              g.basis.texels() * size_t(g.texelChannels) * (format == GpuBasisFormat::Float16 ? 2 : 1));
    EXPECT_GE(g.basis.texels(), g.basisTexelsUsed);
    // Dense: under one texture row of padding per layer.
    EXPECT_LT(g.basis.texels() - g.basisTexelsUsed, size_t(g.basis.width) * size_t(g.basis.layers));
    EXPECT_EQ(planGpuLayout(pack.runtime(), format, maxSide).gpuBytes(), g.gpuBytes());

    std::vector<float> scores(pack.scoresPerView());
    pack.decodeScores(3, scores);
    const std::vector<float> coef = g.coefficientsFor(scores);
    const ImageRGBA ref = reconstructView(model, 3);
    float worst = 0.0f;
    for (int y = 0; y < model.imageHeight; ++y)
        for (int x = 0; x < model.imageWidth; ++x)
            for (int c = 0; c < 4; ++c)
                worst = std::max(worst, std::abs(emulateShader(g, coef, x, y, c) - ref.pixel(x, y)[c]));
    EXPECT_LE(worst, tolerance);
}

TEST(GpuLayout, JointFp16MatchesReference) {
    expectMatchesReference(ChannelMode::JointRgba, GpuBasisFormat::Float16, 4096, 2e-3f);
}
TEST(GpuLayout, PerChannelFp16MatchesReference) {
    expectMatchesReference(ChannelMode::PerChannel, GpuBasisFormat::Float16, 4096, 2e-3f);
}
// A 64-texel side forces several layers: the addressing wraps rows and layers.
TEST(GpuLayout, SmallTexturesUseLayers) {
    expectMatchesReference(ChannelMode::JointRgba, GpuBasisFormat::Float16, 64, 2e-3f);
}
TEST(GpuLayout, JointSnorm8IsClose) {
    expectMatchesReference(ChannelMode::JointRgba, GpuBasisFormat::Snorm8, 4096, 4e-2f);
}
TEST(GpuLayout, PerChannelSnorm8IsClose) {
    expectMatchesReference(ChannelMode::PerChannel, GpuBasisFormat::Snorm8, 64, 4e-2f);
}

TEST(GpuLayout, Snorm8HalvesTheBasis) {
    PackModel model = syntheticPackModel(40, 40, 10, 4, ChannelMode::JointRgba, 4, 3);
    const PlayerPack pack = PlayerPack::fromBytes(serializePack(model), "synthetic");
    const GpuLayout h = planGpuLayout(pack.runtime(), GpuBasisFormat::Float16);
    const GpuLayout s = planGpuLayout(pack.runtime(), GpuBasisFormat::Snorm8);
    EXPECT_EQ(h.basisBytes(), 2 * s.basisBytes());
    EXPECT_TRUE(h.basisHalf.empty());
    EXPECT_EQ(h.rowCount, pack.scoresPerView() + 16u); // k rows + one mean row per block
}

// Regression (fuzz_pack_reconstruct): a basis value beyond half range becomes Inf in the fp16
// runtime basis, its row's SNORM8 scale Inf, and Inf * (127 / Inf) NaN; the int8 conversion of
// NaN is undefined (UBSan: "-nan is outside the range of representable values of type 'signed
// char'"). Such rows now give 0 and every texel stays within [-127, 127].
TEST(GpuLayout, Snorm8OfABasisBeyondHalfRangeIsDefined) {
    PackModel model = syntheticPackModel(24, 16, 8, 3, ChannelMode::JointRgba, 4, 5);
    model.storage = StorageType::Float32; // the file holds 1e6; the fp16 runtime basis makes it Inf
    for (BlockModel& b : model.blocks)
        if (b.kind == BlockKind::Pca && b.k > 0) {
            b.basis[0] = 1.0e6f; // finite in fp32, Inf in fp16
            break;
        }
    const PlayerPack pack = PlayerPack::fromBytes(serializePack(model), "synthetic");
    const GpuLayout g = buildGpuLayout(pack.runtime(), GpuBasisFormat::Snorm8);
    for (int8_t v : g.basisSnorm)
        EXPECT_GE(v, -127);
    EXPECT_FALSE(g.basisSnorm.empty());
}

TEST(GpuLayout, FormatNames) {
    GpuBasisFormat f{};
    EXPECT_TRUE(parseGpuBasisFormat("snorm8", f));
    EXPECT_EQ(f, GpuBasisFormat::Snorm8);
    EXPECT_EQ(gpuBasisFormatName(GpuBasisFormat::Float16), "fp16");
    EXPECT_FALSE(parseGpuBasisFormat("bc7", f));
}

} // namespace
} // namespace eigenpack
