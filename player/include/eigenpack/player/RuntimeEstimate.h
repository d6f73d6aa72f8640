// What a pack costs a runtime player, computed by the code that allocates it (PlayerPack and
// GpuLayout), not from the file size: the figures `eigenpack info`, `eigenpack eval` and the
// studio's estimate panel show.
//
// Frame-time model (docs/player.md): the GPU reconstruction pass is bandwidth bound -- every
// basis texel in use is read once per frame -- so
//     modelled ms = fixedMs + bytesPerFrame / (efficiency * bandwidth)
// with the device class's DRAM bandwidth, an achieved fraction `efficiency` (texture fetches
// through the texture cache rarely reach more than about 60 % of peak) and a fixed per-frame
// cost for the draw, the coefficient upload and the composite.
#pragma once

#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/PlayerPack.h"

#include <cstddef>
#include <string>
#include <vector>

namespace eigenpack {

struct DeviceClass {
    std::string name;    // e.g. "mid-range phone (LPDDR4X)"
    double bandwidthGBs; // DRAM bandwidth, 1e9 bytes/s
    double efficiency;   // achieved fraction of it
    double fixedMs;      // per-frame cost independent of the pack
};

// The named device classes of the model (docs/player.md lists them and their sources).
const std::vector<DeviceClass>& deviceClasses();

struct ModelledFrame {
    std::string device;
    double ms = 0;
    double fps = 0;
};

struct RuntimeEstimate {
    size_t fileBytes = 0;     // (a) bytes on disk
    size_t gpuBytes = 0;      // (b) textures the GL / WebGL player allocates (GpuLayout::gpuBytes)
    size_t cpuBytes = 0;      // (c) what the GPU player keeps on the CPU after upload: coded
                              //     scores, decoder tables, block table, view list, row scales
    size_t bytesPerFrame = 0; // (d) bytes one reconstruction reads (basis in use + coefficients)
    GpuBasisFormat format = GpuBasisFormat::Float16;
    std::vector<ModelledFrame> modelled; // (f) per device class
    // (gpuBytes + cpuBytes) / fileBytes
    double memoryRatio() const { return fileBytes ? double(gpuBytes + cpuBytes) / double(fileBytes) : 0.0; }
};

// The figures for a pack played with basis textures of `format`. `pack` must still hold its
// basis (the plan needs the block table, not the texels: nothing large is allocated).
RuntimeEstimate estimateRuntime(const PlayerPack& pack, GpuBasisFormat format);

double modelledFrameMs(const DeviceClass& device, size_t bytesPerFrame);

} // namespace eigenpack
