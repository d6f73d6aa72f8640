// Fast CPU reconstruction from a RuntimePack: the basis is streamed once per frame,
// sequentially, with 16-lane SIMD (AVX-512F + F16C, or AVX2 + F16C + FMA, picked at run time
// with __builtin_cpu_supports; a scalar fallback otherwise), on a persistent thread pool (one
// frame is ~1-3 ms, so starting threads per frame would dominate). Blocks are split between
// the threads in contiguous runs of equal basis bytes, fixed at construction, so every value is
// computed by the same arithmetic whatever the thread count (results are bit-identical across
// thread counts). Each block is accumulated into a small stack buffer (tile by tile, 4 tiles in
// flight to hide FMA latency) and then written straight into the output rows.
// The pack is referenced, not copied: it must outlive the reconstructor.
#pragma once

#include "eigenpack/player/ReconstructionBackend.h"
#include "eigenpack/player/RuntimePack.h"

#include <memory>
#include <vector>

namespace eigenpack {

enum class CpuIsa { Auto, Scalar, Avx2, Avx512 };

// Whether this CPU runs the given kernels (Auto and Scalar: always).
bool cpuIsaSupported(CpuIsa isa);
const char* cpuIsaName(CpuIsa isa);

class CpuSimdReconstructor final : public ReconstructionBackend {
  public:
    // threads 0: std::thread::hardware_concurrency(). Throws Error when isa is not supported
    // here or threads < 0.
    explicit CpuSimdReconstructor(const RuntimePack& pack, int threads = 0, CpuIsa isa = CpuIsa::Auto);
    ~CpuSimdReconstructor() override;
    CpuSimdReconstructor(const CpuSimdReconstructor&) = delete;
    CpuSimdReconstructor& operator=(const CpuSimdReconstructor&) = delete;

    std::string name() const override;
    void reconstruct(int view, float* out) override;
    void reconstructRgba8(int view, uint8_t* out) override;
    double timeFrames(int firstView, int frames, OutputFormat format) override;
    using ReconstructionBackend::reconstruct;

    // Reconstructs from caller-provided scores (scoresPerView floats), e.g. interpolated ones.
    void reconstructScores(const float* scores, float* out);
    void reconstructScoresRgba8(const float* scores, uint8_t* out);

    CpuIsa isa() const { return mIsa; }
    int threads() const;

  private:
    struct Pool;
    void run(const float* scores, void* out, OutputFormat format);

    const RuntimePack& mPack;
    CpuIsa mIsa;
    std::vector<size_t> mSplit; // thread t does blocks [mSplit[t], mSplit[t+1])
    std::unique_ptr<Pool> mPool;
    std::vector<uint8_t> mTimingBuffer;
};

} // namespace eigenpack
