// The NRRD reader: input = the .nrrd file (attached data); an optional "\n--DATA--\n" splits off a
// detached data file written as data.raw beside it ("data file: data.raw" in the seeds).
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    const auto [header, detached] = splitAt(data, size, "\n--DATA--\n");
    writeFile(scratchDir() / "v.nrrd", header);
    writeFile(scratchDir() / "data.raw", detached);
    expectErrorsOnly([&] { (void)eigenpack::loadNrrd(scratchDir() / "v.nrrd"); });
    return 0;
}
