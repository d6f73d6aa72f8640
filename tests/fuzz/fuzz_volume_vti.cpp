// The VTK XML ImageData reader: input = the .vti file (ascii, base64 or appended data).
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    writeFile(scratchDir() / "v.vti", data, size);
    expectErrorsOnly([&] { (void)eigenpack::loadVti(scratchDir() / "v.vti"); });
    return 0;
}
