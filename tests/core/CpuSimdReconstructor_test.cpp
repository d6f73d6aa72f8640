#include "PackTestModels.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <gtest/gtest.h>
#include <string>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

namespace {

// The model with its basis and means rounded to fp16, i.e. exactly what an fp16 runtime pack holds.
PackModel roundedToHalf(PackModel m) {
    for (BlockModel& b : m.blocks) {
        for (float& v : b.basis)
            v = halfToFloat(floatToHalf(v));
        for (float& v : b.mean)
            v = halfToFloat(floatToHalf(v));
    }
    return m;
}

// Per value magnitude |mean| + sum_j |s_j b_ji|: the scale of the fp32 rounding error of any
// summation order (Higham, "Accuracy and Stability of Numerical Algorithms", eq. 3.5).
std::vector<double> magnitudes(const PackModel& m, int view) {
    std::vector<double> mag(size_t(m.imageWidth) * size_t(m.imageHeight) * 4, 0.0);
    for (size_t b = 0; b < m.blocks.size(); ++b) {
        const BlockModel& block = m.blocks[b];
        if (block.kind == BlockKind::Empty) continue;
        const int n = block.valueCount();
        for (int i = 0; i < n; ++i) {
            double s = std::abs(block.mean[size_t(i)]);
            for (int j = 0; j < block.k; ++j)
                s +=
                    std::abs(double(m.scores[size_t(view) * m.scoresPerView + m.scoreOffset[b] + size_t(j)]) *
                             block.basis[size_t(j) * size_t(n) + size_t(i)]);
            const int c = i % block.channelCount, p = i / block.channelCount;
            mag[(size_t(block.y + p / block.width) * size_t(m.imageWidth) +
                 size_t(block.x + p % block.width)) *
                    4 +
                size_t(block.firstChannel + c)] = s;
        }
    }
    return mag;
}

std::vector<CpuIsa> supportedIsas() {
    std::vector<CpuIsa> isas;
    for (CpuIsa isa : {CpuIsa::Scalar, CpuIsa::Avx2, CpuIsa::Avx512})
        if (cpuIsaSupported(isa)) isas.push_back(isa);
    return isas;
}

// Fast output against the reference on the same (fp16-rounded where needed) model: within
// (k + 2) * 2^-24 * magnitude, the worst-case bound for two fp32 summation orders.
void expectMatchesReference(const PackModel& model, StorageType storage, CpuIsa isa, int threads) {
    const PackModel reference = storage == StorageType::Float16 ? roundedToHalf(model) : model;
    const RuntimePack rt = buildRuntimePack(model, storage);
    CpuSimdReconstructor fast(rt, threads, isa);
    int maxK = 0;
    for (const BlockModel& b : model.blocks)
        maxK = std::max(maxK, b.k);
    const double eps = double(maxK + 2) * std::ldexp(1.0, -24);
    ImageRGBA got;
    std::vector<uint8_t> bytes(size_t(rt.imageWidth) * size_t(rt.imageHeight) * 4);
    for (int view = 0; view < model.viewCount(); ++view) {
        const ImageRGBA want = reconstructView(reference, view);
        const std::vector<double> mag = magnitudes(reference, view);
        got.rgba.assign(want.rgba.size(), 12345.0f); // garbage the backend must overwrite
        fast.reconstruct(view, got);
        fast.reconstructRgba8(view, bytes.data());
        ASSERT_EQ(got.width, want.width);
        ASSERT_EQ(got.height, want.height);
        for (size_t i = 0; i < want.rgba.size(); ++i) {
            ASSERT_NEAR(got.rgba[i], want.rgba[i], eps * mag[i] + 1e-30)
                << fast.name() << " view " << view << " value " << i;
            const double unorm = std::clamp(double(want.rgba[i]), 0.0, 1.0) * 255.0;
            ASSERT_LE(std::abs(double(bytes[i]) - unorm), 0.5 + 1e-3) << fast.name() << " value " << i;
        }
    }
}

} // namespace

TEST(CpuSimdReconstructor, MatchesTheReferenceForEveryIsaModeAndStorage) {
    for (CpuIsa isa : supportedIsas())
        for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
            for (StorageType storage : {StorageType::Float32, StorageType::Float16}) {
                SCOPED_TRACE(std::string(cpuIsaName(isa)) +
                             (mode == ChannelMode::JointRgba ? " joint" : " per-channel") +
                             (storage == StorageType::Float16 ? " fp16" : " fp32"));
                // Edge cells, Empty and Constant blocks, k 1..3.
                expectMatchesReference(makeTestModel(mode, storage, 11, 4), storage, isa, 2);
                // k = 13 and 25 tiles per block (the 4-tile groups and their remainder), clipped edges.
                expectMatchesReference(syntheticPackModel(37, 23, 10, 13, mode, 3, 7), storage, isa, 3);
            }
}

TEST(CpuSimdReconstructor, Fp16BasisStaysWithinHalfPrecisionOfTheFloatModel) {
    const PackModel model = syntheticPackModel(30, 20, 10, 13, ChannelMode::JointRgba, 2, 5);
    const RuntimePack rt = buildRuntimePack(model, StorageType::Float16);
    CpuSimdReconstructor fast(rt);
    for (int view = 0; view < 2; ++view) {
        const ImageRGBA want = reconstructView(model, view);
        const std::vector<double> mag = magnitudes(model, view);
        ImageRGBA got;
        fast.reconstruct(view, got);
        for (size_t i = 0; i < want.rgba.size(); ++i)
            ASSERT_NEAR(got.rgba[i], want.rgba[i], std::ldexp(1.0, -11) * mag[i]) << i;
    }
}

TEST(CpuSimdReconstructor, ResultsAreBitIdenticalAcrossThreadCounts) {
    const PackModel model = syntheticPackModel(53, 41, 10, 7, ChannelMode::PerChannel, 2, 9);
    const RuntimePack rt = buildRuntimePack(model, StorageType::Float16);
    ImageRGBA one, many;
    CpuSimdReconstructor(rt, 1).reconstruct(1, one);
    for (int threads : {2, 3, 7}) {
        CpuSimdReconstructor fast(rt, threads);
        EXPECT_EQ(fast.threads(), threads);
        fast.reconstruct(1, many);
        EXPECT_EQ(one.rgba, many.rgba) << threads << " threads";
    }
}

TEST(CpuSimdReconstructor, ClearsPixelsNoBlockCovers) {
    PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 2);
    const BlockModel dropped = model.blocks.back();
    model.blocks.pop_back();
    model.scoreOffset.pop_back();
    const RuntimePack rt = buildRuntimePack(model, StorageType::Float32);
    CpuSimdReconstructor fast(rt, 2);
    ImageRGBA got(model.imageWidth, model.imageHeight);
    std::fill(got.rgba.begin(), got.rgba.end(), 7.0f);
    std::vector<uint8_t> bytes(got.rgba.size(), 200);
    fast.reconstruct(0, got);
    fast.reconstructRgba8(0, bytes.data());
    for (int y = dropped.y; y < dropped.y + dropped.height; ++y)
        for (int x = dropped.x; x < dropped.x + dropped.width; ++x)
            for (int c = 0; c < 4; ++c) {
                EXPECT_EQ(got.pixel(x, y)[c], 0.0f);
                EXPECT_EQ(bytes[(size_t(y) * size_t(model.imageWidth) + size_t(x)) * 4 + size_t(c)], 0);
            }
    EXPECT_EQ(reconstructView(model, 0).rgba, got.rgba);
}

TEST(CpuSimdReconstructor, ClampsRgba8AndMapsNanToZero) {
    PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 1);
    BlockModel& constant = model.blocks[1];
    ASSERT_EQ(constant.kind, BlockKind::Constant);
    for (size_t i = 0; i < constant.mean.size(); ++i)
        constant.mean[i] = i % 3 == 0 ? -0.5f : i % 3 == 1 ? 2.0f : std::nanf("");
    const RuntimePack rt = buildRuntimePack(model, StorageType::Float32);
    for (CpuIsa isa : supportedIsas()) {
        CpuSimdReconstructor fast(rt, 1, isa);
        std::vector<uint8_t> bytes(size_t(model.imageWidth) * size_t(model.imageHeight) * 4);
        fast.reconstructRgba8(0, bytes.data());
        for (int p = 0; p < constant.width * constant.height; ++p)
            for (int c = 0; c < 4; ++c) {
                const size_t i = size_t(p * 4 + c);
                const int x = constant.x + p % constant.width, y = constant.y + p / constant.width;
                EXPECT_EQ(bytes[(size_t(y) * size_t(model.imageWidth) + size_t(x)) * 4 + size_t(c)],
                          i % 3 == 1 ? 255 : 0)
                    << cpuIsaName(isa) << " value " << i;
            }
    }
}

TEST(CpuSimdReconstructor, RejectsViewsOutOfRangeAndBadSettings) {
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 3);
    const RuntimePack rt = buildRuntimePack(model, StorageType::Float16);
    CpuSimdReconstructor fast(rt, 1);
    ImageRGBA out;
    try {
        fast.reconstruct(3, out);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("view 3 outside [0, 3)"), std::string::npos) << e.what();
    }
    EXPECT_THROW(fast.reconstruct(-1, out), Error);
    try {
        CpuSimdReconstructor bad(rt, -2);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("thread count"), std::string::npos) << e.what();
    }
}
