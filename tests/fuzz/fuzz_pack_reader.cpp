// parsePack on raw bytes: the integrity checks (magic, version, CRCs, sizes, placement) first.
#include "FuzzSupport.h"
#include "eigenpack/player/PackReader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    eigenpack::fuzz::expectErrorsOnly([&] {
        eigenpack::parsePack(std::span<const std::byte>(reinterpret_cast<const std::byte*>(data), size),
                             "fuzz.epk");
    });
    return 0;
}
