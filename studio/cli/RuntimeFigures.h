// What a pack costs the runtime players (issue "Runtime players", item 6), for `info` and `eval`:
// bytes on disk, GPU memory the GL / WebGL player allocates, CPU memory it keeps, bytes read per
// frame, modelled frame times per device class (player/RuntimeEstimate.h: the same code that
// allocates), and -- on request -- the desktop player's measured frame time on this machine.
#pragma once

#include "eigenpack/player/RuntimeEstimate.h"

#include <cstddef>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <string>

namespace eigenpack::cli {

struct MeasuredPlayer {
    double frameMs = 0;       // mean wall time per frame over an orbit
    double reconstructMs = 0; // GPU reconstruction pass (timer queries)
    std::string renderer;     // GL_RENDERER
    int frames = 0;
};

struct RuntimeFigures {
    RuntimeEstimate estimate; // in the format the player picks (recommendedGpuFormat)
    RuntimeEstimate other;    // the other basis format, for comparison
    std::optional<MeasuredPlayer> measured;
    std::string measuredNote; // why there is no measurement, when there is none
};

// `measure`: run eigenpack-player --bench (found beside the CLI's build tree, under xvfb-run when
// there is no DISPLAY) on `packPath`.
RuntimeFigures runtimeFigures(std::span<const std::byte> packBytes, const std::filesystem::path& packPath,
                              bool measure);

std::string runtimeFiguresText(const RuntimeFigures& f);
nlohmann::json runtimeFiguresJson(const RuntimeFigures& f);

} // namespace eigenpack::cli
