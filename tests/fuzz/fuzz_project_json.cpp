// Project documents (projectFromJson): any JSON text. A project that loads must save and load again
// to the same document (projectToJson o projectFromJson is the identity on what it accepts).
#include "FuzzSupport.h"
#include "eigenpack/pipeline/Project.h"

#include <cstdlib>
#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, false);
    if (j.is_discarded()) return 0;
    eigenpack::Project p;
    try {
        p = eigenpack::projectFromJson(j, "fuzz.project.json");
    } catch (const eigenpack::Error&) {
        return 0;
    }
    const nlohmann::json saved = eigenpack::projectToJson(p);
    // Loading what was saved must work and give the same document back.
    const nlohmann::json again =
        eigenpack::projectToJson(eigenpack::projectFromJson(saved, "fuzz.project.json"));
    if (again != saved) std::abort();
    return 0;
}
