#include "eigenpack/player/GpuLayout.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace eigenpack {

namespace {

constexpr int kMaxLayers = 2048; // GL 4.x guarantees 2048 array layers (GL 3.3 / ES 3.0: 256)

int floorPow2(int v) {
    return int(std::bit_floor(unsigned(std::max(v, 1))));
}

// Smallest power-of-two width (<= maxSide) and trimmed height for `count` texels in one
// 2D texture.
GpuTextureExtent extent2d(size_t count, int maxSide, const char* what) {
    GpuTextureExtent e;
    const size_t w = std::min<size_t>(size_t(maxSide), std::bit_ceil(std::max<size_t>(count, 1)));
    const size_t h = (std::max<size_t>(count, 1) + w - 1) / w;
    if (h > size_t(maxSide))
        throw Error(cat("gpu layout: the ", what, " needs more than ", maxSide, "^2 texels"));
    e.width = int(w);
    e.height = int(h);
    return e;
}

float basisValue(const RuntimePack& rt, size_t i) {
    return rt.storage == StorageType::Float16 ? halfToFloat(rt.basis16[i]) : rt.basis32[i];
}

GpuLayout makeLayout(const RuntimePack& rt, GpuBasisFormat format, int maxTextureSide, bool withTexels) {
    if (rt.imageWidth <= 0 || rt.imageHeight <= 0 || rt.cellSize <= 0)
        throw Error("gpu layout: the runtime pack has no image or cell size");
    const int side = std::max(64, floorPow2(maxTextureSide));
    GpuLayout g;
    g.format = format;
    g.channelMode = rt.channelMode;
    g.texelChannels = rt.channelMode == ChannelMode::JointRgba ? 4 : 1;
    g.blocksPerCell = rt.channelMode == ChannelMode::JointRgba ? 1 : 4;
    g.imageWidth = rt.imageWidth;
    g.imageHeight = rt.imageHeight;
    g.cellSize = rt.cellSize;
    g.gridColumns = (rt.imageWidth + rt.cellSize - 1) / rt.cellSize;
    g.gridRows = (rt.imageHeight + rt.cellSize - 1) / rt.cellSize;
    g.scoresPerView = rt.scoresPerView;

    // Block table and cell map. The shader finds a pixel's block through its cell, so every block
    // must be exactly its (clipped) cell and the channels it claims.
    const size_t blocks = rt.blocks.size();
    g.blockTable = extent2d(blocks, side, "block table");
    g.blockTexels.assign(g.blockTable.texels() * 4, 0u);
    g.cellMap.width = g.gridColumns * g.blocksPerCell; // one texture row per grid row
    g.cellMap.height = g.gridRows;
    if (g.cellMap.width > side || g.cellMap.height > side)
        throw Error("gpu layout: the cell grid is too large");
    g.cellBlocks.assign(g.cellMap.texels(), kGpuNoBlock);
    const uint32_t valuesPerTexel = uint32_t(g.texelChannels);
    uint32_t rowCursor = 0;
    for (size_t b = 0; b < blocks; ++b) {
        const RuntimeBlock& rb = rt.blocks[b];
        const int cx = rb.x / rt.cellSize, cy = rb.y / rt.cellSize;
        const int expectW = std::min(rt.cellSize, rt.imageWidth - cx * rt.cellSize);
        const int expectH = std::min(rt.cellSize, rt.imageHeight - cy * rt.cellSize);
        const bool joint = rt.channelMode == ChannelMode::JointRgba;
        if (rb.x % rt.cellSize != 0 || rb.y % rt.cellSize != 0 || rb.width != expectW ||
            rb.height != expectH ||
            (joint ? (rb.channelCount != 4 || rb.firstChannel != 0) : rb.channelCount != 1))
            throw Error(cat("gpu layout: block ", b, " is not one grid cell of the pack's channel mode"));
        uint32_t& slot = g.cellBlocks[size_t(cy) * size_t(g.cellMap.width) +
                                      size_t(cx) * size_t(g.blocksPerCell) + (joint ? 0 : rb.firstChannel)];
        if (slot != kGpuNoBlock) throw Error(cat("gpu layout: block ", b, " overlaps another block"));
        slot = uint32_t(b);
        const uint32_t rows = uint32_t(rb.rows());
        uint32_t* t = &g.blockTexels[b * 4];
        t[0] = rb.basisOffset / valuesPerTexel; // basisOffset is a multiple of 16
        t[1] = rowCursor;
        t[2] = rows;
        t[3] = rb.scoreOffset;
        rowCursor += rows;
        g.maxRows = std::max(g.maxRows, int(rows));
    }
    g.rowCount = rowCursor;
    g.coefficients = extent2d(g.rowCount, side, "coefficient texture");

    // Basis: the runtime stream as is, texels in linear order over width, height, layers.
    const size_t values = rt.basisElements();
    g.basisTexelsUsed = values / valuesPerTexel;
    const size_t used = std::max<size_t>(g.basisTexelsUsed, 1);
    const size_t width = std::min<size_t>(size_t(side), std::bit_ceil(used));
    const size_t textureRows = (used + width - 1) / width;
    const size_t layers = (textureRows + size_t(side) - 1) / size_t(side);
    if (layers > size_t(kMaxLayers)) throw Error("gpu layout: the basis needs more than 2048 texture layers");
    g.basis.width = int(width);
    g.basis.height = int((textureRows + layers - 1) / layers); // densest equal-height layers
    g.basis.layers = int(layers);
    g.basisWidthLog2 = std::countr_zero(unsigned(width));

    if (format == GpuBasisFormat::Snorm8) {
        // One scale per row of each block: max |value| over the row's values (all tiles).
        g.rowScale.assign(g.rowCount, 0.0f);
        for (size_t b = 0; b < blocks; ++b) {
            const RuntimeBlock& rb = rt.blocks[b];
            const size_t rows = size_t(rb.rows());
            for (size_t t = 0; t < rb.tiles; ++t)
                for (size_t r = 0; r < rows; ++r) {
                    float& s = g.rowScale[g.blockTexels[b * 4 + 1] + r];
                    const size_t at = rb.basisOffset + (t * rows + r) * kTileWidth;
                    for (int lane = 0; lane < kTileWidth; ++lane)
                        s = std::max(s, std::abs(basisValue(rt, at + lane)));
                }
        }
    }
    if (!withTexels) return g;

    const size_t total = g.basis.texels() * valuesPerTexel;
    if (format == GpuBasisFormat::Float16) {
        g.basisHalf.assign(total, 0);
        if (rt.storage == StorageType::Float16)
            std::copy(rt.basis16.begin(), rt.basis16.end(), g.basisHalf.begin());
        else
            std::transform(rt.basis32.begin(), rt.basis32.end(), g.basisHalf.begin(), floatToHalf);
        return g;
    }
    g.basisSnorm.assign(total, 0);
    for (size_t b = 0; b < blocks; ++b) {
        const RuntimeBlock& rb = rt.blocks[b];
        const size_t rows = size_t(rb.rows());
        for (size_t t = 0; t < rb.tiles; ++t)
            for (size_t r = 0; r < rows; ++r) {
                const float s = g.rowScale[g.blockTexels[b * 4 + 1] + r];
                const float inv = s > 0 ? 127.0f / s : 0.0f;
                const size_t at = rb.basisOffset + (t * rows + r) * kTileWidth;
                for (int lane = 0; lane < kTileWidth; ++lane) {
                    // Finite floats beyond half range are Inf in an fp16 runtime basis: the row's
                    // scale is then Inf and Inf * 0 NaN, which must not reach the int8 conversion
                    // (undefined; found by fuzz_pack_reconstruct). Inf rows give 0.
                    const float q = std::round(basisValue(rt, at + lane) * inv);
                    g.basisSnorm[at + lane] = q >= 127.0f    ? int8_t(127)
                                              : q <= -127.0f ? int8_t(-127)
                                              : q == q       ? int8_t(q)
                                                             : int8_t(0);
                }
            }
    }
    return g;
}

} // namespace

size_t GpuLayout::bytesPerBasisTexel() const {
    return size_t(texelChannels) * (format == GpuBasisFormat::Float16 ? 2 : 1);
}

size_t GpuLayout::gpuBytes() const {
    return basisBytes() + coefficientBytes() + blockTableBytes() + cellMapBytes() + outputBytes();
}

size_t GpuLayout::bytesPerFrame() const {
    return basisTexelsUsed * bytesPerBasisTexel() + size_t(rowCount) * 4 + blockTableBytes() + cellMapBytes();
}

size_t GpuLayout::cpuBytes() const {
    return basisHalf.capacity() * sizeof(uint16_t) + basisSnorm.capacity() +
           rowScale.capacity() * sizeof(float) + blockTexels.capacity() * sizeof(uint32_t) +
           cellBlocks.capacity() * sizeof(uint32_t);
}

void GpuLayout::releaseBasisTexels() {
    // swap, not `= {}`: assigning an empty list keeps the capacity.
    std::vector<uint16_t>().swap(basisHalf);
    std::vector<int8_t>().swap(basisSnorm);
}

void GpuLayout::fillCoefficients(std::span<const float> scores, std::span<float> out) const {
    if (scores.size() != scoresPerView)
        throw Error(
            cat("gpu layout: ", scores.size(), " scores given, the pack has ", scoresPerView, " per view"));
    if (out.size() < rowCount)
        throw Error(cat("gpu layout: coefficient buffer holds ", out.size(), " floats, needs ", rowCount));
    const size_t blocks = blockTexels.size() / 4;
    for (size_t b = 0; b < blocks; ++b) {
        const uint32_t* t = &blockTexels[b * 4];
        const uint32_t first = t[1], rows = t[2], scoreOffset = t[3];
        if (rows == 0) continue;
        out[first] = 1.0f;
        for (uint32_t r = 1; r < rows; ++r)
            out[first + r] = scores[scoreOffset + r - 1];
    }
    if (!rowScale.empty())
        for (uint32_t r = 0; r < rowCount; ++r)
            out[r] *= rowScale[r];
}

std::vector<float> GpuLayout::coefficientsFor(std::span<const float> scores) const {
    std::vector<float> out(rowCount, 0.0f);
    fillCoefficients(scores, out);
    return out;
}

GpuLayout buildGpuLayout(const RuntimePack& runtime, GpuBasisFormat format, int maxTextureSide) {
    return makeLayout(runtime, format, maxTextureSide, true);
}

GpuLayout planGpuLayout(const RuntimePack& runtime, GpuBasisFormat format, int maxTextureSide) {
    return makeLayout(runtime, format, maxTextureSide, false);
}

Snorm8Cost predictSnorm8Cost(const PackModel& model) {
    Snorm8Cost c;
    const double views = std::max(1, model.viewCount());
    for (const BlockModel& b : model.blocks) {
        if (b.kind == BlockKind::Empty) continue;
        const size_t n = size_t(b.valueCount());
        // A row scaled to +-127 moves each value by a uniform error of at most half a level.
        auto rowError = [&](const float* row, float levelScale) {
            float peak = 0;
            for (size_t i = 0; i < n; ++i)
                peak = std::max(peak, std::fabs(row[i]));
            if (levelScale > 0 && double(peak) / double(levelScale) <= 127.5)
                return 0.0; // int8 levels: exact
            const double step = double(peak) / 127.0;
            return double(n) * step * step / 12.0;
        };
        c.addedError += rowError(b.mean.data(), 0.0f);
        for (int j = 0; j < b.k; ++j) {
            const double meanSquareScore =
                j < int(b.eigenvalues.size()) ? b.eigenvalues[size_t(j)] / views : 0.0;
            const float levelScale =
                model.quantizedBasis && j < int(b.basisScale.size()) ? b.basisScale[size_t(j)] : 0.0f;
            c.addedError += rowError(b.basis.data() + size_t(j) * n, levelScale) * meanSquareScore;
        }
        c.packError += b.discardedEnergy / views;
    }
    if (model.scoreStep > 0)
        c.packError += double(model.scoresPerView) * double(model.scoreStep) * double(model.scoreStep) / 12.0;
    return c;
}

GpuBasisFormat chooseGpuBasisFormat(const PackModel& model, double maxAddedShare) {
    const Snorm8Cost c = predictSnorm8Cost(model);
    return c.addedError <= maxAddedShare * c.packError ? GpuBasisFormat::Snorm8 : GpuBasisFormat::Float16;
}

std::string_view gpuBasisFormatName(GpuBasisFormat format) {
    return format == GpuBasisFormat::Float16 ? "fp16" : "snorm8";
}

bool parseGpuBasisFormat(std::string_view name, GpuBasisFormat& out) {
    if (name == "fp16") {
        out = GpuBasisFormat::Float16;
        return true;
    }
    if (name == "snorm8") {
        out = GpuBasisFormat::Snorm8;
        return true;
    }
    return false;
}

} // namespace eigenpack
