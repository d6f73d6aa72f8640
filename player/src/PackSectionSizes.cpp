// parsePack's second step: every section's size against the header's counts, before any value is
// read, and the value counts those sizes allow (the bounds the block records are checked against).
#include "PackSections.h"
#include "eigenpack/player/ScoreDecoding.h"
#include "eigenpack/player/StringCat.h"

#include <cmath>

namespace eigenpack::pack_sections {

template <class T>
void requireFinite(std::span<const T> values, const std::string& where, const std::string& sourceName) {
    for (size_t i = 0; i < values.size(); ++i)
        if (!std::isfinite(values[i]))
            fail(sourceName, cat(where, "value ", i, " is ", std::isnan(values[i]) ? "NaN" : "infinite",
                                 " (every stored number must be finite)"));
}
template void requireFinite<float>(std::span<const float>, const std::string&, const std::string&);
template void requireFinite<double>(std::span<const double>, const std::string&, const std::string&);

void checkDecodedSize(const PackSections& sections, uint64_t decoded, const std::string& what,
                      const std::string& sourceName) {
    if (decoded > sections.decodedBudget)
        fail(sourceName,
             cat(what, " decode to ", decoded, " values, more than ", kPackMaxDecodedValuesPerByte,
                 " per byte of the ", sections.decodedBudget / kPackMaxDecodedValuesPerByte,
                 "-byte pack allow (", sections.decodedBudget, "; docs/pack-format.md, decoded-size bound)"));
}

PackSections checkSectionSizes(const PackLayout& layout, const PackEncoding& encoding,
                               const std::string& sourceName) {
    const PackHeader& h = layout.header;
    const bool quantized = encoding.quantized, int8Basis = encoding.int8Basis;
    const bool compactBlocks = encoding.compactBlocks, codedMeans = encoding.codedMeans;
    const bool perChannel = encoding.perChannel;
    const uint64_t elementSize = encoding.elementSize;
    PackSections s;
    const PackSectionEntry& view = *(s.view = layout.find(kSectionView));
    const PackSectionEntry& block =
        *(s.block = layout.find(compactBlocks ? kSectionCompactBlock : kSectionBlock));
    const uint64_t recordSize = s.recordSize = compactBlocks ? kPackCompactRecordSize : kPackBlockRecordSize;
    const PackSectionEntry& mean = *(s.mean = layout.find(codedMeans ? kSectionQuantizedMean : kSectionMean));
    const PackSectionEntry& basis = *(s.basis = layout.find(kSectionBasis));
    const PackSectionEntry& score =
        *(s.score = layout.find(quantized ? kSectionQuantizedScore : kSectionScore));
    const PackSectionEntry& eigen = *(s.eigen = layout.find(kSectionEigen));

    if (view.size != uint64_t(h.viewCount) * 8)
        fail(sourceName, cat("section VIEW: ", view.size, " bytes, expected ", uint64_t(h.viewCount) * 8,
                             " for ", h.viewCount, " views"));
    if (block.size != uint64_t(h.blockCount) * recordSize)
        fail(sourceName,
             cat("section ", compactBlocks ? "CBLK" : "BLCK", ": ", block.size, " bytes, expected ",
                 uint64_t(h.blockCount) * recordSize, " for ", h.blockCount, " blocks"));
    if (compactBlocks &&
        uint64_t(h.blockCount) != uint64_t(h.gridColumns) * h.gridRows * (perChannel ? 4 : 1))
        fail(sourceName, cat("section CBLK: ", h.blockCount, " blocks, but compact records need one per cell",
                             perChannel ? " and channel" : "", " (",
                             uint64_t(h.gridColumns) * h.gridRows * (perChannel ? 4 : 1), ")"));
    uint64_t& scoreCount = s.scoreCount;
    if (!mulChecked(h.viewCount, h.scoresPerView, scoreCount) ||
        (!quantized && (score.size / 4 != scoreCount || score.size % 4 != 0)))
        fail(sourceName, cat("section SCOR: ", score.size, " bytes, expected ", h.viewCount, " views x ",
                             h.scoresPerView, " scores per view x 4 bytes"));
    if ((!codedMeans && mean.size % elementSize != 0) || (!int8Basis && basis.size % elementSize != 0))
        fail(sourceName, cat("section ", !codedMeans && mean.size % elementSize != 0 ? "MEAN" : "BASE",
                             ": size is not a multiple of the ", elementSize, "-byte storage type"));
    // Coded means: bounded by what a stream of the section's size can hold (checked exactly below).
    s.meanTotal = codedMeans ? kScoreMaxScoresPerByte * mean.size : mean.size / elementSize;
    // In int8-row packs BASE holds (4 + N) bytes per row, so its value count is only known after the
    // records; basisTotal then bounds the values by the bytes (each value takes at least one).
    s.basisTotal = int8Basis ? basis.size : basis.size / elementSize;
    const uint64_t eigenSize = s.eigenSize = packEigenValueSize(h.version); // f64 before v3, f32 from v3
    const uint64_t eigenPairsBytes = s.eigenPairsBytes = uint64_t(h.blockCount) * 2 * eigenSize;
    if (eigen.size < eigenPairsBytes || (eigen.size - eigenPairsBytes) % eigenSize != 0)
        fail(sourceName, cat("section EIGV: ", eigen.size, " bytes, expected ", eigenPairsBytes,
                             " bytes of energies plus ", eigenSize, " bytes per kept eigenvalue"));
    s.eigenTotal = (eigen.size - eigenPairsBytes) / eigenSize;

    // The decoded-size bound, before anything is allocated: the image (one reconstructed view),
    // then the scores (V x S < 2^64, checked above); the blocks' values are added record by record.
    const uint64_t pixels = uint64_t(h.imageWidth) * h.imageHeight; // <= 2^32
    if (pixels > kPackMaxPixelsPerByte * h.fileSize)
        fail(sourceName, cat("header: the ", h.imageWidth, "x", h.imageHeight, " image has ", pixels,
                             " pixels, more than ", kPackMaxPixelsPerByte, " per byte of the ", h.fileSize,
                             "-byte pack allow (docs/pack-format.md, decoded-size bound)"));
    s.decodedBudget = kPackMaxDecodedValuesPerByte * h.fileSize; // fileSize == the bytes in memory
    checkDecodedSize(s, scoreCount, cat(h.viewCount, " views x ", h.scoresPerView, " scores per view"),
                     sourceName);
    return s;
}

} // namespace eigenpack::pack_sections
