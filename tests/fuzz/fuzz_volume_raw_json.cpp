// The raw + JSON sidecar reader: input = sidecar JSON, then "\n--DATA--\n", then the raw file's
// bytes (written as data.raw beside it; seeds name it in raw_file).
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    const auto [json, raw] = splitAt(data, size, "\n--DATA--\n");
    writeFile(scratchDir() / "v.json", json);
    writeFile(scratchDir() / "data.raw", raw);
    expectErrorsOnly([&] { (void)eigenpack::loadRawJson(scratchDir() / "v.json"); });
    return 0;
}
