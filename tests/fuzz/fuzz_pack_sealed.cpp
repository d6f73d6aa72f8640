// parsePack after resealing: every CRC and the file size are fixed up first (PackReseal.h), so
// mutations of header fields, section sizes, block records and coded streams reach the decoders
// behind the integrity checks (the structure-aware variant of fuzz_pack_reader).
#include "FuzzSupport.h"
#include "PackReseal.h"
#include "eigenpack/player/PackReader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::vector<std::byte> bytes(reinterpret_cast<const std::byte*>(data),
                                 reinterpret_cast<const std::byte*>(data) + size);
    eigenpack::test::resealPack(bytes, eigenpack::test::ResealFileSize::FromBytes);
    eigenpack::fuzz::expectErrorsOnly([&] { eigenpack::parsePack(bytes, "fuzz.epk"); });
    return 0;
}
