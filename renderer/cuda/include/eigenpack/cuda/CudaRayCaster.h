// The ray caster on the GPU (eigenpack_renderer_cuda, option EIGENPACK_WITH_CUDA, off by
// default): RayCasterShared.h's marchRay compiled as a CUDA kernel over device copies of a CPU
// RayCaster's tables (padded volume, brick skip distances, transfer-function LUT), so the
// sampling, empty-space skipping, early termination and shading are the CPU's code. Views are
// rendered in batches: one launch covers the same rows of up to batchViews views (grid z = view).
// Images match the CPU caster's within the tolerance tests/cuda/RayCasterCuda_test.cpp states
// (the device's powf / tanf round differently by an ulp or so, which can move a sample to the
// next LUT entry or an early-terminated ray by one sample). No CUDA types in this header: plain
// C++ callers (the bench, the bake) include it; C++17, as nvcc builds it (CMake < 3.26 knows no
// CUDA 20 dialect).
#pragma once

#include "eigenpack/core/Camera.h"
#include "eigenpack/player/Image.h"
#include "eigenpack/renderer/RayCaster.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace eigenpack {

struct CudaRenderStats {
    uint64_t rays = 0;         // rays that hit the volume box
    uint64_t samples = 0;      // trilinear samples taken
    uint64_t brickLookups = 0; // empty-space-skipping lookups
    int launches = 0;          // kernel launches (batches)
    double kernelSeconds = 0;  // device time of the launches (CUDA events)
    double copySeconds = 0;    // device-to-host copies of the images (renderRows only)
};

class CudaRayCaster {
  public:
    // Copies `caster`'s tables to the device (the caster may go away afterwards; a later
    // setTransferFunction on it is not seen). batchViews: views per launch (0: as many as fit a
    // 512 MB image buffer, at least 1). Throws Error without a CUDA device or on a failed call.
    explicit CudaRayCaster(const RayCaster& caster, int batchViews = 0);
    ~CudaRayCaster();
    CudaRayCaster(const CudaRayCaster&) = delete;
    CudaRayCaster& operator=(const CudaRayCaster&) = delete;

    // Rows [firstRow, firstRow + rowCount) of every camera's width x height render, as
    // RayCaster::renderRows gives them (images[i] becomes a width x rowCount image, premultiplied
    // RGBA). Jitter as the caster's settings say. Throws Error on bad sizes or a failed call.
    void renderRows(const std::vector<Camera>& cameras, int width, int height, int firstRow, int rowCount,
                    std::vector<ImageRGBA>& images, CudaRenderStats* stats = nullptr);
    // The same, leaving the images on the device (timing the kernel alone; nothing copied back).
    void renderRowsOnDevice(const std::vector<Camera>& cameras, int width, int height, int firstRow,
                            int rowCount, CudaRenderStats* stats = nullptr);

    // The same, into the caller's device memory: deviceRgba holds cameras.size() x rowCount x
    // width x 4 floats (view-major, rows top first, premultiplied RGBA; the GPU bake's band).
    void renderRowsInto(const std::vector<Camera>& cameras, int width, int height, int firstRow, int rowCount,
                        float* deviceRgba, CudaRenderStats* stats = nullptr);

    // CUDA devices the driver reports (0 without a driver or device: never throws).
    static int deviceCount();
    static std::string deviceName();

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

} // namespace eigenpack
