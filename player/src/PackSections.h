// Internal to the pack reader (PackReader.cpp and the PackSection*.cpp decoders): what
// parsePack learns section by section, so each decoder is a function of its own. Not installed
// as API: the public entry points are in PackReader.h.
//
// parsePack runs, in this order (the order of the checks, hence which message a file with
// several faults gets, is part of the reader's behaviour):
//   checkPackHeader     header fields, and CBLK / QMEA against the version   PackSectionHeader.cpp
//   checkSectionSizes   each section's size against the header's counts       PackSectionSizes.cpp
//   decodeViewSection   VIEW, and VSET when there is one                      PackSectionView.cpp
//   decodeBlockSection  BLCK / CBLK records, with MEAN / BASE / EIGV values   PackSectionBlocks.cpp
//   finishValueSections QMEA or MEAN's total, coded BASE or its total, EIGV   PackSectionValues.cpp
//   decodeScoreSection  SCOR or QSCR                                          PackSectionScores.cpp
//   validatePackModel   the model's own consistency                           PackReader.cpp
#pragma once

#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>

namespace eigenpack {

// BASE of basisStorage 6 after the row steps (RowDecoding.cpp): u32 model count M (a multiple of
// kBasisTransformContexts, at most kBasisTransformMaxClasses of them), M models, one u8 class per
// row, one rANS stream. Decodes every row's coded values (rowLength[r] values, in planes of
// planeLength[r]) into out, checking that the stream holds exactly them and every |value| <=
// maxMagnitude (kBasisWideMaxMagnitude; twice that for basisStorage 8's channel differences);
// throws Error(sourceName, "section BASE: ...").
void decodeTransformRows(std::span<const std::byte> bytes, std::span<const uint32_t> rowLength,
                         std::span<const uint32_t> planeLength, std::span<int32_t> out,
                         const std::string& sourceName, int32_t maxMagnitude = kBasisWideMaxMagnitude);

} // namespace eigenpack

namespace eigenpack::pack_sections {

[[noreturn]] inline void fail(const std::string& source, const std::string& what) {
    throw Error(std::filesystem::path(source), what);
}

// a * b, or false when it does not fit in 64 bits.
inline bool mulChecked(uint64_t a, uint64_t b, uint64_t& out) {
    if (a != 0 && b > std::numeric_limits<uint64_t>::max() / a) return false;
    out = a * b;
    return true;
}

// Is [offset, offset + count) inside [0, total)? No overflow for any inputs.
inline bool rangeInside(uint64_t offset, uint64_t count, uint64_t total) {
    return offset <= total && count <= total - offset;
}

const char* kindName(BlockKind kind);

// How the header says the sections are stored (checkPackHeader).
struct PackEncoding {
    bool quantized = false;         // QSCR instead of SCOR
    bool wideBasis = false;         // basisStorage 5 or 7: coded rows of levels up to 2047
    bool alphaCoarseBasis = false;  // basisStorage 7: basisStorage 5 with coarse alpha values
    bool transformBasis = false;    // basisStorage 6 or 8: transform-coded rows
    bool transformChannels = false; // basisStorage 8: their channel levels differenced, no Hadamard
    bool codedBasis = false;        // basisStorage 4, 5, 6 or 7
    bool int8Basis = false;         // basisStorage 3, 4, 5 or 7: rows of levels times a scale
    bool compactBlocks = false;     // CBLK instead of BLCK
    bool codedMeans = false;        // QMEA instead of MEAN
    bool perChannel = false;
    StorageType storage = StorageType::Float32;
    uint64_t elementSize = 4; // bytes of one MEAN / BASE value in `storage`
};

// The sections parsePack reads and the value counts their sizes allow (checkSectionSizes).
struct PackSections {
    const PackSectionEntry* view = nullptr;
    const PackSectionEntry* block = nullptr; // BLCK or CBLK
    const PackSectionEntry* mean = nullptr;  // MEAN or QMEA
    const PackSectionEntry* basis = nullptr;
    const PackSectionEntry* score = nullptr; // SCOR or QSCR
    const PackSectionEntry* eigen = nullptr;
    uint64_t recordSize = 0;      // bytes of one block record
    uint64_t scoreCount = 0;      // views x scores per view
    uint64_t meanTotal = 0;       // mean values MEAN holds (QMEA: an upper bound)
    uint64_t basisTotal = 0;      // basis values BASE holds (int8 rows: bounded by its bytes)
    uint64_t eigenSize = 0;       // bytes of one EIGV value (f64 before v3, f32 from v3)
    uint64_t eigenPairsBytes = 0; // the energies' bytes at the start of EIGV
    uint64_t eigenTotal = 0;      // kept eigenvalues EIGV holds
    // The decoded-size bound (kPackMaxDecodedValuesPerByte x file bytes); the scores take
    // scoreCount of it, the blocks' means and basis values must fit in the rest.
    uint64_t decodedBudget = 0;
};

// Throws unless every value is finite: "<where>value i is NaN / Inf" (where ends in ": ").
template <class T>
void requireFinite(std::span<const T> values, const std::string& where, const std::string& sourceName);
extern template void requireFinite<float>(std::span<const float>, const std::string&, const std::string&);
extern template void requireFinite<double>(std::span<const double>, const std::string&, const std::string&);

// Throws unless `decoded` values fit the pack's decoded-size bound; `what` says what they are.
void checkDecodedSize(const PackSections& sections, uint64_t decoded, const std::string& what,
                      const std::string& sourceName);

// Running sums over the block records: values each section gives the blocks.
struct BlockCursors {
    uint64_t mean = 0, basis = 0, basisBytes = 0, eigen = 0;
};

PackEncoding checkPackHeader(const PackLayout& layout, const std::string& sourceName);
PackSections checkSectionSizes(const PackLayout& layout, const PackEncoding& encoding,
                               const std::string& sourceName);
void decodeViewSection(std::span<const std::byte> bytes, const PackLayout& layout,
                       const PackSections& sections, PackModel& model, const std::string& sourceName);
// The model's view layout against its directions (validatePackModel): an octahedral layout must
// come with exactly its grid's directions.
void checkViewLayout(const PackModel& model, const std::string& sourceName);
BlockCursors decodeBlockSection(std::span<const std::byte> bytes, const PackLayout& layout,
                                const PackEncoding& encoding, const PackSections& sections, PackModel& model,
                                const std::string& sourceName);
void finishValueSections(std::span<const std::byte> bytes, const PackEncoding& encoding,
                         const PackSections& sections, const BlockCursors& cursors, PackModel& model,
                         const std::string& sourceName);
void decodeScoreSection(std::span<const std::byte> bytes, const PackLayout& layout,
                        const PackEncoding& encoding, const PackSections& sections, PackModel& model,
                        const std::string& sourceName);

} // namespace eigenpack::pack_sections
