// Recomputes a pack's CRCs (every section inside the file, the table, the header) and its file
// size field, so mutated bytes get past the integrity checks and reach the section decoders
// (fuzz_pack_sealed). Also used by the seed generator's checks.
#pragma once

#include "eigenpack/player/PackFormat.h"

#include <cstddef>
#include <span>
#include <vector>

namespace eigenpack::fuzz {

inline void resealPack(std::vector<std::byte>& bytes) {
    if (bytes.size() < kPackHeaderSize) return;
    PackHeader h = decodePackHeader(bytes.data());
    h.fileSize = bytes.size();
    const uint64_t tableEnd = kPackHeaderSize + uint64_t(h.sectionCount) * kPackSectionEntrySize;
    if (tableEnd <= bytes.size()) {
        for (uint32_t i = 0; i < h.sectionCount; ++i) {
            std::byte* entryBytes = bytes.data() + kPackHeaderSize + uint64_t(i) * kPackSectionEntrySize;
            PackSectionEntry e = decodePackSectionEntry(entryBytes);
            if (e.offset <= bytes.size() && e.size <= bytes.size() - e.offset) {
                e.crc = crc32(std::span<const std::byte>(bytes.data() + e.offset, size_t(e.size)));
                encodePackSectionEntry(entryBytes, e);
            }
        }
        h.tableCrc = crc32(
            std::span<const std::byte>(bytes.data() + kPackHeaderSize, size_t(tableEnd - kPackHeaderSize)));
    }
    encodePackHeader(bytes.data(), h);
}

} // namespace eigenpack::fuzz
