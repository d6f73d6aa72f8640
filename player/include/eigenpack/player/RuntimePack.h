// The runtime layout of a pack: what the fast reconstructors (CPU SIMD, OpenCL, CUDA) stream.
// Built once from a PackModel (floats); the model is not kept.
//
// Layout, chosen so one frame reads the basis exactly once, front to back:
//  - Each block's values (PackModel order: (y * width + x) * channelCount + c) are cut into
//    tiles of kTileWidth values; the last tile is padded with zeros.
//  - The mean is row 0 of the basis (its score is 1), so it streams with it, in the same
//    storage: a block has k + 1 rows (1 for Constant blocks, none for Empty ones).
//  - The basis of a block is tile-major, then row, then lane:
//      basis[block.basisOffset + (t * (k + 1) + r) * kTileWidth + lane] = row r, value t*16+lane
//    (row 0 the mean, row j + 1 component j). A tile's rows are one contiguous run of
//    (k + 1) * 16 elements, so the CPU keeps 16 accumulators per tile in one SIMD register and
//    reads memory strictly sequentially; a GPU reads whole 32-byte sectors (16 fp16) per row.
//  - Blocks are stored in model order and their bases are concatenated, so the whole basis is
//    one contiguous stream.
//  - Scores stay view-major as in the model: scores[view * scoresPerView + block.scoreOffset + j].
// The basis (means included) is fp16 (IEEE binary16, rounded to nearest even) or fp32; scores
// are always fp32, and all arithmetic accumulates in fp32.
#pragma once

#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace eigenpack {

inline constexpr int kTileWidth = 16;

struct RuntimeBlock {
    uint32_t basisOffset = 0; // elements into RuntimePack::basis16 / basis32
    uint32_t scoreOffset = 0; // floats into one view's scores
    uint16_t k = 0;           // 0 for Empty and Constant blocks
    uint16_t tiles = 0;       // ceil(valueCount / kTileWidth); 0 for Empty blocks (written as 0)
    uint16_t x = 0, y = 0;    // top-left pixel
    uint16_t width = 0, height = 0;
    uint8_t firstChannel = 0, channelCount = 4;
    uint8_t empty = 0; // 1: reconstructs to 0 (no rows stored)
    uint8_t pad = 0;
    int valueCount() const { return int(width) * int(height) * int(channelCount); }
    int rows() const { return empty ? 0 : k + 1; }
};
// Uploaded to devices as is: six little-endian uint32 words
// [basisOffset, scoreOffset, k | tiles << 16, x | y << 16, width | height << 16,
//  firstChannel | channelCount << 8 | empty << 16].
static_assert(sizeof(RuntimeBlock) == 24, "RuntimeBlock is uploaded to devices as is");

struct RuntimePack {
    int imageWidth = 0;
    int imageHeight = 0;
    int cellSize = 0;
    ChannelMode channelMode = ChannelMode::JointRgba;
    StorageType storage = StorageType::Float16; // which of basis16 / basis32 holds the basis
    int viewCount = 0;
    uint32_t scoresPerView = 0;
    int maxK = 0;
    // Whether the blocks write every channel of every pixel exactly once; when false the
    // reconstructors clear the output first.
    bool coversImage = false;
    std::vector<RuntimeBlock> blocks;
    std::vector<uint16_t> basis16; // fp16 bits (storage == Float16), means included
    std::vector<float> basis32;    // storage == Float32
    std::vector<float> scores;     // viewCount * scoresPerView

    size_t basisElements() const { return storage == StorageType::Float16 ? basis16.size() : basis32.size(); }
    size_t basisBytes() const {
        return storage == StorageType::Float16 ? basis16.size() * 2 : basis32.size() * 4;
    }
    // Bytes one frame reads: basis (means included) + one view's scores + the block table.
    size_t bytesPerFrame() const {
        return basisBytes() + size_t(scoresPerView) * 4 + blocks.size() * sizeof(RuntimeBlock);
    }
    const float* viewScores(int view) const { return scores.data() + size_t(view) * scoresPerView; }
};

// Builds the runtime layout with the given basis storage (independent of model.storage, which
// only says how the file stores it). Throws Error when the model is inconsistent (a block's
// arrays do not match its k / value count, a block leaves the image, scores are missing) or
// too large for the 32-bit offsets / 16-bit sizes of the layout.
RuntimePack buildRuntimePack(const PackModel& model, StorageType storage);

} // namespace eigenpack
