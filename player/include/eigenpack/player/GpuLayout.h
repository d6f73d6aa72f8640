// The GPU texture plan of a pack: which textures a GPU player (OpenGL 3.3, OpenGL ES 3.0,
// WebGL2) allocates, their formats and sizes, the texel data to upload, and the bytes they hold.
// Standard library only -- no GL here: the desktop player, the web player and the CLI's memory
// estimates all call this one function, so the estimate is the allocation.
//
// Textures (all sampled with texelFetch, no filtering, no mipmaps):
//  - basis: a TEXTURE_2D_ARRAY holding RuntimePack's basis stream (means included) as is, one
//    texel per `texelChannels` consecutive values:
//      joint RGBA (texelChannels 4, RGBA16F / RGBA8_SNORM): a texel is one pixel's 4 channels of
//        one row (a tile of 16 values is 4 pixels);
//      per channel (texelChannels 1, R16F / R8_SNORM): a texel is one value.
//    Linear texel index L lives at (L % basisWidth, (L / basisWidth) % basisHeight,
//    L / (basisWidth * basisHeight)); basisWidth is a power of two (the shader shifts and masks).
//    A block's row r of pixel (joint) or value (per channel) p:
//      L = block.basisTexel + ((p / T) * rows + r) * T + p % T,  T = 16 / texelChannels
//    Rows are packed densely: the layer height is trimmed so the padding is under one texture
//    row per layer.
//    Nibble4 (RGBA16UI / R16UI; the name is historical): the same addressing over a block's
//    *texel rows* of 16-bit words instead of its rows; each row is a bit field of its exact
//    width (the fewest bits that hold its levels' range, 1..8; Nibble4Wide up to 16; all-zero
//    rows take none) holding level - lowest level, and a block's fields are packed first-fit
//    by decreasing width into its words. The block table's coefficientOffset is the block's
//    constant texel and its rows word is texel rows | coefficient texels << 16; see nibbleFields.
//  - coefficients: R32F 2D, one float per basis row of every block (`rowCount`), the factor the
//    shader multiplies that row by: rowScale * (1 for the mean row, else the row's score). It
//    is the only per-view upload (fillCoefficients). Float16: rowScale is 1. Snorm8: each row
//    is stored as round(127 * v / max|row|) and rowScale = max|row|, so the texel (v / 127
//    after SNORM normalisation) times rowScale gives v back.
//  - block table: RGBA32UI 2D, one texel per block:
//      (basisTexel, coefficientOffset, rows, scoreOffset)   rows = k + 1 (0: Empty block)
//    the shader reads .xyz; .w is for fillCoefficients (and tools).
//  - cell map: R32UI 2D, (gridColumns * blocksPerCell) x gridRows: texel (cx * blocksPerCell +
//    c, cy) is the block of cell (cx, cy), channel c (blocksPerCell 4 in per-channel mode, else
//    1 and c = 0), or kGpuNoBlock (reconstructs to 0).
//  - output: the RGBA8 image the reconstruction pass writes (imageWidth x imageHeight),
//    premultiplied, then drawn as a camera-facing quad.
// The reconstruction, per pixel and channel: value = sum_r coefficient[row r] * basis[row r];
// Nibble4: value = K + sum over the block's coefficient texels (f_a, m_a, f_b, m_b) of
// f_a * field(m_a) + f_b * field(m_b), field(m) = (word[texel row m >> 10] >> (m & 31)) &
// (2^((m >> 5) & 31) - 1): f is a row's coefficient times its level scale, and the block constant
// K = sum of f * (lowest level) over its rows.
#pragma once

#include "eigenpack/player/PackModel.h"
#include "eigenpack/player/RuntimePack.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace eigenpack {

enum class GpuBasisFormat : uint8_t {
    Float16 = 0,     // R16F / RGBA16F: 2 bytes a value, the runtime basis as is
    Snorm8 = 1,      // R8_SNORM / RGBA8_SNORM, one float scale per row (max |row|): 1 byte a value.
                     // Each value moves by at most max|row| / 254, means included; lossless (up to
                     // the runtime basis' fp16 rounding) for rows of integer levels whose largest is
                     // +-127 (PackModel::quantizedBasis, int8 rows). Measure before choosing it.
    Nibble4 = 2,     // RGBA16UI / R16UI words of bit fields: every row as integer levels in a
                     // field of its exact width (a row of levels -3..4 takes 3 bits), rows sharing
                     // words; the coefficient texture is RGBA32F, two (factor, field) pairs a texel
                     // plus one constant texel a block. Rows the pack
                     // coded as integer levels are stored exactly; other rows as Snorm8 stores them
                     // (round(127 v / max|row|), 8 bits). Never worse than Snorm8, and under half
                     // its bytes on rate-distortion packs. (Named for its first version's 4-bit
                     // nibbles.)
    Nibble4Wide = 3, // Nibble4 with 16-bit levels (a whole word) for rows that are not
                     // integer levels within +-127 (the coded means, wide basis rows): for packs
                     // whose 8-bit rows would cost quality.
};
inline bool isNibbleFormat(GpuBasisFormat f) {
    return f == GpuBasisFormat::Nibble4 || f == GpuBasisFormat::Nibble4Wide;
}

inline constexpr uint32_t kGpuNoBlock = 0xffffffffu;

// Texture extent in texels.
struct GpuTextureExtent {
    int width = 0;
    int height = 0;
    int layers = 1;
    size_t texels() const { return size_t(width) * size_t(height) * size_t(layers); }
};

struct GpuLayout {
    GpuBasisFormat format = GpuBasisFormat::Float16;
    ChannelMode channelMode = ChannelMode::JointRgba;
    int texelChannels = 4; // 4 joint RGBA, 1 per channel
    int imageWidth = 0, imageHeight = 0;
    int cellSize = 0;
    int gridColumns = 0, gridRows = 0;
    int blocksPerCell = 1; // 4 in per-channel mode
    int maxRows = 0;       // largest k + 1 over the blocks

    // Basis array texture. basisWidth = 1 << basisWidthLog2.
    GpuTextureExtent basis;
    int basisWidthLog2 = 0;
    size_t basisTexelsUsed = 0;       // texels holding values (the rest is padding)
    std::vector<uint16_t> basisHalf;  // Float16: basis.texels() * texelChannels fp16 bits
    std::vector<int8_t> basisSnorm;   // Snorm8: basis.texels() * texelChannels levels, -127..127
    std::vector<uint16_t> basisWords; // Nibble4: basis.texels() * texelChannels 16-bit words

    // Coefficients (the per-view upload): rowCount floats in a coefficients.width x .height
    // R32F texture (the tail of the last texture row is padding, never read).
    // Nibble4 has coefficientChannels 4: texel 0 is zero (cells without a block), then per block
    // one texel holding its constant (x) and its fields' (factor, field) pairs, two a texel;
    // the others 1, one per row.
    uint32_t rowCount = 0;          // basis rows of all blocks (k + 1 each)
    uint32_t coefficientTexels = 0; // rowCount, or Nibble4's texels (zero, constants, fields)
    int coefficientChannels = 1;    // R32F 1, RGBA32F 4
    uint32_t coefficientFloats() const { return coefficientTexels * uint32_t(coefficientChannels); }
    GpuTextureExtent coefficients;
    std::vector<float> rowScale; // Snorm8: rowCount scales; Float16: empty (all 1)
    // Nibble4: the bit fields in coefficient order, block by block (two a coefficient texel,
    // both in one texel row; a texel row with an odd count ends with a padding field of width
    // 0). field: shift | (width - 1) << 4 | texel row << 8 (0xff in the low byte: the padding
    // field); fillCoefficients writes the shader's m = shift | width << 5 | texel row << 10.
    // A block has at most 256 texel rows.
    struct NibbleField {
        int32_t score = 0; // score index, kNibbleMeanRow for the block's mean row, kNibbleNoRow
        float scale = 0;   // the level's value
        int16_t low = 0;   // the lowest level: the field holds level - low
        uint16_t field = 0;
    };
    static constexpr int32_t kNibbleMeanRow = -1, kNibbleNoRow = -2;
    std::vector<NibbleField> nibbleFields;
    std::vector<uint32_t> nibbleFieldStart; // per block, its first field; blocks + 1 entries

    // Block table (RGBA32UI, 4 words per block) and cell map (R32UI).
    GpuTextureExtent blockTable;
    std::vector<uint32_t> blockTexels; // blockTable.texels() * 4 words (padding texels zero)
    GpuTextureExtent cellMap;
    std::vector<uint32_t> cellBlocks; // cellMap.texels() words

    uint32_t scoresPerView = 0; // the scores fillCoefficients expects

    // Bytes of each texture as allocated (texel storage, no mipmaps), and their sum: what a GPU
    // player holds for this pack.
    size_t bytesPerBasisTexel() const;
    size_t basisBytes() const { return basis.texels() * bytesPerBasisTexel(); }
    size_t coefficientBytes() const { return coefficients.texels() * 4 * size_t(coefficientChannels); }
    size_t blockTableBytes() const { return blockTable.texels() * 16; }
    size_t cellMapBytes() const { return cellMap.texels() * 4; }
    size_t outputBytes() const { return size_t(imageWidth) * size_t(imageHeight) * 4; }
    size_t gpuBytes() const;
    // Bytes a reconstruction pass reads (the basis texels in use, one view's coefficients, the
    // block table and cell map): what bandwidth-bound frame-time models use.
    size_t bytesPerFrame() const;
    // CPU bytes this object holds (the texel data until releaseTexels).
    size_t cpuBytes() const;
    // Frees the basis texel data once uploaded; block table, cell map and row scales stay (small,
    // and fillCoefficients needs them).
    void releaseBasisTexels();

    // Writes coefficientFloats() coefficients (the coefficients texture's contents) from one view's scores
    // (scoresPerView values: PlayerPack::decodeScores or blendScores). `out` may be larger (the
    // texture's padding is left alone). Throws Error for wrong sizes.
    void fillCoefficients(std::span<const float> scores, std::span<float> out) const;
    std::vector<float> coefficientsFor(std::span<const float> scores) const;
};

// Builds the texture plan and its texel data. maxTextureSide: the largest 2D side and layer side
// to use (rounded down to a power of two, at least 64; 4096 is the common mobile limit). Throws
// Error when a block is not its grid cell (clipped at the image edge) or the basis does not fit
// in 2048 layers.
GpuLayout buildGpuLayout(const RuntimePack& runtime, GpuBasisFormat format, int maxTextureSide = 4096);
// The same plan without the basis texels (sizes, bytes, block table, cell map, row scales): for
// memory estimates. gpuBytes() equals buildGpuLayout's.
GpuLayout planGpuLayout(const RuntimePack& runtime, GpuBasisFormat format, int maxTextureSide = 4096);

// The smallest basis format that keeps the pack's quality: Nibble4 when Snorm8's predicted extra
// squared error -- per row a uniform error of (max|row| / 127)^2 / 12 per value (none for rows of
// integer levels within +-127), weighted by the row's mean squared score (eigenvalue / views; 1
// for the mean row) -- stays below `maxAddedShare` of the pack's own error (discarded energy plus
// score quantisation, step^2 / 12 per score), as Nibble4 is never less exact than Snorm8;
// otherwise Nibble4Wide for packs of integer basis rows (PackModel::quantizedBasis), Float16 for
// the others. The default 0.05 bounds the predicted PSNR loss at about 0.2 dB.
GpuBasisFormat chooseGpuBasisFormat(const PackModel& model, double maxAddedShare = 0.05);
// The prediction behind it: SNORM8's extra squared error and the pack's own, summed over one
// view's pixel channels (averaged over views).
struct Snorm8Cost {
    double addedError = 0;
    double packError = 0;
};
Snorm8Cost predictSnorm8Cost(const PackModel& model);

std::string_view gpuBasisFormatName(GpuBasisFormat format); // "fp16", "snorm8", "nibble4", "nibble4w"
// Parses "fp16" / "snorm8" / "nibble4" / "nibble4w"; returns false for anything else.
bool parseGpuBasisFormat(std::string_view name, GpuBasisFormat& out);

} // namespace eigenpack
