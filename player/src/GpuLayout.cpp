#include "eigenpack/player/GpuLayout.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

namespace eigenpack {

namespace {

constexpr int kMaxLayers = 2048; // GL 4.x guarantees 2048 array layers (GL 3.3 / ES 3.0: 256)

int floorPow2(int v) {
    return int(std::bit_floor(unsigned(std::max(v, 1))));
}

// A power-of-two width (<= maxSide) and trimmed height for `count` texels in one 2D texture:
// the fewest texels in all (the padding is the last row's tail), the squarest of those.
GpuTextureExtent extent2d(size_t count, int maxSide, const char* what) {
    const size_t n = std::max<size_t>(count, 1), side = size_t(maxSide);
    if (n > side * side)
        throw Error(cat("gpu layout: the ", what, " needs more than ", maxSide, "^2 texels"));
    size_t bestW = 0, bestTexels = 0;
    for (size_t w = std::bit_ceil((n + side - 1) / side); w <= std::min(side, std::bit_ceil(n)); w *= 2) {
        const size_t h = (n + w - 1) / w, texels = w * h;
        if (bestW == 0 || texels < bestTexels || (texels == bestTexels && w <= h))
            bestW = w, bestTexels = texels;
    }
    GpuTextureExtent e;
    e.width = int(bestW);
    e.height = int((n + bestW - 1) / bestW);
    return e;
}

float basisValue(const RuntimePack& rt, size_t i) {
    return rt.storage == StorageType::Float16 ? halfToFloat(rt.basis16[i]) : rt.basis32[i];
}

// Nibble4: how each basis row (every block's rows in order, the mean row first) is stored: as
// integer levels of `scale` within [low, high], in a field of `bits` bits (0: an all-zero row).
struct NibbleRowCode {
    float scale = 0;
    int low = 0, high = 0;
    int bits = 0;
};

// The fewest bits that hold high - low + 1 levels.
int bitsFor(int low, int high) {
    return high > low ? std::bit_width(unsigned(high - low)) : 0;
}

// Per row: the fewest levels that represent it exactly (up to the runtime basis' fp16 rounding:
// a row the pack coded as integer levels of some scale, k * scale, comes back as them), else 127
// levels of max|row| / 127 as Snorm8 would store it (wide: 32767 levels, 16 bits).
std::vector<NibbleRowCode> nibbleRowCodes(const RuntimePack& rt, bool wide) {
    std::vector<NibbleRowCode> codes;
    std::vector<float> row;
    for (const RuntimeBlock& rb : rt.blocks) {
        const size_t rows = size_t(rb.rows());
        for (size_t r = 0; r < rows; ++r) {
            row.clear();
            float peak = 0;
            for (size_t t = 0; t < rb.tiles; ++t) {
                const size_t at = rb.basisOffset + (t * rows + r) * kTileWidth;
                for (int lane = 0; lane < kTileWidth; ++lane) {
                    const float v = basisValue(rt, at + lane);
                    row.push_back(v);
                    peak = std::max(peak, std::abs(v));
                }
            }
            NibbleRowCode code;
            // A row beyond fp16's range (Inf in an fp16 runtime basis) is stored as zeros, as
            // Snorm8 stores it; NaN or Inf must not reach the integer conversion.
            if (peak > 0 && std::isfinite(peak)) {
                const int most = wide ? 32767 : 127;
                code = {peak / float(most), -most, most, bitsFor(-most, most)};
                for (int levels = 1; levels <= 127; ++levels) {
                    const float scale = peak / float(levels);
                    // fp16 keeps 11 significant bits: a level L comes back within L / 2^11.
                    const float tolerance = 0.02f + float(levels) / 1024.0f;
                    bool exact = true;
                    int low = 0, high = 0;
                    for (float v : row) {
                        const float l = v / scale;
                        const float nearest = std::round(l);
                        if (std::abs(l - nearest) > tolerance) {
                            exact = false;
                            break;
                        }
                        low = std::min(low, int(nearest));
                        high = std::max(high, int(nearest));
                    }
                    if (exact) {
                        code = {scale, low, high, bitsFor(low, high)};
                        break;
                    }
                }
            }
            codes.push_back(code);
        }
    }
    return codes;
}

// Where planNibbleRows put a row: block-relative texel row and bit shift (rows of 0 bits: none).
struct NibblePlace {
    uint32_t texRow = 0;
    int shift = 0;
};

constexpr int kNibbleWordBits = 16;
// NibbleField::field packs shift (4 bits), width - 1 (4 bits) and the texel row (8 bits); the
// padding field (width 0) has this bit pattern in its low byte.
constexpr uint16_t kNibblePaddingField = 0x00ffu;

// The shader's field word: shift | width << 5 | texel row << 10 (exact as a float).
uint32_t shaderField(uint16_t f) {
    const uint32_t texRow = uint32_t(f) >> 8;
    if ((f & 0xffu) == kNibblePaddingField) return texRow << 10; // width 0: reads nothing
    return (uint32_t(f) & 15u) | ((((uint32_t(f) >> 4) & 15u) + 1u) << 5) | (texRow << 10);
}

// Nibble4's texel rows: per block its rows' fields packed first-fit by decreasing width into
// 16-bit words, then listed two a coefficient texel by texel row; rewrites the block table's
// basis texel, coefficient offset (the block's constant texel; texel 0 stays zero) and rows
// (texel rows | coefficient texels << 16). Returns each row's place, for fillNibbleTexels.
std::vector<NibblePlace> planNibbleRows(const RuntimePack& rt, const std::vector<NibbleRowCode>& codes,
                                        GpuLayout& g) {
    const uint32_t tileTexels = uint32_t(kTileWidth / g.texelChannels);
    std::vector<NibblePlace> places(codes.size());
    size_t texelCursor = 0;
    uint32_t coefCursor = 1, sourceRow = 0; // coefficient texel 0: zero, for cells without a block
    g.nibbleFields.clear();
    g.nibbleFieldStart.assign(rt.blocks.size() + 1, 0);
    g.maxRows = 0;
    std::vector<uint32_t> order;
    std::vector<int> used;                                  // bits used per texel row
    std::vector<std::vector<GpuLayout::NibbleField>> byRow; // per texel row, its fields
    for (size_t b = 0; b < rt.blocks.size(); ++b) {
        const RuntimeBlock& rb = rt.blocks[b];
        const uint32_t rows = uint32_t(rb.rows());
        order.clear();
        for (uint32_t r = 0; r < rows; ++r)
            if (codes[sourceRow + r].bits > 0) order.push_back(r);
        std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
            return codes[sourceRow + x].bits > codes[sourceRow + y].bits;
        });
        used.clear();
        byRow.clear();
        for (uint32_t r : order) {
            const NibbleRowCode& c = codes[sourceRow + r];
            size_t t = 0;
            while (t < used.size() && used[t] + c.bits > kNibbleWordBits)
                ++t;
            if (t == used.size()) {
                used.push_back(0);
                byRow.emplace_back();
            }
            NibblePlace& place = places[sourceRow + r];
            place.texRow = uint32_t(t);
            place.shift = used[t];
            used[t] += c.bits;
            const int32_t score = r == 0 ? GpuLayout::kNibbleMeanRow : int32_t(rb.scoreOffset + r - 1);
            byRow[t].push_back({score, c.scale, int16_t(c.low),
                                uint16_t(place.shift | ((c.bits - 1) << 4) | (int(t) << 8))});
        }
        g.nibbleFieldStart[b] = uint32_t(g.nibbleFields.size());
        for (size_t t = 0; t < byRow.size(); ++t) {
            g.nibbleFields.insert(g.nibbleFields.end(), byRow[t].begin(), byRow[t].end());
            if (byRow[t].size() % 2) // width 0: adds nothing
                g.nibbleFields.push_back(
                    {GpuLayout::kNibbleNoRow, 0.0f, 0, uint16_t(kNibblePaddingField | (t << 8))});
        }
        const uint32_t texRows = uint32_t(byRow.size());
        const uint32_t pairs = (uint32_t(g.nibbleFields.size()) - g.nibbleFieldStart[b]) / 2;
        if (texRows > 256 || pairs > 65535)
            throw Error(cat("gpu layout: block ", b, " has too many rows for Nibble4"));
        uint32_t* t = &g.blockTexels[b * 4];
        t[0] = uint32_t(texelCursor);
        t[1] = texRows > 0 ? coefCursor : 0;
        t[2] = texRows | (pairs << 16);
        texelCursor += size_t(rb.tiles) * texRows * tileTexels;
        if (texRows > 0) coefCursor += 1 + pairs;
        sourceRow += rows;
        g.maxRows = std::max(g.maxRows, int(pairs));
    }
    g.nibbleFieldStart[rt.blocks.size()] = uint32_t(g.nibbleFields.size());
    g.basisTexelsUsed = texelCursor;
    g.coefficientTexels = coefCursor;
    g.coefficientChannels = 4;
    return places;
}

// Nibble4's words: planNibbleRows' places, values quantised to their row's levels.
void fillNibbleTexels(const RuntimePack& rt, const std::vector<NibbleRowCode>& codes,
                      const std::vector<NibblePlace>& places, GpuLayout& g, size_t total) {
    g.basisWords.assign(total, 0u); // padding bits: never read
    auto level = [&](const NibbleRowCode& c, float v) {
        if (!(c.scale > 0)) return 0;
        const float l = std::round(v / c.scale);
        if (!(l == l)) return 0;
        return int(std::clamp(l, float(c.low), float(c.high)));
    };
    uint32_t sourceRow = 0;
    for (size_t b = 0; b < rt.blocks.size(); ++b) {
        const RuntimeBlock& rb = rt.blocks[b];
        const uint32_t rows = uint32_t(rb.rows());
        const uint32_t* t = &g.blockTexels[b * 4];
        const uint32_t texRows = t[2] & 0xffffu;
        for (uint32_t r = 0; r < rows; ++r) {
            const NibbleRowCode& c = codes[sourceRow + r];
            if (c.bits == 0) continue;
            const NibblePlace& place = places[sourceRow + r];
            for (size_t tile = 0; tile < rb.tiles; ++tile) {
                uint16_t* out = &g.basisWords[size_t(t[0]) * size_t(g.texelChannels) +
                                              (tile * texRows + place.texRow) * kTileWidth];
                for (int lane = 0; lane < kTileWidth; ++lane) {
                    const float v =
                        basisValue(rt, rb.basisOffset + (tile * rows + r) * kTileWidth + size_t(lane));
                    out[lane] = uint16_t(out[lane] | (unsigned(level(c, v) - c.low) << place.shift));
                }
            }
        }
        sourceRow += rows;
    }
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
    g.coefficientTexels = g.rowCount;
    std::vector<NibbleRowCode> codes;
    std::vector<NibblePlace> places;
    if (isNibbleFormat(format)) {
        codes = nibbleRowCodes(rt, format == GpuBasisFormat::Nibble4Wide);
        places = planNibbleRows(rt, codes, g);
    }
    g.coefficients = extent2d(g.coefficientTexels, side, "coefficient texture");

    // Basis: the runtime stream as is (Nibble4: its texel rows), texels in linear order over
    // width, height, layers.
    const size_t values = rt.basisElements();
    if (!isNibbleFormat(format)) g.basisTexelsUsed = values / valuesPerTexel;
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
    if (isNibbleFormat(format)) {
        fillNibbleTexels(rt, codes, places, g, total);
        return g;
    }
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
    return size_t(texelChannels) * (format == GpuBasisFormat::Snorm8 ? 1 : 2);
}

size_t GpuLayout::gpuBytes() const {
    return basisBytes() + coefficientBytes() + blockTableBytes() + cellMapBytes() + outputBytes();
}

size_t GpuLayout::bytesPerFrame() const {
    return basisTexelsUsed * bytesPerBasisTexel() + size_t(coefficientFloats()) * 4 + blockTableBytes() +
           cellMapBytes();
}

size_t GpuLayout::cpuBytes() const {
    return basisHalf.capacity() * sizeof(uint16_t) + basisSnorm.capacity() +
           basisWords.capacity() * sizeof(uint16_t) + rowScale.capacity() * sizeof(float) +
           nibbleFields.capacity() * sizeof(NibbleField) + nibbleFieldStart.capacity() * sizeof(uint32_t) +
           blockTexels.capacity() * sizeof(uint32_t) + cellBlocks.capacity() * sizeof(uint32_t);
}

void GpuLayout::releaseBasisTexels() {
    // swap, not `= {}`: assigning an empty list keeps the capacity.
    std::vector<uint16_t>().swap(basisHalf);
    std::vector<int8_t>().swap(basisSnorm);
    std::vector<uint16_t>().swap(basisWords);
}

void GpuLayout::fillCoefficients(std::span<const float> scores, std::span<float> out) const {
    if (scores.size() != scoresPerView)
        throw Error(
            cat("gpu layout: ", scores.size(), " scores given, the pack has ", scoresPerView, " per view"));
    if (out.size() < coefficientFloats())
        throw Error(
            cat("gpu layout: coefficient buffer holds ", out.size(), " floats, needs ", coefficientFloats()));
    if (isNibbleFormat(format)) {
        std::fill_n(out.begin(), coefficientFloats(), 0.0f);
        const size_t blocks = nibbleFieldStart.empty() ? 0 : nibbleFieldStart.size() - 1;
        for (size_t b = 0; b < blocks; ++b) {
            const uint32_t constant = blockTexels[b * 4 + 1];
            float k = 0.0f;
            float* c = &out[4 * size_t(constant) + 4];
            for (uint32_t i = nibbleFieldStart[b]; i < nibbleFieldStart[b + 1]; ++i, c += 2) {
                const NibbleField& f = nibbleFields[i];
                const float s = f.score == kNibbleMeanRow ? f.scale
                                : f.score >= 0            ? scores[size_t(f.score)] * f.scale
                                                          : 0.0f;
                c[0] = s;
                c[1] = float(shaderField(f.field));
                k += s * float(f.low);
            }
            if (nibbleFieldStart[b + 1] > nibbleFieldStart[b]) out[4 * size_t(constant)] = k;
        }
        return;
    }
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
    std::vector<float> out(coefficientFloats(), 0.0f);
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
            // Transform-coded rows (basisStorage 6) keep their coefficients' step in basisScale:
            // their decoded values are not on that grid, so they are costed as float rows.
            const float levelScale =
                model.quantizedBasis && !model.transformedBasis && j < int(b.basisScale.size())
                    ? b.basisScale[size_t(j)]
                    : 0.0f;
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
    // Nibble4 stores every row at least as exactly as Snorm8, in fewer bytes. Where Snorm8's
    // 8-bit rows would cost quality, a pack of coded integer rows still takes Nibble4Wide: its
    // integer rows exact, the others (means) at 16 bits, never more bytes than fp16.
    if (c.addedError <= maxAddedShare * c.packError) return GpuBasisFormat::Nibble4;
    return model.quantizedBasis ? GpuBasisFormat::Nibble4Wide : GpuBasisFormat::Float16;
}

std::string_view gpuBasisFormatName(GpuBasisFormat format) {
    switch (format) {
    case GpuBasisFormat::Float16:
        return "fp16";
    case GpuBasisFormat::Snorm8:
        return "snorm8";
    case GpuBasisFormat::Nibble4:
        return "nibble4";
    case GpuBasisFormat::Nibble4Wide:
        return "nibble4w";
    }
    return "unknown";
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
    if (name == "nibble4") {
        out = GpuBasisFormat::Nibble4;
        return true;
    }
    if (name == "nibble4w") {
        out = GpuBasisFormat::Nibble4Wide;
        return true;
    }
    return false;
}

} // namespace eigenpack
