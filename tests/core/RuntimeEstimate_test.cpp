// The runtime estimate is the allocation: its GPU bytes are the texture plan's that the players
// upload, and its CPU bytes are what a PlayerPack and its GpuLayout keep after the upload, plus
// the player's two per-view buffers.
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/RuntimeEstimate.h"

#include <gtest/gtest.h>

namespace eigenpack {
namespace {

std::vector<std::byte> packBytes(ChannelMode mode) {
    PackModel model = syntheticPackModel(53, 41, 10, 7, mode, 5, 3);
    return serializePack(model);
}

void expectEstimateIsAllocation(ChannelMode mode, GpuBasisFormat format) {
    const std::vector<std::byte> bytes = packBytes(mode);
    PlayerPack pack = PlayerPack::fromBytes(bytes, "synthetic.epk");
    const RuntimeEstimate e = estimateRuntime(pack, format);
    EXPECT_EQ(e.fileBytes, bytes.size());

    GpuLayout layout = buildGpuLayout(pack.runtime(), format);
    EXPECT_EQ(e.gpuBytes, layout.gpuBytes());
    EXPECT_EQ(e.bytesPerFrame, layout.bytesPerFrame());
    layout.releaseBasisTexels();
    pack.releaseBasis();
    // A player's two per-view buffers (eigenpack-player's and the web binding's): one view's
    // blended scores and the coefficients it uploads.
    const std::vector<float> scores(pack.scoresPerView()), coefficients(layout.coefficientFloats());
    EXPECT_EQ(e.cpuBytes, pack.cpuBytes() + layout.cpuBytes() + scores.capacity() * sizeof(float) +
                              coefficients.capacity() * sizeof(float));

    ASSERT_EQ(e.modelled.size(), deviceClasses().size());
    for (size_t i = 1; i < e.modelled.size(); ++i) // classes are listed fastest first
        EXPECT_LT(e.modelled[i - 1].ms, e.modelled[i].ms);
    EXPECT_GT(e.memoryRatio(), 0.0);
}

TEST(RuntimeEstimate, GpuAndCpuBytesAreWhatThePlayerAllocates) {
    expectEstimateIsAllocation(ChannelMode::JointRgba, GpuBasisFormat::Float16);
    expectEstimateIsAllocation(ChannelMode::JointRgba, GpuBasisFormat::Snorm8);
    expectEstimateIsAllocation(ChannelMode::PerChannel, GpuBasisFormat::Float16);
    expectEstimateIsAllocation(ChannelMode::JointRgba, GpuBasisFormat::Nibble4);
    expectEstimateIsAllocation(ChannelMode::PerChannel, GpuBasisFormat::Nibble4Wide);
}

TEST(RuntimeEstimate, FrameTimeGrowsWithBytesRead) {
    const DeviceClass& phone = deviceClasses().back();
    EXPECT_DOUBLE_EQ(modelledFrameMs(phone, 0), phone.fixedMs);
    EXPECT_NEAR(modelledFrameMs(phone, 17'000'000) - phone.fixedMs, 1e3 / (phone.efficiency * 1e3), 1e-9);
}

} // namespace
} // namespace eigenpack
