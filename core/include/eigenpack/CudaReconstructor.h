// CUDA reconstruction (eigenpack_cuda, option EIGENPACK_WITH_CUDA, off by default). The
// RuntimePack's basis (fp16 or fp32), block table and every view's scores are resident on the
// GPU; a frame is one kernel launch: one thread block per pack block, each thread 4 values of a
// tile (one 8- or 16-byte load per basis row, fp32 fused multiply-adds in the CPU kernels'
// order), written straight into a device RGBA8 or float image; reconstruct* then copies it back.
#pragma once

#include "eigenpack/ReconstructionBackend.h"
#include "eigenpack/RuntimePack.h"

#include <memory>
#include <string>

namespace eigenpack {

// Whether a CUDA driver and at least one device are present.
bool cudaAvailable();

class CudaReconstructor final : public ReconstructionBackend {
public:
    // Uses the current CUDA device. Throws Error naming the failed CUDA call.
    explicit CudaReconstructor(const RuntimePack& pack);
    ~CudaReconstructor() override;
    CudaReconstructor(const CudaReconstructor&) = delete;
    CudaReconstructor& operator=(const CudaReconstructor&) = delete;

    std::string name() const override { return "cuda"; }
    void reconstruct(int view, float* out) override;
    void reconstructRgba8(int view, uint8_t* out) override;
    // Frames back to back on one stream, timed with CUDA events; no per-frame copy back.
    double timeFrames(int firstView, int frames, OutputFormat format) override;
    using ReconstructionBackend::reconstruct;

    std::string deviceName() const;

private:
    struct State;
    std::unique_ptr<State> mState;
};

// Device read bandwidth in bytes/s: a kernel summing a `bytes` buffer (should be >> L2) with
// 16-byte loads, best of `repeats`.
double cudaReadBandwidth(size_t bytes, int repeats = 10);

} // namespace eigenpack
