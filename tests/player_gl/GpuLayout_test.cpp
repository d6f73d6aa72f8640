// GpuLayout: the texture plan reconstructs exactly what the float reference does when read the
// way the shader reads it (a CPU emulation of player/shaders/reconstruct.glsl's addressing), and
// its byte counts are the textures' sizes.
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Quantize.h"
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
    if (isNibbleFormat(g.format)) {
        // The block's constant, then (factor, field) pairs over its texel rows of 16-bit words.
        const uint32_t texRows = t[2] & 0xffffu, pairs = t[2] >> 16;
        sum = coef[4 * t[1]];
        for (uint32_t i = 1; i <= pairs; ++i)
            for (int half = 0; half < 2; ++half) {
                const float factor = coef[4 * (t[1] + i) + 2 * size_t(half)];
                const auto m = uint32_t(coef[4 * (t[1] + i) + 2 * size_t(half) + 1]);
                const size_t linear =
                    t[0] + ((p / tileTexels) * texRows + (m >> 10)) * tileTexels + p % tileTexels;
                const uint16_t word =
                    g.basisWords[linear * size_t(g.texelChannels) + (g.texelChannels == 4 ? size_t(c) : 0)];
                sum += factor * float((word >> (m & 31u)) & ((1u << ((m >> 5) & 31u)) - 1u));
            }
        return sum;
    }
    for (uint32_t r = 0; r < t[2]; ++r) {
        const size_t linear = t[0] + ((p / tileTexels) * t[2] + r) * tileTexels + p % tileTexels;
        const size_t value = linear * size_t(g.texelChannels) + (g.texelChannels == 4 ? size_t(c) : 0);
        const float v = g.format == GpuBasisFormat::Float16 ? halfToFloat(g.basisHalf[value])
                                                            : float(g.basisSnorm[value]) / 127.0f;
        sum += coef[t[1] + r] * v;
    }
    return sum;
}

// The worst |emulated shader - float reference| over view 3's pixel channels. basisLevels > 0:
// the basis quantised to integer levels within +-basisLevels first (as rate-distortion packs are).
float worstError(ChannelMode mode, GpuBasisFormat format, int maxSide, int basisLevels = 0) {
    PackModel model = syntheticPackModel(37, 29, 8, 5, mode, 6, 7);
    if (basisLevels > 0) quantizeBasis(model, 0.0f, basisLevels);
    const std::vector<std::byte> bytes = serializePack(model);
    const PlayerPack pack = PlayerPack::fromBytes(bytes, "synthetic");
    const GpuLayout g = buildGpuLayout(pack.runtime(), format, maxSide);
    EXPECT_LE(g.basis.width, std::max(64, maxSide));
    EXPECT_LE(g.basis.height, std::max(64, maxSide));
    EXPECT_EQ(g.basisBytes(),
              g.basis.texels() * size_t(g.texelChannels) * (format == GpuBasisFormat::Snorm8 ? 1 : 2));
    EXPECT_EQ(g.coefficientBytes(), g.coefficients.texels() * 4 * size_t(g.coefficientChannels));
    EXPECT_GE(g.coefficients.texels(), g.coefficientTexels);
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
    return worst;
}

void expectMatchesReference(ChannelMode mode, GpuBasisFormat format, int maxSide, float tolerance) {
    EXPECT_LE(worstError(mode, format, maxSide), tolerance);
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

TEST(GpuLayout, JointNibble4IsClose) {
    expectMatchesReference(ChannelMode::JointRgba, GpuBasisFormat::Nibble4, 4096, 4e-2f);
}
TEST(GpuLayout, PerChannelNibble4IsClose) {
    expectMatchesReference(ChannelMode::PerChannel, GpuBasisFormat::Nibble4, 64, 4e-2f);
}
// Rows of integer levels (the rate-distortion packs' coded rows) are stored exactly: the error is
// the fp16 runtime basis' and the means' 8-bit levels, never more than Snorm8's.
TEST(GpuLayout, Nibble4KeepsIntegerLevelsExactly) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (int levels : {3, 7, 40, 127}) {
            const float nibble = worstError(mode, GpuBasisFormat::Nibble4, 4096, levels);
            const float snorm = worstError(mode, GpuBasisFormat::Snorm8, 4096, levels);
            EXPECT_LE(nibble, snorm * 1.02f + 1e-4f) << levels << " levels";
            EXPECT_LE(nibble, 2e-2f) << levels << " levels";
        }
}
// Nibble4Wide: the rows that are not integer levels within +-127 (the means here) at 16 bits:
// as exact as fp16 textures, its integer rows exact.
TEST(GpuLayout, Nibble4WideIsAsExactAsFp16) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (int levels : {7, 127, 2047}) {
            const float wide = worstError(mode, GpuBasisFormat::Nibble4Wide, 4096, levels);
            const float half = worstError(mode, GpuBasisFormat::Float16, 4096, levels);
            EXPECT_LE(wide, half * 1.5f + 2e-4f) << levels << " levels";
            EXPECT_LT(wide, worstError(mode, GpuBasisFormat::Nibble4, 4096, levels)) << levels << " levels";
            // Small textures: several layers, several coefficient texture rows.
            EXPECT_LE(worstError(mode, GpuBasisFormat::Nibble4Wide, 64, levels), half * 1.5f + 2e-4f);
        }
}

// Rows take the bits their levels need: with levels within +-7 (4 bits) four rows share a 16-bit
// word, the basis about half of Snorm8's bytes; within +-1 (2 bits) eight rows.
TEST(GpuLayout, Nibble4PacksRowsByTheirWidth) {
    PackModel model = syntheticPackModel(40, 40, 10, 8, ChannelMode::JointRgba, 4, 3);
    quantizeBasis(model, 0.0f, 7);
    const PlayerPack pack = PlayerPack::fromBytes(serializePack(model), "synthetic");
    const GpuLayout s = planGpuLayout(pack.runtime(), GpuBasisFormat::Snorm8);
    const GpuLayout n = planGpuLayout(pack.runtime(), GpuBasisFormat::Nibble4);
    // Per block: k = 8 rows of at most 4 bits and the mean row (8 bits): at most 40 bits, three
    // words; one (factor, field) pair a row, at most 5 coefficient texels and the constant.
    for (size_t b = 0; b < 16; ++b) {
        EXPECT_LE(n.blockTexels[b * 4 + 2] & 0xffffu, 3u) << b;
        EXPECT_LE(n.blockTexels[b * 4 + 2] >> 16, 5u) << b;
    }
    EXPECT_LE(n.coefficientTexels, 1u + 16u * 6u);
    auto used = [](const GpuLayout& l) { return l.basisTexelsUsed * l.bytesPerBasisTexel(); };
    EXPECT_LE(used(n) * 9, used(s) * 6); // 3 words of 2 bytes against 9 bytes
    EXPECT_EQ(n.coefficientFloats(), 4 * n.coefficientTexels);
    EXPECT_EQ(buildGpuLayout(pack.runtime(), GpuBasisFormat::Nibble4).gpuBytes(), n.gpuBytes());
    // Nibble4Wide: the mean row takes a whole word.
    const GpuLayout w = planGpuLayout(pack.runtime(), GpuBasisFormat::Nibble4Wide);
    for (size_t b = 0; b < 16; ++b)
        EXPECT_LE(w.blockTexels[b * 4 + 2] & 0xffffu, 3u) << b;
    EXPECT_EQ(buildGpuLayout(pack.runtime(), GpuBasisFormat::Nibble4Wide).gpuBytes(), w.gpuBytes());

    PackModel ternary = syntheticPackModel(40, 40, 10, 8, ChannelMode::JointRgba, 4, 3);
    quantizeBasis(ternary, 0.0f, 1);
    const PlayerPack tp = PlayerPack::fromBytes(serializePack(ternary), "synthetic");
    const GpuLayout t = planGpuLayout(tp.runtime(), GpuBasisFormat::Nibble4);
    // k = 8 rows of levels within -1..1 (at most 2 bits) and the mean row: two words at most.
    for (size_t b = 0; b < 16; ++b)
        EXPECT_LE(t.blockTexels[b * 4 + 2] & 0xffffu, 2u) << b;
    EXPECT_LE(used(t) * 9, used(s) * 4);
}

// Rows of mixed widths (levels within +-1, +-7, +-31 and 8-bit) in one block reconstruct as the
// float reference does, whatever bytes they share.
TEST(GpuLayout, Nibble4MixedWidthsAreExact) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        PackModel model = syntheticPackModel(37, 29, 8, 7, mode, 6, 7);
        // Component j of every block quantised to its own level count: 1, 7, 31, 127, 1, 3, 2.
        const int levels[] = {1, 7, 31, 127, 1, 3, 2};
        for (BlockModel& block : model.blocks) {
            const size_t values = size_t(block.valueCount());
            for (int j = 0; j < block.k && j < 7; ++j) {
                float peak = 0;
                for (size_t i = 0; i < values; ++i)
                    peak = std::max(peak, std::abs(block.basis[size_t(j) * values + i]));
                if (peak == 0) continue;
                const float step = peak / float(levels[j]);
                for (size_t i = 0; i < values; ++i) {
                    float& v = block.basis[size_t(j) * values + i];
                    v = std::round(v / step) * step;
                }
            }
        }
        const PlayerPack pack = PlayerPack::fromBytes(serializePack(model), "synthetic");
        const GpuLayout g = buildGpuLayout(pack.runtime(), GpuBasisFormat::Nibble4);
        const GpuLayout s = planGpuLayout(pack.runtime(), GpuBasisFormat::Snorm8);
        // Rows of 1, 2 and 3 groups share bytes: fewer texel rows than one a row.
        EXPECT_LT(g.basisTexelsUsed, s.basisTexelsUsed);
        std::vector<float> scores(pack.scoresPerView());
        pack.decodeScores(2, scores);
        const std::vector<float> coef = g.coefficientsFor(scores);
        const ImageRGBA ref = reconstructView(model, 2);
        float worst = 0.0f;
        for (int y = 0; y < model.imageHeight; ++y)
            for (int x = 0; x < model.imageWidth; ++x)
                for (int c = 0; c < 4; ++c)
                    worst = std::max(worst, std::abs(emulateShader(g, coef, x, y, c) - ref.pixel(x, y)[c]));
        // The means' 8-bit levels and the fp16 runtime basis are the only rounding.
        EXPECT_LE(worst, 2e-2f) << int(mode);
    }
}

// Many wide rows: a float (not quantised) pack forced to Nibble4Wide takes a 16-bit word a row, so
// a block of k = 70 has 71 texel rows -- past what a 6-bit texel-row field would address.
TEST(GpuLayout, Nibble4WideAddressesManyTexelRows) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        PackModel model = syntheticPackModel(24, 16, 12, 70, mode, 4, 9);
        const PlayerPack pack = PlayerPack::fromBytes(serializePack(model), "synthetic");
        const GpuLayout g = buildGpuLayout(pack.runtime(), GpuBasisFormat::Nibble4Wide);
        uint32_t most = 0;
        for (size_t b = 0; b < g.blockTexels.size() / 4; ++b)
            most = std::max(most, g.blockTexels[b * 4 + 2] & 0xffffu);
        EXPECT_GE(most, 64u);
        std::vector<float> scores(pack.scoresPerView());
        pack.decodeScores(1, scores);
        const std::vector<float> coef = g.coefficientsFor(scores);
        const ImageRGBA ref = reconstructView(model, 1);
        float worst = 0.0f;
        for (int y = 0; y < model.imageHeight; ++y)
            for (int x = 0; x < model.imageWidth; ++x)
                for (int c = 0; c < 4; ++c)
                    worst = std::max(worst, std::abs(emulateShader(g, coef, x, y, c) - ref.pixel(x, y)[c]));
        EXPECT_LE(worst, 5e-3f) << int(mode);
    }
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
    for (GpuBasisFormat g : {GpuBasisFormat::Float16, GpuBasisFormat::Snorm8, GpuBasisFormat::Nibble4,
                             GpuBasisFormat::Nibble4Wide}) {
        EXPECT_TRUE(parseGpuBasisFormat(gpuBasisFormatName(g), f));
        EXPECT_EQ(f, g);
    }
    EXPECT_FALSE(parseGpuBasisFormat("bc7", f));
}

} // namespace
} // namespace eigenpack
