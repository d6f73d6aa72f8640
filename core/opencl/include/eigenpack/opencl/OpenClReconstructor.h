// OpenCL reconstruction (OpenCL C 1.2 kernels; PoCL's CPU device here, any GPU/mobile OpenCL
// elsewhere). Built in eigenpack_opencl (option EIGENPACK_WITH_OPENCL). The whole RuntimePack
// (basis, block table, every view's scores) is uploaded once at construction; a frame is one
// kernel launch (one work-group per block, work-items striding over its values, fp32 fused
// multiply-adds in the same order as the CPU kernels) and, for reconstruct*, one read-back.
#pragma once

#include "eigenpack/player/ReconstructionBackend.h"
#include "eigenpack/player/RuntimePack.h"

#include <memory>
#include <string>

namespace eigenpack {

// Whether any OpenCL platform offers a device.
bool openClAvailable();

class OpenClReconstructor final : public ReconstructionBackend {
  public:
    // Picks the first GPU device, else the first device of any type. Throws Error (naming the
    // OpenCL call and its error code, or the kernel build log) when there is none or setup fails.
    explicit OpenClReconstructor(const RuntimePack& pack);
    ~OpenClReconstructor() override;
    OpenClReconstructor(const OpenClReconstructor&) = delete;
    OpenClReconstructor& operator=(const OpenClReconstructor&) = delete;

    std::string name() const override;
    void reconstruct(int view, float* out) override;
    void reconstructRgba8(int view, uint8_t* out) override;
    double timeFrames(int firstView, int frames, OutputFormat format) override;
    using ReconstructionBackend::reconstruct;

    std::string deviceName() const;

  private:
    struct State;
    std::unique_ptr<State> mState;
};

} // namespace eigenpack
