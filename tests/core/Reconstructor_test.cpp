#include "PackTestModels.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

namespace {

// The expected image from the formula, in double, written through the block geometry directly:
// pixel (x + px, y + py), channel firstChannel + c gets mean_i + sum_j s_j * basis_{j,i} with
// i = (py * width + px) * channelCount + c. Also returns per value M = |mean| + sum |s_j b_ji|.
struct Expected {
    std::vector<double> value, magnitude, scoreSum; // width * height * 4 each
};
Expected expectedView(const PackModel& m, int view) {
    Expected e;
    const size_t size = size_t(m.imageWidth) * size_t(m.imageHeight) * 4;
    e.value.assign(size, 0.0);
    e.magnitude.assign(size, 0.0);
    e.scoreSum.assign(size, 0.0);
    for (size_t b = 0; b < m.blocks.size(); ++b) {
        const BlockModel& block = m.blocks[b];
        if (block.kind == BlockKind::Empty) continue;
        for (int py = 0; py < block.height; ++py)
            for (int px = 0; px < block.width; ++px)
                for (int c = 0; c < block.channelCount; ++c) {
                    const size_t i = size_t((py * block.width + px) * block.channelCount + c);
                    double v = block.mean[i], mag = std::abs(block.mean[i]), ss = 0;
                    for (int j = 0; j < block.k; ++j) {
                        const double s =
                            m.scores[size_t(view) * m.scoresPerView + m.scoreOffset[b] + size_t(j)];
                        const double basis = block.basis[size_t(j) * size_t(block.valueCount()) + i];
                        v += s * basis;
                        mag += std::abs(s * basis);
                        ss += std::abs(s);
                    }
                    const size_t at =
                        (size_t(block.y + py) * size_t(m.imageWidth) + size_t(block.x + px)) * 4 +
                        size_t(block.firstChannel + c);
                    e.value[at] = v;
                    e.magnitude[at] = mag;
                    e.scoreSum[at] = ss;
                }
    }
    return e;
}

} // namespace

TEST(Reconstructor, MatchesTheDirectFormulaInEveryMode) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        const PackModel model = makeTestModel(mode, StorageType::Float32, 5, 7);
        for (int view = 0; view < model.viewCount(); ++view) {
            const ImageRGBA image = reconstructView(model, view);
            ASSERT_EQ(image.width, 10);
            ASSERT_EQ(image.height, 6);
            const Expected e = expectedView(model, view);
            for (size_t i = 0; i < image.rgba.size(); ++i)
                ASSERT_NEAR(image.rgba[i], e.value[i], 1e-6 * (1 + e.magnitude[i]))
                    << "view " << view << " at " << i;
        }
    }
}

// Each value is its destination's code X + 100 Y + 1000 C, so a block written to the wrong pixel
// or channel (edge cells are 2 wide / 2 high here) shows up at once. Once through the mean
// (Constant blocks), once through a rank-1 basis (Pca blocks, mean 0).
TEST(Reconstructor, EdgeCellsAndPerChannelBlocksLandInTheirPixelsAndChannels) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        for (BlockKind kind : {BlockKind::Constant, BlockKind::Pca}) {
            PackModel model = makeTestModel(mode, StorageType::Float32);
            model.scoresPerView = uint32_t(model.blocks.size());
            model.scores.assign(size_t(model.viewCount()) * model.scoresPerView, 0.0f);
            for (size_t b = 0; b < model.blocks.size(); ++b) {
                BlockModel& block = model.blocks[b];
                block.kind = kind;
                block.k = kind == BlockKind::Pca ? 1 : 0;
                block.eigenvalues.assign(size_t(block.k), 1.0);
                std::vector<float> code;
                for (int py = 0; py < block.height; ++py)
                    for (int px = 0; px < block.width; ++px)
                        for (int c = 0; c < block.channelCount; ++c)
                            code.push_back(
                                float(block.x + px + 100 * (block.y + py) + 1000 * (block.firstChannel + c)));
                model.scoreOffset[b] = uint32_t(b);
                if (kind == BlockKind::Constant) {
                    block.mean = code;
                    block.basis.clear();
                } else {
                    block.mean.assign(code.size(), 0.0f);
                    block.basis = code; // score 1 in the view used below
                    model.scores[2 * model.scoresPerView + b] = 1.0f;
                }
            }
            ASSERT_NO_THROW(validatePackModel(model, "test"));
            const ImageRGBA image = reconstructView(model, 2);
            for (int y = 0; y < 6; ++y)
                for (int x = 0; x < 10; ++x)
                    for (int c = 0; c < 4; ++c)
                        ASSERT_EQ(image.pixel(x, y)[c], float(x + 100 * y + 1000 * c))
                            << x << "," << y << "," << c;
        }
    }
}

TEST(Reconstructor, EmptyBlocksAndUncoveredPixelsAreZero) {
    PackModel model = makeTestModel(ChannelMode::PerChannel, StorageType::Float32);
    ImageRGBA image(model.imageWidth, model.imageHeight);
    std::fill(image.rgba.begin(), image.rgba.end(), 7.0f); // a reused buffer holding an old frame
    // Keep only every other block, the kept ones made Empty except block 3.
    PackModel sparse = model;
    sparse.blocks.clear();
    sparse.scoreOffset.clear();
    for (size_t b = 0; b < model.blocks.size(); b += 2) {
        BlockModel block = model.blocks[b];
        if (b != 2) {
            block.kind = BlockKind::Empty;
            block.k = 0;
            block.mean.clear();
            block.basis.clear();
            block.eigenvalues.clear();
        }
        sparse.blocks.push_back(block);
        sparse.scoreOffset.push_back(model.scoreOffset[b]);
    }
    ASSERT_NO_THROW(validatePackModel(sparse, "test"));
    reconstructView(sparse, 1, image);
    const Expected e = expectedView(sparse, 1);
    size_t nonzero = 0;
    for (size_t i = 0; i < image.rgba.size(); ++i) {
        if (e.magnitude[i] == 0) {
            ASSERT_EQ(image.rgba[i], 0.0f) << i;
        } else {
            ++nonzero;
            ASSERT_NEAR(image.rgba[i], e.value[i], 1e-6 * (1 + e.magnitude[i]));
        }
    }
    EXPECT_EQ(nonzero, 16u); // block 2: cell 0, channel 2, 4x4 pixels
}

TEST(Reconstructor, ParsedFp32PackReconstructsBitIdentically) {
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 9);
    const PackModel parsed = parsePack(serializePack(model));
    for (int view = 0; view < model.viewCount(); ++view)
        EXPECT_EQ(reconstructView(parsed, view).rgba, reconstructView(model, view).rgba);
}

// fp16 storage rounds every mean and basis value with relative error <= u = 2^-11 (absolute
// 2^-25 below 2^-14), so per value
//   |r16 - r32| <= u (|mean| + sum_j |s_j b_ji|) + 2^-25 (1 + sum_j |s_j|) + float rounding,
// float rounding of the two k-term sums being <= 2 (k + 1) 2^-24 (|mean| + sum_j |s_j b_ji|).
TEST(Reconstructor, Fp16ReconstructionErrorIsWithinTheStatedBound) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        PackModel model = makeTestModel(mode, StorageType::Float32, 13, 9);
        PackModel half = model;
        half.storage = StorageType::Float16;
        const PackModel parsed = parsePack(serializePack(half));
        const double u = std::ldexp(1.0, -11);
        double worstRatio = 0, worstError = 0;
        for (int view = 0; view < model.viewCount(); ++view) {
            const ImageRGBA a = reconstructView(model, view);
            const ImageRGBA b = reconstructView(parsed, view);
            const Expected e = expectedView(model, view);
            for (size_t i = 0; i < a.rgba.size(); ++i) {
                const double error = std::abs(double(a.rgba[i]) - b.rgba[i]);
                const double bound = (u + 2 * 4 * std::ldexp(1.0, -24)) * e.magnitude[i] +
                                     std::ldexp(1.0, -25) * (1 + e.scoreSum[i]);
                ASSERT_LE(error, bound) << "view " << view << " value " << i;
                if (bound > 0) worstRatio = std::max(worstRatio, error / bound);
                worstError = std::max(worstError, error);
            }
        }
        EXPECT_GT(worstRatio, 0.05); // the bound is not vacuous
        EXPECT_LT(worstError, 5e-3); // means in [0, 1], scores in [-2, 2], k <= 3
    }
}

TEST(Reconstructor, ViewOutOfRangeThrows) {
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
    EXPECT_THROW(reconstructView(model, -1), Error);
    EXPECT_THROW(reconstructView(model, model.viewCount()), Error);
    try {
        reconstructView(model, 99);
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("view 99 outside [0, 5)"), std::string::npos) << e.what();
    }
    PackModel broken = model;
    broken.blocks[3].basis.pop_back();
    try {
        reconstructView(broken, 0);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("block 3 is inconsistent"), std::string::npos) << e.what();
    }
}
