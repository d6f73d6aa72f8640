// Measurement helpers shared by `eigenpack bench` and the CUDA bench executable: a STREAM-like
// read bandwidth, backend frame rates, and one JSON object per result (the bench's --json form).
// These are for benchmarks only; no test times anything.
#pragma once

#include "eigenpack/player/ReconstructionBackend.h"
#include "eigenpack/player/RuntimePack.h"

#include <cstddef>
#include <string>

namespace eigenpack {

// Best-of-`repeats` read bandwidth in bytes/s over a `bytes` buffer (should be >> LLC), split
// over `threads` threads (0: all cores), each summing its contiguous slice with 64-byte loads.
double measureReadBandwidth(int threads, size_t bytes, int repeats = 5);

struct SpeedResult {
    std::string backend; // "cpu-avx512", "opencl", "cuda", "torch-baddbmm", ...
    int width = 0, height = 0, cell = 0, k = 0;
    std::string storage; // "fp16" | "fp32"
    std::string output;  // "float" | "rgba8"
    int frames = 0;
    double fps = 0, msPerFrame = 0;
    size_t bytesPerFrame = 0; // basis + means + scores + block table
    double readBandwidth = 0; // bytes/s measured in the same run (the bound's denominator)
    double sameSizeBandwidth =
        0; // bytes/s re-reading a buffer of bytesPerFrame (same cache effects); 0: not measured
    double bandwidthFraction = 0; // (bytesPerFrame * fps) / readBandwidth
};

// Warms up, then times whole batches of frames until at least minSeconds have passed; fps is
// frames / seconds of the best batch (the machine is shared: the best batch is the least
// disturbed).
SpeedResult benchBackend(ReconstructionBackend& backend, const RuntimePack& pack, OutputFormat format,
                         double readBandwidth, double minSeconds);

std::string speedJson(const SpeedResult& r); // one line, no newline
std::string speedLine(const SpeedResult& r); // human-readable, one line

} // namespace eigenpack
