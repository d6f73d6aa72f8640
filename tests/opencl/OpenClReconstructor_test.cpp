#include "../core/PackTestModels.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/opencl/OpenClReconstructor.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <cstdlib>
#include <gtest/gtest.h>
#include <string>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

namespace {

// The OpenCL kernels use the CPU kernels' summation order with fused multiply-adds, but a
// device may evaluate fma or half loads differently: allow (k + 2) ulp-scale error of the
// values' magnitude (|mean| + sum |s_j b_j| <= 1 + 2 * sum |s_j| here).
void expectMatchesCpu(const PackModel& model, StorageType storage) {
    const RuntimePack rt = buildRuntimePack(model, storage);
    CpuSimdReconstructor cpu(rt, 1, CpuIsa::Scalar);
    OpenClReconstructor cl(rt);
    const size_t n = size_t(rt.imageWidth) * size_t(rt.imageHeight) * 4;
    std::vector<float> want(n), got(n, 7.0f);
    std::vector<uint8_t> want8(n), got8(n, 99);
    for (int view = 0; view < rt.viewCount; ++view) {
        cpu.reconstruct(view, want.data());
        cl.reconstruct(view, got.data());
        cpu.reconstructRgba8(view, want8.data());
        cl.reconstructRgba8(view, got8.data());
        double scoreSum = 0;
        for (uint32_t i = 0; i < rt.scoresPerView; ++i)
            scoreSum = std::max(scoreSum, double(std::abs(rt.viewScores(view)[i])));
        const double tolerance =
            double(rt.maxK + 2) * std::ldexp(1.0, -23) * (2.0 + 2.0 * scoreSum * rt.maxK);
        for (size_t i = 0; i < n; ++i) {
            ASSERT_NEAR(got[i], want[i], tolerance) << "view " << view << " value " << i;
            ASSERT_LE(std::abs(int(got8[i]) - int(want8[i])), 1) << "view " << view << " value " << i;
        }
    }
}

} // namespace

TEST(OpenClReconstructor, MatchesTheCpuReconstructor) {
    if (!openClAvailable()) GTEST_SKIP() << "no OpenCL platform with a device";
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (StorageType storage : {StorageType::Float32, StorageType::Float16}) {
            SCOPED_TRACE(std::string(mode == ChannelMode::JointRgba ? "joint" : "per-channel") +
                         (storage == StorageType::Float16 ? " fp16" : " fp32"));
            expectMatchesCpu(makeTestModel(mode, storage, 21, 3), storage); // edges, Empty, Constant
            expectMatchesCpu(syntheticPackModel(37, 23, 10, 13, mode, 2, 4), storage);
        }
}

TEST(OpenClReconstructor, ClearsPixelsNoBlockCovers) {
    if (!openClAvailable()) GTEST_SKIP() << "no OpenCL platform with a device";
    PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 2);
    model.blocks.pop_back();
    model.scoreOffset.pop_back();
    expectMatchesCpu(model, StorageType::Float16);
}

TEST(OpenClReconstructor, RejectsViewsOutOfRange) {
    if (!openClAvailable()) GTEST_SKIP() << "no OpenCL platform with a device";
    const RuntimePack rt = buildRuntimePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 2),
                                            StorageType::Float16);
    OpenClReconstructor cl(rt);
    EXPECT_FALSE(cl.deviceName().empty());
    ImageRGBA out;
    try {
        cl.reconstruct(2, out);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("view 2 outside [0, 2)"), std::string::npos) << e.what();
    }
}
