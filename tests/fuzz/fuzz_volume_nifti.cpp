// The NIfTI reader: input = 1 byte choosing the name (bit 0: v.nii.gz, else v.nii; the reader
// detects gzip by content, the name only picks what the stem drops) + the file's bytes.
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    if (size < 1) return 0;
    const std::filesystem::path file = scratchDir() / ((data[0] & 1) ? "v.nii.gz" : "v.nii");
    writeFile(file, data + 1, size - 1);
    expectErrorsOnly([&] { (void)eigenpack::loadNifti(file); });
    return 0;
}
