// CUDA reconstruction (eigenpack_cuda, option EIGENPACK_WITH_CUDA, off by default). The
// RuntimePack's basis (fp16 or fp32), block table and every view's scores are resident on the
// GPU; a frame is one kernel launch over a flat list of half tiles (one thread per 8 values of a
// tile, one 16-byte load per fp16 basis row, fp32 fused multiply-adds in the CPU kernels' order),
// written straight into a device RGBA8 or float image; reconstruct* then copies it back.
#pragma once

#include "eigenpack/player/ReconstructionBackend.h"
#include "eigenpack/player/RuntimePack.h"

#include <memory>
#include <string>

namespace eigenpack {

// Whether a CUDA driver and at least one device are present.
bool cudaAvailable();
// The current device's name ("?" when it cannot be queried).
std::string cudaDeviceName();

// How a thread finds its block and tile: a per-tile table (8 bytes a tile, read each frame) or a
// binary search of the blocks' tile offsets in shared memory (no per-tile bytes).
enum class CudaWorkMapping { TileTable, CtaSearch };

// How a thread loads the basis rows after row 0: in batches of 8 or 16 rows whose loads are all
// issued before their FMAs; the last batch either full (rows past k repeat row k with score 0)
// or predicated (rows past k are neither loaded nor added).
enum class CudaRowLoads { Full8, Predicated8, Full16, Predicated16 };

// Tuning knobs, measured by cuda_bench (docs/benchmarks-speed.md); every combination gives the
// same pixels. The defaults are the fastest measured (H200, 2026-12-13: tile table, evict-first
// loads, predicated batches of 8 rows, 128 threads).
struct CudaReconstructorOptions {
    // Basis loads with the evict-first hint (__ldcs) instead of the read-only path (__ldg): the
    // basis is used once per frame, so it should not push the output and tables out of L2.
    bool streamingLoads = true;
    CudaWorkMapping mapping = CudaWorkMapping::TileTable;
    // Odd frames traverse the basis back to front, so the part of the basis the previous frame
    // left in L2 is read first. Pays only when nothing else uses L2 between frames (a benchmark
    // loop, not a game), so it is off by default.
    bool alternateOrder = false;
    CudaRowLoads rowLoads = CudaRowLoads::Predicated8;
    int threadsPerCta = 128; // 128 or 256
};

class CudaReconstructor final : public ReconstructionBackend {
  public:
    // Uses the current CUDA device. Throws Error naming the failed CUDA call.
    explicit CudaReconstructor(const RuntimePack& pack, const CudaReconstructorOptions& options = {});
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
