// parsePack's first step: the header's fields (CRC-valid, so only a faulty writer gets here) and
// which optional sections the version allows.
#include "PackSections.h"
#include "eigenpack/player/StringCat.h"

#include <climits>

namespace eigenpack::pack_sections {

const char* kindName(BlockKind kind) {
    switch (kind) {
    case BlockKind::Empty:
        return "Empty";
    case BlockKind::Constant:
        return "Constant";
    case BlockKind::Pca:
        return "Pca";
    }
    return "?";
}

PackEncoding checkPackHeader(const PackLayout& layout, const std::string& sourceName) {
    const PackHeader& h = layout.header;
    if (h.channelMode > uint8_t(ChannelMode::PerChannel))
        fail(sourceName, cat("header: unknown channel mode ", h.channelMode));
    if (h.storage > uint8_t(StorageType::Float16))
        fail(sourceName, cat("header: unknown storage type ", h.storage));
    PackEncoding e;
    const bool quantized = e.quantized = h.scoreStorage == kScoreStorageQuantizedRans;
    if (h.scoreStorage != kScoreStorageFloat32 && !(quantized && h.version >= 2))
        fail(sourceName, cat("header: score storage ", h.scoreStorage, " is not supported in version ",
                             h.version, " (0 float32; 2 quantised, from version 2)"));
    e.transformChannels = h.basisStorage == kBasisStorageTransformChannels;
    const bool transformBasis = e.transformBasis =
        h.basisStorage == kBasisStorageTransformCoded || e.transformChannels;
    const bool alphaCoarse = e.alphaCoarseBasis = h.basisStorage == kBasisStorageAlphaCoarse;
    const bool wideBasis = e.wideBasis = h.basisStorage == kBasisStorageWideCoded || alphaCoarse;
    const bool codedBasis = e.codedBasis =
        h.basisStorage == kBasisStorageInt8Coded || wideBasis || transformBasis;
    const bool int8Basis = e.int8Basis = h.basisStorage == kBasisStorageInt8Rows || codedBasis;
    if (h.basisStorage != kBasisStorageAsStorage && !(int8Basis && h.version >= (codedBasis ? 3u : 2u)))
        fail(sourceName,
             cat("header: basis storage ", h.basisStorage, " is not supported in version ", h.version,
                 " (0 as the storage type; 3 int8 rows, from version 2; 4 coded int8 rows, 5 coded "
                 "rows of levels up to 2047, 6 transform-coded rows, 7 coded rows with coarse alpha and 8 "
                 "transform-coded rows with channel differences, from version 3)"));
    if (h.imageWidth < 1 || h.imageWidth > kPackMaxImageSide || h.imageHeight < 1 ||
        h.imageHeight > kPackMaxImageSide)
        fail(sourceName, cat("header: image size ", h.imageWidth, "x", h.imageHeight, " outside [1, ",
                             kPackMaxImageSide, "]"));
    if (h.cellSize < 1 || h.cellSize > kPackMaxCellSize)
        fail(sourceName, cat("header: cell size ", h.cellSize, " outside [1, ", kPackMaxCellSize, "]"));
    if (transformBasis && h.cellSize > uint32_t(kBasisTransformMaxSide))
        fail(sourceName, cat("header: cell size ", h.cellSize, " is beyond transform-coded rows' ",
                             kBasisTransformMaxSide, " (basis storage 6 or 8)"));
    const uint32_t columns = (h.imageWidth + h.cellSize - 1) / h.cellSize;
    const uint32_t rows = (h.imageHeight + h.cellSize - 1) / h.cellSize;
    if (h.gridColumns != columns || h.gridRows != rows)
        fail(sourceName,
             cat("header: grid ", h.gridColumns, "x", h.gridRows, " does not match image ", h.imageWidth, "x",
                 h.imageHeight, " with cell size ", h.cellSize, " (expected ", columns, "x", rows, ")"));
    if (h.viewCount > uint32_t(INT_MAX))
        fail(sourceName, cat("header: view count ", h.viewCount, " too large"));

    e.storage = StorageType(h.storage);
    e.elementSize = e.storage == StorageType::Float16 ? 2 : 4;
    e.compactBlocks = layout.find(kSectionCompactBlock) != nullptr;
    if (e.compactBlocks && h.version < 3)
        fail(sourceName, cat("section CBLK: compact block records are not supported in version ", h.version,
                             " (from version 3)"));
    e.codedMeans = layout.find(kSectionQuantizedMean) != nullptr;
    if (e.codedMeans && h.version < 3)
        fail(sourceName,
             cat("section QMEA: coded means are not supported in version ", h.version, " (from version 3)"));
    e.perChannel = h.channelMode == uint8_t(ChannelMode::PerChannel);
    return e;
}

} // namespace eigenpack::pack_sections
