#include "eigenpack/VolumeIo.h"

#include "eigenpack/Error.h"

namespace eigenpack {

Volume loadNrrd(const std::filesystem::path& path, const VolumeLoadOptions&) {
    throw Error(path, "NRRD loading is not implemented yet");
}

} // namespace eigenpack
