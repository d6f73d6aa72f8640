// The MetaImage reader: input = the .mha file (ElementDataFile = LOCAL); an optional
// "\n--DATA--\n" splits off a detached data file written as data.raw beside it.
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    const auto [header, detached] = splitAt(data, size, "\n--DATA--\n");
    writeFile(scratchDir() / "v.mha", header);
    writeFile(scratchDir() / "data.raw", detached);
    expectErrorsOnly([&] { (void)eigenpack::loadMetaImage(scratchDir() / "v.mha"); });
    return 0;
}
