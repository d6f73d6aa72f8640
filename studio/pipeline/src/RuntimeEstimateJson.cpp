#include "eigenpack/pipeline/RuntimeEstimateJson.h"

namespace eigenpack {

nlohmann::json runtimeEstimateJson(const RuntimeEstimate& e) {
    nlohmann::json j = {{"gpu_format", std::string(gpuBasisFormatName(e.format))},
                        {"file_bytes", e.fileBytes},
                        {"gpu_bytes", e.gpuBytes},
                        {"cpu_bytes", e.cpuBytes},
                        {"bytes_per_frame", e.bytesPerFrame},
                        {"memory_to_file", e.memoryRatio()}};
    nlohmann::json modelled = nlohmann::json::array();
    for (const ModelledFrame& m : e.modelled)
        modelled.push_back({{"device", m.device}, {"ms", m.ms}, {"fps", m.fps}});
    j["modelled"] = modelled;
    return j;
}

} // namespace eigenpack
