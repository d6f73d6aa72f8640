// The bake's PCA stage on the GPU for many same-sized blocks at once (eigenpack_cuda):
// centring, Gram matrices of the values side as one cuBLAS sgemmStridedBatched, and the top-k
// eigenpairs by block subspace iteration (Saad, "Numerical Methods for Large Eigenvalue
// Problems", ch. 5) with a double-precision Cholesky-QR2 re-orthonormalisation per step
// (Fukaya et al. 2014) and a final Rayleigh-Ritz step (the small b x b projected matrices are
// solved on the host in double, Eigen's SelfAdjointEigenSolver; block size b = k + guard <= 64).
// Only the top components are ever computed.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

namespace eigenpack {

struct GpuPcaSettings {
    int k = 13;          // components kept per block
    int guard = 8;       // extra iteration vectors (block size k + guard <= kGpuPcaMaxBlock)
    int iterations = 30; // subspace iterations
};

inline constexpr int kGpuPcaMaxBlock = 64; // the most iteration vectors per block (k + guard)

struct GpuPcaResult {
    int blocks = 0, views = 0, values = 0, k = 0;
    std::vector<float> mean;         // blocks x values
    std::vector<float> basis;        // blocks x k x values, orthonormal rows, descending eigenvalue
    std::vector<float> eigenvalues;  // blocks x k (scatter: sums over views of squared scores)
    std::vector<float> scores;       // blocks x views x k
    std::vector<double> totalEnergy; // blocks
    double maxRelativeResidual = 0;  // max over blocks and kept pairs of |G v - theta v| / theta_max
    double uploadSeconds = 0, gramSeconds = 0, eigenSeconds = 0, downloadSeconds = 0;
};

// data: blocks x views x values floats, each block row-major views x values (gatherBlock's
// layout). Throws Error on bad sizes (k + guard > kGpuPcaMaxBlock or > values) or a failed CUDA
// call.
GpuPcaResult gpuBlockPca(const float* data, int blocks, int views, int values,
                         const GpuPcaSettings& settings);

// The same pipeline on data already on the device, with the cuBLAS handle kept between calls
// (the streaming GPU bake runs it once per band). Not thread-safe: one context per thread.
class GpuPcaContext {
  public:
    GpuPcaContext(); // throws Error without a CUDA device or on a failed call
    ~GpuPcaContext();
    GpuPcaContext(const GpuPcaContext&) = delete;
    GpuPcaContext& operator=(const GpuPcaContext&) = delete;

    // deviceData: device memory, blocks x views x values floats in gatherBlock's layout; it is
    // centred in place (destroyed). Validation and errors as gpuBlockPca.
    GpuPcaResult run(float* deviceData, int blocks, int views, int values, const GpuPcaSettings& settings);

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

// For benchmarks: the same pipeline on data made on the device (no upload): per block a random
// rank-`rank` signal with decaying weights + 0.5 + uniform noise of 1e-3. uploadSeconds then holds
// the time to make the data.
GpuPcaResult gpuSyntheticBlockPca(int blocks, int views, int values, int rank,
                                  const GpuPcaSettings& settings);

} // namespace eigenpack
