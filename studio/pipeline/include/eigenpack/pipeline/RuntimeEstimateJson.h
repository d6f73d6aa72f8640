// A RuntimeEstimate (player/RuntimeEstimate.h) as JSON: the one shape `eigenpack info` / `eval`
// --json and the studio's dump-state report it in (gpu_format, file_bytes, gpu_bytes, cpu_bytes,
// bytes_per_frame, memory_to_file, modelled [{device, ms, fps}]).
#pragma once

#include "eigenpack/player/RuntimeEstimate.h"

#include <nlohmann/json.hpp>

namespace eigenpack {

nlohmann::json runtimeEstimateJson(const RuntimeEstimate& estimate);

} // namespace eigenpack
