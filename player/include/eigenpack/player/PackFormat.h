// Pack format (versions 1, 2 and 3): the definitions shared by the writer (core's PackWriter) and
// the reader (PackReader). The byte layout is described in docs/pack-format.md; this header is its
// single source in code.
//
// Vendoring: this header is part of the player library (player/, target eigenpack_player), which
// depends on the C++20 standard library only; an engine copies or adds the whole player/ folder
// (docs/player.md).
//
// Everything is little-endian and every section starts on a 64-byte boundary. Values are
// encoded/decoded byte by byte (storeLe*/loadLe*), never by casting file bytes to structs, so
// the layout does not depend on the host's endianness, alignment or struct padding.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

// "EPCK" as the first four bytes of the file.
inline constexpr std::array<char, 4> kPackMagic = {'E', 'P', 'C', 'K'};

// Bump kPackFormatVersion whenever a v1 reader could misread a new file: a header field, a
// section's layout, a record's layout or an enum value changes meaning. Adding a new optional
// section does NOT need a bump (readers skip unknown sections after checking their CRC). Record
// every version in docs/pack-format.md "Version history" and keep the reader accepting the old
// ones it can still read (list them in kPackSupportedVersions).
// v2: quantised, entropy-coded scores (scoreStorage 2, section QSCR instead of SCOR) and int8
// basis rows (basisStorage 3). v3: coded int8 basis rows (basisStorage 4), QSCR score contexts
// and float32 EIGV values; a v2 reader refuses v3 files by their version.
inline constexpr uint32_t kPackFormatVersion = 3;
inline constexpr std::array<uint32_t, 3> kPackSupportedVersions = {1, 2, 3};
// Header scoreStorage values: 0 float32 (SCOR), 2 quantised + rANS (QSCR, v2 only).
inline constexpr uint8_t kScoreStorageFloat32 = 0;
inline constexpr uint8_t kScoreStorageQuantizedRans = 2;
// Header basisStorage values (v2, 4 from v3): 0 BASE in the header's storage type; 3 BASE rows as a float32
// scale followed by the row's values as int8 (value = int8 * scale), MEAN keeping `storage`.
// 4: the same int8 rows, entropy coded (all scales, then one rANS stream of the values; the
// writer picks it over 3 when it is smaller). 5 (v3): the same layout as 4 with |value| up to
// kBasisWideMaxMagnitude, for rows finer than max |row| / 127 (a fp16 runtime basis holds
// 11 significant bits, so 2047 levels are all a player can use).
inline constexpr uint8_t kBasisStorageAsStorage = 0;
inline constexpr uint8_t kBasisStorageInt8Rows = 3;
inline constexpr uint8_t kBasisStorageInt8Coded = 4;
inline constexpr uint8_t kBasisStorageWideCoded = 5;
inline constexpr int32_t kBasisInt8MaxMagnitude = 127;
inline constexpr int32_t kBasisWideMaxMagnitude = 2047;
// 6 (v3, added 2026-12-23): transform-coded rows. Each basis row is coded as the integer levels
// of its 2-D DCT-II over the cell (per channel; joint RGBA rows first through a 4-point Hadamard
// across the channels), levels up to kBasisWideMaxMagnitude times one float32 step per row,
// rANS-coded with contexts (BasisTransformer below, docs/pack-format.md). Cells of at most
// kBasisTransformMaxSide pixels a side.
inline constexpr uint8_t kBasisStorageTransformCoded = 6;
inline constexpr int32_t kBasisTransformMaxSide = 64;
// 8 (v3, added 2026-12-24): transform-coded rows without the Hadamard. Every channel plane of a
// row is its channel's own 2-D DCT-II, rounded to levels up to kBasisWideMaxMagnitude as in 6, and
// a joint RGBA row codes its channel levels differenced: plane 0 the R levels, plane 1 G - R,
// plane 2 B - G, plane 3 the A levels (coded values up to 2 kBasisWideMaxMagnitude). The layout
// of the section is 6's. The channels of an eigen-image are strongly correlated, so G - R and
// B - G are mostly zero; and a row whose alpha is zero (RGB-only packs, alpha dropped) codes a
// zero alpha plane and spends its rounding error on RGB alone, where the Hadamard spreads the
// RGB energy over all four planes (docs/spatial-coding.md, "Channel differences").
inline constexpr uint8_t kBasisStorageTransformChannels = 8;
// The largest coded value of a transform-coded row: a channel level (6), or the difference of two (8).
inline constexpr int32_t basisTransformCodedMax(bool channelDifferences) {
    return channelDifferences ? 2 * kBasisWideMaxMagnitude : kBasisWideMaxMagnitude;
}
// The coefficient models: kBasisTransformContexts per row class, at most kBasisTransformMaxClasses classes.
inline constexpr int kBasisTransformContexts = 8;
inline constexpr int kBasisTransformMaxClasses = 32;
// Fractional bits of the decoder's integer cosine matrices.
inline constexpr int kBasisTransformFixedBits = 20;
// The context of a coefficient at scan index s of its plane from the two levels before it in the
// same plane (0 where there are none): 7 for the first (DC) coefficient, else a bucket of
// 2 |previous| + |beforePrevious|: 0, 1, 2, 3-4, 5-8, 9-16, > 16 -> 0..6.
inline int basisTransformContext(int32_t previous, int32_t beforePrevious, uint32_t s) {
    if (s == 0) return kBasisTransformContexts - 1;
    const int64_t a = 2 * int64_t(previous < 0 ? -int64_t(previous) : previous) +
                      (beforePrevious < 0 ? -int64_t(beforePrevious) : beforePrevious);
    return a <= 2 ? int(a) : a <= 4 ? 3 : a <= 8 ? 4 : a <= 16 ? 5 : 6;
}
// A basis value's integer level at a row scale (0 for scale 0), rounded and clamped to
// ±kBasisWideMaxMagnitude; the stored value is level * scale.
inline int32_t basisLevel(double value, double scale) {
    if (!(scale > 0)) return 0;
    const double q = std::nearbyint(value / scale);
    return int32_t(std::clamp(q, -double(kBasisWideMaxMagnitude), double(kBasisWideMaxMagnitude)));
}
// 7 (v3, added 2026-12-24): coarse alpha rows. basisStorage 5's rows, where the alpha values of
// every joint RGBA row (value i of a 4-channel block's row with i % 4 == 3) are coded F times
// coarser than the row's RGB values: the stored level a gives the value float(F * a) * scale, so
// a reader's basis is still integer levels (up to 2048) times the row's scale. F (2, 4 or 8) is
// one u32 at the section's start, and |a| <= basisAlphaMaxLevel(F) = 2048 / F (a value at the
// row's peak, 2047 levels, rounds to 2048 / F without clamping). Alpha modelled apart (core/AlphaSplit.h) is
// only as exact as the RGB scores explain it, far coarser than the RGB rows' rounding, so its row values need
// not be as fine (docs/compression.md, "Coarse alpha rows").
inline constexpr uint8_t kBasisStorageAlphaCoarse = 7;
inline bool basisAlphaFactorValid(uint32_t f) {
    return f == 2 || f == 4 || f == 8;
}
// The largest stored alpha level at factor f > 1.
inline int32_t basisAlphaMaxLevel(uint32_t f) {
    return (kBasisWideMaxMagnitude + 1) / int32_t(f < 1 ? 1 : f);
}
// An alpha basis value's level at factor f (1: basisLevel): f times its stored level, the
// stored level rounded at f * scale and clamped to ±basisAlphaMaxLevel(f).
inline int32_t basisAlphaLevel(double value, double scale, uint32_t f) {
    if (f <= 1) return basisLevel(value, scale);
    if (!(scale > 0)) return 0;
    const double limit = double(basisAlphaMaxLevel(f));
    const double q = std::nearbyint(value / (scale * double(f)));
    return int32_t(f) * int32_t(std::clamp(q, -limit, limit));
}

inline constexpr uint64_t kPackAlignment = 64;  // every section offset is a multiple of this
inline constexpr uint64_t kPackHeaderSize = 64; // bytes [0, 64)
inline constexpr uint64_t kPackSectionEntrySize = 32;
inline constexpr uint64_t kPackBlockRecordSize = 64;
// Limits that keep every size computation far from overflow (a cell's value count fits in 32
// bits, a grid's cell count in an int).
inline constexpr uint32_t kPackMaxImageSide = 65536;
inline constexpr uint32_t kPackMaxCellSize = 4096;

// Section ids: four ASCII characters, stored as they read ("VIEW" = bytes 'V','I','E','W').
constexpr uint32_t packFourCc(const char (&s)[5]) {
    return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
           uint32_t(uint8_t(s[3])) << 24;
}
inline std::string packFourCcName(uint32_t id) {
    std::string s;
    for (int i = 0; i < 4; ++i) {
        char c = char((id >> (8 * i)) & 0xffu);
        s.push_back(c >= 0x20 && c < 0x7f ? c : '?');
    }
    return s;
}
inline constexpr uint32_t kSectionView = packFourCc("VIEW");  // (azimuth, elevation) float32 per view
inline constexpr uint32_t kSectionBlock = packFourCc("BLCK"); // one PackBlockRecord per block
inline constexpr uint32_t kSectionMean = packFourCc("MEAN");  // means, storage type
inline constexpr uint32_t kSectionBasis = packFourCc("BASE"); // bases, storage type
inline constexpr uint32_t kSectionScore = packFourCc("SCOR"); // scores, always float32, view-major
inline constexpr uint32_t kSectionEigen = packFourCc("EIGV"); // energies + eigenvalues, float64
inline constexpr uint32_t kSectionQuantizedScore = packFourCc("QSCR"); // v2: quantised, rANS-coded scores
inline constexpr uint32_t kSectionQuantizedMean =
    packFourCc("QMEA"); // v3: quantised, coded means (instead of MEAN)
inline constexpr uint32_t kSectionCompactBlock =
    packFourCc("CBLK"); // v3: compact block records (instead of BLCK)
// Optional (readers without it skip it; no version bump): the view set's layout when it is
// octahedral or hemi-octahedral. 8 bytes: u32 layout (1 octahedral, 2 hemi-octahedral:
// ViewLayout), u32 side N; VIEW then holds the N x N grid's directions, row-major. The writer
// emits it after the required sections, only for those layouts.
inline constexpr uint32_t kSectionViewSet = packFourCc("VSET");
inline constexpr uint64_t kPackViewSetSize = 8;
// The order the writer emits them in (readers require all six, in any order): v1 / float scores,
// and v2 with quantised scores; from v3 CBLK may stand in BLCK's place and QMEA in MEAN's.
inline constexpr std::array<uint32_t, 6> kPackSections = {kSectionView,  kSectionBlock, kSectionMean,
                                                          kSectionBasis, kSectionScore, kSectionEigen};
inline constexpr std::array<uint32_t, 6> kPackSectionsQuantized = {
    kSectionView, kSectionBlock, kSectionMean, kSectionBasis, kSectionQuantizedScore, kSectionEigen};

// ---- little-endian byte access ----------------------------------------------------------------

inline void storeLe16(std::byte* p, uint16_t v) {
    p[0] = std::byte(v & 0xffu);
    p[1] = std::byte(v >> 8);
}
inline void storeLe32(std::byte* p, uint32_t v) {
    for (int i = 0; i < 4; ++i)
        p[i] = std::byte((v >> (8 * i)) & 0xffu);
}
inline void storeLe64(std::byte* p, uint64_t v) {
    for (int i = 0; i < 8; ++i)
        p[i] = std::byte((v >> (8 * i)) & 0xffu);
}
inline uint16_t loadLe16(const std::byte* p) {
    return uint16_t(uint16_t(p[0]) | uint16_t(p[1]) << 8);
}
inline uint32_t loadLe32(const std::byte* p) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
        v |= uint32_t(p[i]) << (8 * i);
    return v;
}
inline uint64_t loadLe64(const std::byte* p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
        v |= uint64_t(p[i]) << (8 * i);
    return v;
}
inline void storeLeF32(std::byte* p, float v) {
    storeLe32(p, std::bit_cast<uint32_t>(v));
}
inline void storeLeF64(std::byte* p, double v) {
    storeLe64(p, std::bit_cast<uint64_t>(v));
}
inline float loadLeF32(const std::byte* p) {
    return std::bit_cast<float>(loadLe32(p));
}
inline double loadLeF64(const std::byte* p) {
    return std::bit_cast<double>(loadLe64(p));
}

// Rounds v up to a multiple of kPackAlignment. Callers keep v below 2^63.
constexpr uint64_t packAlignUp(uint64_t v) {
    return (v + kPackAlignment - 1) / kPackAlignment * kPackAlignment;
}

// ---- CRC-32 -----------------------------------------------------------------------------------

// CRC-32 as in zlib/PNG/Ethernet (IEEE 802.3: reflected polynomial 0xEDB88320, initial value and
// final xor 0xFFFFFFFF); crc32("123456789") = 0xCBF43926. Table-driven, one byte per step.
constexpr std::array<uint32_t, 256> makeCrc32Table() {
    std::array<uint32_t, 256> table{};
    for (uint32_t n = 0; n < 256; ++n) {
        uint32_t c = n;
        for (int k = 0; k < 8; ++k)
            c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[n] = c;
    }
    return table;
}
inline constexpr std::array<uint32_t, 256> kCrc32Table = makeCrc32Table();

inline uint32_t crc32(std::span<const std::byte> bytes) {
    uint32_t c = 0xFFFFFFFFu;
    for (std::byte b : bytes)
        c = kCrc32Table[(c ^ uint32_t(b)) & 0xffu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

// ---- header (64 bytes at offset 0) --------------------------------------------------------------

// Decoded header. Byte offsets: magic 0, version 4, fileSize 8, sectionCount 16, imageWidth 20,
// imageHeight 24, cellSize 28, gridColumns 32, gridRows 36, viewCount 40, blockCount 44,
// scoresPerView 48, channelMode 52 (u8), storage 53 (u8), scoreStorage 54 (u8), basisStorage 55
// (u8; v1: reserved, 0), tableCrc 56 (CRC-32 of the section table), headerCrc 60 (CRC-32 of bytes [0, 60)).
struct PackHeader {
    uint32_t version = kPackFormatVersion;
    uint64_t fileSize = 0;
    uint32_t sectionCount = 0;
    uint32_t imageWidth = 0, imageHeight = 0;
    uint32_t cellSize = 0;
    uint32_t gridColumns = 0, gridRows = 0;
    uint32_t viewCount = 0;
    uint32_t blockCount = 0;
    uint32_t scoresPerView = 0;
    uint8_t channelMode = 0;  // ChannelMode
    uint8_t storage = 0;      // StorageType of MEAN and BASE
    uint8_t scoreStorage = 0; // kScoreStorageFloat32 (SCOR) or, v2 only, kScoreStorageQuantizedRans (QSCR)
    uint8_t basisStorage = 0; // v2: kBasisStorageAsStorage or kBasisStorageInt8Rows (v1: reserved, 0)
    uint32_t tableCrc = 0;
    uint32_t headerCrc = 0;
};
inline constexpr uint64_t kPackHeaderCrcOffset = 60;

// Writes the header to p[0, 64); headerCrc is computed here (h.headerCrc is ignored).
inline void encodePackHeader(std::byte* p, const PackHeader& h) {
    for (int i = 0; i < 4; ++i)
        p[i] = std::byte(kPackMagic[size_t(i)]);
    storeLe32(p + 4, h.version);
    storeLe64(p + 8, h.fileSize);
    storeLe32(p + 16, h.sectionCount);
    storeLe32(p + 20, h.imageWidth);
    storeLe32(p + 24, h.imageHeight);
    storeLe32(p + 28, h.cellSize);
    storeLe32(p + 32, h.gridColumns);
    storeLe32(p + 36, h.gridRows);
    storeLe32(p + 40, h.viewCount);
    storeLe32(p + 44, h.blockCount);
    storeLe32(p + 48, h.scoresPerView);
    p[52] = std::byte(h.channelMode);
    p[53] = std::byte(h.storage);
    p[54] = std::byte(h.scoreStorage);
    p[55] = std::byte(h.basisStorage);
    storeLe32(p + 56, h.tableCrc);
    storeLe32(p + 60, crc32(std::span<const std::byte>(p, kPackHeaderCrcOffset)));
}
// Reads p[0, 64) (magic is checked by the caller).
inline PackHeader decodePackHeader(const std::byte* p) {
    PackHeader h;
    h.version = loadLe32(p + 4);
    h.fileSize = loadLe64(p + 8);
    h.sectionCount = loadLe32(p + 16);
    h.imageWidth = loadLe32(p + 20);
    h.imageHeight = loadLe32(p + 24);
    h.cellSize = loadLe32(p + 28);
    h.gridColumns = loadLe32(p + 32);
    h.gridRows = loadLe32(p + 36);
    h.viewCount = loadLe32(p + 40);
    h.blockCount = loadLe32(p + 44);
    h.scoresPerView = loadLe32(p + 48);
    h.channelMode = uint8_t(p[52]);
    h.storage = uint8_t(p[53]);
    h.scoreStorage = uint8_t(p[54]);
    h.basisStorage = uint8_t(p[55]);
    h.tableCrc = loadLe32(p + 56);
    h.headerCrc = loadLe32(p + 60);
    return h;
}

// ---- section table (sectionCount entries of 32 bytes at offset 64) ------------------------------

// Byte offsets in an entry: id 0, reserved 4 (0), offset 8, size 16, crc 24 (CRC-32 of the
// section's `size` bytes; padding is not included), reserved 28 (0).
struct PackSectionEntry {
    uint32_t id = 0;
    uint64_t offset = 0; // from the start of the file, multiple of kPackAlignment
    uint64_t size = 0;   // bytes, without the zero padding up to the next section
    uint32_t crc = 0;
    uint32_t reserved0 = 0, reserved1 = 0;
};
inline void encodePackSectionEntry(std::byte* p, const PackSectionEntry& e) {
    storeLe32(p, e.id);
    storeLe32(p + 4, e.reserved0);
    storeLe64(p + 8, e.offset);
    storeLe64(p + 16, e.size);
    storeLe32(p + 24, e.crc);
    storeLe32(p + 28, e.reserved1);
}
inline PackSectionEntry decodePackSectionEntry(const std::byte* p) {
    PackSectionEntry e;
    e.id = loadLe32(p);
    e.reserved0 = loadLe32(p + 4);
    e.offset = loadLe64(p + 8);
    e.size = loadLe64(p + 16);
    e.crc = loadLe32(p + 24);
    e.reserved1 = loadLe32(p + 28);
    return e;
}

// ---- BLCK record (64 bytes per block) -----------------------------------------------------------

// Offsets count elements (values), not bytes, so they do not depend on the storage type:
// the block's mean is MEAN[meanOffset, meanOffset + valueCount) (none for Empty blocks), its basis
// BASE[basisOffset, basisOffset + k * valueCount) component-major, its scores in view v
// SCOR[v * scoresPerView + scoreOffset, ... + k), its eigenvalues EIGV eigenvalue array
// [eigenOffset, eigenOffset + k). v1 stores blocks contiguously in block order, so the offsets
// are running sums; readers check that (it bounds the decoded size by the file size).
// Byte offsets: cell 0, x 4, y 8, width 12, height 16, firstChannel 20 (u8), channelCount 21 (u8),
// kind 22 (u8), reserved 23 (u8), k 24, valueCount 28, meanOffset 32 (u64), basisOffset 40 (u64),
// scoreOffset 48, reserved 52, eigenOffset 56 (u64).
struct PackBlockRecord {
    uint32_t cell = 0, x = 0, y = 0, width = 0, height = 0;
    uint8_t firstChannel = 0, channelCount = 0, kind = 0, reserved0 = 0;
    uint32_t k = 0;
    uint32_t valueCount = 0;
    uint64_t meanOffset = 0;
    uint64_t basisOffset = 0;
    uint32_t scoreOffset = 0;
    uint32_t reserved1 = 0;
    uint64_t eigenOffset = 0;
};
inline void encodePackBlockRecord(std::byte* p, const PackBlockRecord& r) {
    storeLe32(p, r.cell);
    storeLe32(p + 4, r.x);
    storeLe32(p + 8, r.y);
    storeLe32(p + 12, r.width);
    storeLe32(p + 16, r.height);
    p[20] = std::byte(r.firstChannel);
    p[21] = std::byte(r.channelCount);
    p[22] = std::byte(r.kind);
    p[23] = std::byte(r.reserved0);
    storeLe32(p + 24, r.k);
    storeLe32(p + 28, r.valueCount);
    storeLe64(p + 32, r.meanOffset);
    storeLe64(p + 40, r.basisOffset);
    storeLe32(p + 48, r.scoreOffset);
    storeLe32(p + 52, r.reserved1);
    storeLe64(p + 56, r.eigenOffset);
}
// v3 compact records (section CBLK): when block b is cell b (joint RGBA) or cell b / 4, channel
// b % 4 (per channel), with the grid's (clipped) rectangle, and every offset is the running sum
// of the blocks before, a record stores only kind (u8) and k (u16); this is the full record
// those imply. The caller checks b < cells (x 4 per channel) first.
inline constexpr uint64_t kPackCompactRecordSize = 3;
inline PackBlockRecord compactBlockRecord(uint32_t imageWidth, uint32_t imageHeight, uint32_t cellSize,
                                          bool perChannel, uint32_t b, uint8_t kind, uint32_t k,
                                          uint64_t meanOffset, uint64_t basisOffset, uint32_t scoreOffset,
                                          uint64_t eigenOffset) {
    const uint32_t columns = (imageWidth + cellSize - 1) / cellSize;
    PackBlockRecord r;
    r.cell = perChannel ? b / 4 : b;
    r.x = (r.cell % columns) * cellSize;
    r.y = (r.cell / columns) * cellSize;
    r.width = std::min(cellSize, imageWidth - r.x);
    r.height = std::min(cellSize, imageHeight - r.y);
    r.firstChannel = uint8_t(perChannel ? b % 4 : 0);
    r.channelCount = uint8_t(perChannel ? 1 : 4);
    r.kind = kind;
    r.k = k;
    r.valueCount = r.width * r.height * r.channelCount;
    r.meanOffset = meanOffset;
    r.basisOffset = basisOffset;
    r.scoreOffset = scoreOffset;
    r.eigenOffset = eigenOffset;
    return r;
}

// The bytes of a compact record: kind (u8), k (u16, < 2^16 where packUsesCompactBlocks holds).
inline void encodePackCompactRecord(std::byte* p, const PackBlockRecord& r) {
    p[0] = std::byte(r.kind);
    storeLe16(p + 1, uint16_t(r.k));
}
// A compact record's full record at block b, its offsets the running sums so far (see
// compactBlockRecord).
inline PackBlockRecord decodePackCompactRecord(const std::byte* p, uint32_t imageWidth, uint32_t imageHeight,
                                               uint32_t cellSize, bool perChannel, uint32_t b,
                                               uint64_t meanOffset, uint64_t basisOffset,
                                               uint32_t scoreOffset, uint64_t eigenOffset) {
    return compactBlockRecord(imageWidth, imageHeight, cellSize, perChannel, b, uint8_t(p[0]),
                              loadLe16(p + 1), meanOffset, basisOffset, scoreOffset, eigenOffset);
}

inline PackBlockRecord decodePackBlockRecord(const std::byte* p) {
    PackBlockRecord r;
    r.cell = loadLe32(p);
    r.x = loadLe32(p + 4);
    r.y = loadLe32(p + 8);
    r.width = loadLe32(p + 12);
    r.height = loadLe32(p + 16);
    r.firstChannel = uint8_t(p[20]);
    r.channelCount = uint8_t(p[21]);
    r.kind = uint8_t(p[22]);
    r.reserved0 = uint8_t(p[23]);
    r.k = loadLe32(p + 24);
    r.valueCount = loadLe32(p + 28);
    r.meanOffset = loadLe64(p + 32);
    r.basisOffset = loadLe64(p + 40);
    r.scoreOffset = loadLe32(p + 48);
    r.reserved1 = loadLe32(p + 52);
    r.eigenOffset = loadLe64(p + 56);
    return r;
}

// EIGV layout: blockCount pairs (discardedEnergy, totalEnergy), then the kept eigenvalues of all
// blocks concatenated (block b's at eigenOffset); float64 in v1/v2 files, float32 from v3.
// EIGV values: f64 in v1 and v2 files, f32 from v3 (estimates and re-budgets need no more).
inline constexpr uint64_t packEigenValueSize(uint32_t version) {
    return version >= 3 ? 4 : 8;
}
inline constexpr uint64_t kPackEigenValueSize = 4; // what the writer writes (kPackFormatVersion)
inline constexpr uint64_t kPackEigenPairSize = 2 * kPackEigenValueSize;

// Transform-coded basis rows (basisStorage 6) of one cell shape: width x height pixels of
// `channels` interleaved channels (1, or 4 for joint RGBA). A row's levels are `channels` planes
// of width x height coefficients each, every plane in scan order (scan()). Plane p, coefficient
// (u, v) (u horizontal frequency < width, v vertical < height) is the DCT-II coefficient of the
// row's channel p (joint RGBA: of Hadamard plane p, (1/2) sum_c (-1)^popcount(c & p) channel c).
// The decoder is exact integer arithmetic, so every machine gets the same floats:
//   t[v][x] = sum_u Cw[x][u] q[v][u],  a[y][x] = sum_v Ch[y][v] t[v][x]    (int64)
//   joint RGBA: a_c = sum_p (-1)^popcount(c & p) a_p;  value = float(double(a) * (scale * 2^-s))
// with Cn[x][u] = round(2^20 c_u cos(pi (2x + 1) u / 2n)), c_0 = sqrt(1/n), c_u = sqrt(2/n), and
// s = 40 (41 with the Hadamard's 1/2). Built in the player (RowDecoding.cpp).
// channelDifferences (basisStorage 8): no Hadamard; a joint RGBA row's coded planes are the channel
// levels differenced (R, G - R, B - G, A), undone before the same per-plane inverse with s = 40.
class BasisTransformer {
  public:
    // Throws std::invalid_argument unless 1 <= width, height <= kBasisTransformMaxSide and
    // channels is 1..4.
    BasisTransformer(int width, int height, int channels, bool channelDifferences = false);
    int width() const { return mWidth; }
    int height() const { return mHeight; }
    int channels() const { return mChannels; }
    bool channelDifferences() const { return mDifferences; }
    // The channels mixed by the 4-point Hadamard (joint RGBA rows of basisStorage 6).
    bool hadamard() const { return mChannels == 4 && !mDifferences; }
    // Channel levels (plane-major, as the DCT of each plane gives them) -> the coded values, in
    // place: identity unless channelDifferences. And back (throws Error for a channel level
    // beyond kBasisWideMaxMagnitude).
    void differenceChannels(std::span<int32_t> levels) const;
    void undifferenceChannels(std::span<int32_t> levels) const;
    size_t planeSize() const { return size_t(mWidth) * size_t(mHeight); }
    size_t valueCount() const { return planeSize() * size_t(mChannels); }
    // Scan index -> position v * width + u in a plane: anti-diagonals d = u + v in increasing
    // order, v increasing along each.
    const std::vector<uint32_t>& scan() const { return mScan; }
    // The cosine matrix of side n (width or height), entry [x * n + u].
    const std::vector<int64_t>& matrix(bool vertical) const { return vertical ? mCh : mCw; }
    // levels: valueCount() levels (|level| <= kBasisWideMaxMagnitude), out: valueCount() values.
    void inverse(std::span<const int32_t> levels, float scale, std::span<float> out) const;

  private:
    int mWidth, mHeight, mChannels;
    bool mDifferences;
    std::vector<uint32_t> mScan;
    std::vector<int64_t> mCw, mCh;
    std::vector<int64_t> mCwT; // Cw transposed, [u * width + x]
};

} // namespace eigenpack
