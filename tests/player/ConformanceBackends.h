// The reconstruction backends the conformance suite (Conformance_test.cpp) runs, one entry each.
// A new backend (the GL player's, a CUDA one) is one more entry in conformanceBackends()
// (ConformanceBackends.cpp), behind its build flag: an adapter to ReconstructionBackend and a
// reason it cannot run on this machine (no device, no display), which skips its cases.
#pragma once

#include "eigenpack/player/ReconstructionBackend.h"
#include "eigenpack/player/RuntimePack.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace eigenpack::test {

struct ConformanceBackend {
    std::string name; // test-name safe: letters, digits, '_'
    // "" when the backend runs here, else why not (the suite skips with it).
    std::function<std::string()> unavailable;
    // A backend reconstructing every view of `pack` (which outlives it).
    std::function<std::unique_ptr<ReconstructionBackend>(const RuntimePack& pack)> make;
    // false: the backend renders RGBA8 only (the GL player's output texture); its float output
    // is RGBA8 / 255 and only the RGBA8 comparison applies.
    bool floatOutput = true;
    // true: the backend keeps the basis in fp16 whatever the pack's runtime storage (GPU
    // textures), so the fp16 tolerances apply to every case.
    bool fp16Always = false;
    // > 0: the RGBA8 tolerance instead of the storage's (a lossy texture format).
    int rgba8Tolerance = 0;
};

const std::vector<ConformanceBackend>& conformanceBackends();

} // namespace eigenpack::test
