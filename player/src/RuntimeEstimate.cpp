#include "eigenpack/player/RuntimeEstimate.h"

namespace eigenpack {

const std::vector<DeviceClass>& deviceClasses() {
    // Peak DRAM bandwidths from the vendors' data sheets; efficiency and fixed cost are the
    // model's assumptions (docs/player.md), not measurements.
    static const std::vector<DeviceClass> classes = {
        {"desktop GPU (GDDR6, 448 GB/s)", 448.0, 0.6, 0.05},
        {"laptop iGPU (LPDDR5, 68 GB/s)", 68.0, 0.5, 0.2},
        {"high-end phone (LPDDR5, 51 GB/s)", 51.2, 0.4, 0.5},
        {"mid-range phone (LPDDR4X, 17 GB/s)", 17.0, 0.4, 1.0},
    };
    return classes;
}

double modelledFrameMs(const DeviceClass& d, size_t bytesPerFrame) {
    return d.fixedMs + double(bytesPerFrame) / (d.efficiency * d.bandwidthGBs * 1e9) * 1e3;
}

RuntimeEstimate estimateRuntime(const PlayerPack& pack, GpuBasisFormat format) {
    const GpuLayout plan = planGpuLayout(pack.runtime(), format);
    RuntimeEstimate e;
    e.format = format;
    e.fileBytes = pack.fileBytes();
    e.gpuBytes = plan.gpuBytes();
    // After upload the player drops the CPU basis (PlayerPack::releaseBasis) and the basis texels
    // (GpuLayout::releaseBasisTexels); what stays is the rest of both, and the two per-view
    // buffers a player holds (one view's blended scores and the coefficients it uploads), as
    // eigenpack-player's and the web player's figures count them.
    e.cpuBytes = pack.cpuBytes() - pack.runtime().basisBytes() + plan.cpuBytes() +
                 size_t(pack.scoresPerView()) * sizeof(float) +
                 size_t(plan.coefficientFloats()) * sizeof(float);
    e.bytesPerFrame = plan.bytesPerFrame();
    for (const DeviceClass& d : deviceClasses()) {
        const double ms = modelledFrameMs(d, e.bytesPerFrame);
        e.modelled.push_back({d.name, ms, 1000.0 / ms});
    }
    return e;
}

} // namespace eigenpack
