#include "eigenpack/VolumeIo.h"

#include "eigenpack/Error.h"

namespace eigenpack {

Volume loadMetaImage(const std::filesystem::path& path, const VolumeLoadOptions&) {
    throw Error(path, "MetaImage loading is not implemented yet");
}

} // namespace eigenpack
