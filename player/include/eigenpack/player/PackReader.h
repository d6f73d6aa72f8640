// The pack reader: bytes -> PackModel, with full validation. Part of the player library (standard
// library only), so a game engine can vendor it.
//
// Every check that can fail on hostile input throws eigenpack::Error "<sourceName>: <what>", and
// <what> names the part of the file at fault ("header: ...", "section table: ...",
// "section BASE: checksum mismatch", "section BLCK: block 3: ..."). Every offset and size read
// from the file is checked with overflow-safe arithmetic before it is used; the decoded model's
// size is bounded by a small multiple of the file size (kPackMaxDecodedValuesPerByte), checked
// before anything is allocated for it; every float and double read must be finite.
#pragma once

#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

// The decoded-size bound (docs/pack-format.md, "Decoded-size bound"): the values a pack decodes
// to -- V x S scores and every block's means and basis values -- number at most
// kPackMaxDecodedValuesPerByte per byte of the file, and its image at most kPackMaxPixelsPerByte
// pixels per byte (what one reconstructed view takes). parsePack checks both before allocating.
// Real packs decode to about 4 values and 0.02 pixels per byte (docs/reliability.md).
inline constexpr uint64_t kPackMaxDecodedValuesPerByte = 64;
inline constexpr uint64_t kPackMaxPixelsPerByte = 256;
// The same two bounds as predicates, for the writer (PackWriter refuses what the reader would):
// `fileBytes` is the whole pack's size (< 2^56 in practice: no overflow).
constexpr bool packPixelsWithinBound(uint64_t pixels, uint64_t fileBytes) {
    return pixels <= kPackMaxPixelsPerByte * fileBytes;
}
constexpr bool packDecodedValuesWithinBound(uint64_t values, uint64_t fileBytes) {
    return values <= kPackMaxDecodedValuesPerByte * fileBytes;
}

// The header and section table of a pack, after the checks that need nothing else: magic,
// version, header CRC, file size, table CRC, section bounds/alignment/overlap, zero padding,
// section CRCs, required sections present once each.
struct PackLayout {
    PackHeader header;
    std::vector<PackSectionEntry> sections; // in file order (ascending offsets)

    // The entry with this id, or nullptr.
    const PackSectionEntry* find(uint32_t id) const;
};

PackLayout readPackLayout(std::span<const std::byte> bytes, const std::string& sourceName = "pack");

// Parses and validates a whole pack. Floats are decoded to float32; the model's storage keeps the
// file's storage type (so serializePack(parsePack(b)) == b).
PackModel parsePack(std::span<const std::byte> bytes, const std::string& sourceName = "pack");

// A pack read from a pipe or device (/dev/stdin) has no size to check in advance: at most this
// many bytes are read (docs/pack-format.md); regular files are sized by the file system.
inline constexpr uint64_t kPackMaxStreamBytes = uint64_t(1) << 30;

// A pack file's bytes, unparsed; errors carry the file name. A stream longer than maxStreamBytes
// is an Error ("more than N bytes, the stream cap").
std::vector<std::byte> readPackBytes(const std::filesystem::path& path,
                                     uint64_t maxStreamBytes = kPackMaxStreamBytes);

// Reads and parses a pack file; errors carry the file name.
PackModel readPack(const std::filesystem::path& path);

// Checks a model's internal consistency (sizes, enums, cell rectangles on the grid, channel mode,
// score offsets, no two blocks covering the same pixel channel). The writer calls it before
// serialising, the reader after decoding. Throws Error(sourceName, ...).
void validatePackModel(const PackModel& model, const std::string& sourceName);

} // namespace eigenpack
