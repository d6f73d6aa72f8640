// The OpenVDB reader: input = the .vdb file. Built only with OpenVDB (EIGENPACK_HAVE_OPENVDB).
// The dense bound is lowered to 1 MiB (default 1 GiB) so that a grid the bound admits does not
// make each run slow (densifying 64 MiB per input ran at ~1 input/s); the bound's check is the
// same code either way.
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    writeFile(scratchDir() / "v.vdb", data, size);
    eigenpack::VolumeLoadOptions options;
    options.maxDenseBytes = size_t(1) << 20;
    expectErrorsOnly([&] { (void)eigenpack::loadOpenVdb(scratchDir() / "v.vdb", options); });
    return 0;
}
