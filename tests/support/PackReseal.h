// Recomputes a pack's CRCs (every section inside the file, the table, the header) after its bytes
// were edited, so the structural checks behind the CRCs can be reached: the unit tests of the
// reader (their edits keep the header's file size, which the reader checks too) and the fuzz
// harnesses (fuzz_pack_sealed and others: mutated bytes reach the section decoders; they also set
// the file size to the bytes').
#pragma once

#include "eigenpack/player/PackFormat.h"

#include <cstddef>
#include <span>
#include <vector>

namespace eigenpack::test {

enum class ResealFileSize { Keep, FromBytes };

inline void resealPack(std::vector<std::byte>& bytes, ResealFileSize fileSize = ResealFileSize::Keep) {
    if (bytes.size() < kPackHeaderSize) return;
    PackHeader h = decodePackHeader(bytes.data());
    if (fileSize == ResealFileSize::FromBytes) h.fileSize = bytes.size();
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

} // namespace eigenpack::test
