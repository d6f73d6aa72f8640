// The in-memory model of a pack: what the bake produces, what the pack writer serialises and
// what reconstruction reads. The byte layout is in PackFormat.h / docs/pack-format.md.
//
// A pack is a list of blocks. A block is one cell of the grid and a run of channels: all four
// (joint RGBA, the default) or one (per-channel mode, the thesis' way: four blocks per cell).
// Cells on the right / bottom edge are clipped to the image (equivalent to padding that stores
// nothing). A block's values are its pixels in row-major order, channels interleaved:
// value index = (y * cellWidth + x) * channelCount + c.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace eigenpack {

enum class ChannelMode : uint8_t { JointRgba = 0, PerChannel = 1 };
enum class StorageType : uint8_t { Float32 = 0, Float16 = 1 };
enum class BlockKind : uint8_t {
    Empty = 0,    // transparent in every view: stores nothing, reconstructs to 0
    Constant = 1, // (near-)zero variance across views: stores only its mean
    Pca = 2,      // mean + k eigen-images + k scores per view
};

// How the views' directions are laid out (ViewBlend.h describes the octahedral maps): written as
// the optional section VSET for the octahedral layouts, absent (AzimuthElevation) otherwise.
enum class ViewLayout : uint8_t { AzimuthElevation = 0, Octahedral = 1, HemiOctahedral = 2 };

struct BlockModel {
    int cell = 0;         // cell index, row-major over the grid
    int x = 0, y = 0;     // top-left pixel of the cell
    int width = 0;        // cell width in pixels (clipped at the image edge)
    int height = 0;       // cell height in pixels
    int firstChannel = 0; // 0 for joint RGBA; 0..3 in per-channel mode
    int channelCount = 4; // 4 joint, 1 per channel
    BlockKind kind = BlockKind::Pca;
    int k = 0;                // components kept (0 unless kind == Pca)
    std::vector<float> mean;  // valueCount() values (empty for Empty blocks)
    std::vector<float> basis; // k * valueCount(), component-major, orthonormal rows
    // Eigenvalues of the kept components as sums over views of squared scores (scatter, not
    // covariance: the squared reconstruction error over all views with k components equals
    // the sum of the discarded ones).
    std::vector<double> eigenvalues;
    double discardedEnergy = 0; // sum of the discarded eigenvalues
    double totalEnergy = 0;     // sum of all eigenvalues (total scatter about the mean)
    // Quantised basis packs (PackModel::quantizedBasis): k per-row scales, basis = integer level *
    // scale. Empty otherwise (and before quantizeBasis, when the writer derives them as
    // max |row| / 127).
    std::vector<float> basisScale;

    int valueCount() const { return width * height * channelCount; }
};

struct PackModel {
    int imageWidth = 0;
    int imageHeight = 0;
    int cellSize = 0;
    ChannelMode channelMode = ChannelMode::JointRgba;
    StorageType storage = StorageType::Float32;
    std::vector<std::array<float, 2>> viewAzEl; // (azimuth, elevation) degrees per view
    // Octahedral / HemiOctahedral: viewAzEl are the N x N grid's directions (octahedralViewDirections,
    // ViewBlend.h) and viewLayoutSide is N; the pack says so in section VSET. AzimuthElevation
    // (side 0): no VSET, the directions are whatever they are (a grid or a list).
    ViewLayout viewLayout = ViewLayout::AzimuthElevation;
    uint32_t viewLayoutSide = 0;
    std::vector<BlockModel> blocks;
    // Scores, view-major so one view's scores are contiguous (what a player uploads per frame):
    // scores[view * scoresPerView + scoreOffset[block] + i] for component i < blocks[block].k.
    std::vector<uint32_t> scoreOffset;
    uint32_t scoresPerView = 0;
    std::vector<float> scores;
    // 0: scores are float32 (format v1, section SCOR). > 0: every score is a multiple q * scoreStep
    // and the pack stores the integers q entropy-coded (format v2, section QSCR; ScoreCoding.h).
    // Set it with quantizeScores (RateDistortion.h) so the model equals what a reader gives back.
    float scoreStep = 0;
    // false: BASE in `storage`. true (the name is from v2): every basis row is integer levels
    // times one float32 scale per row, levels up to 127 (header basisStorage 3 or 4) or 2047
    // (basisStorage 5, v3); set it with quantizeBasis (RateDistortion.h) so the model's floats
    // are exactly what a reader gives back.
    bool quantizedBasis = false;
    // With quantizedBasis and not transformedBasis: the alpha values of every joint RGBA row are
    // levels that are multiples of this factor (basisStorage 7: 2, 4 or 8; 1 everywhere else),
    // i.e. rounded F times coarser than the row's RGB values (basisAlphaLevel, PackFormat.h).
    // quantizeBasis reads it; core/AlphaSplit.h sets it on the full model of separate alpha.
    uint32_t basisAlphaFactor = 1;
    // With quantizedBasis (basisStorage 6): every row is the inverse transform of integer levels
    // (BasisTransformer, PackFormat.h) at the row's basisScale, the levels' step; set it with
    // transformQuantizeBasis (BasisTransform.h) so the floats are exactly what a reader decodes.
    bool transformedBasis = false;
    // With transformedBasis: no Hadamard across a joint row's channels; its channel levels are
    // coded differenced (basisStorage 8; BasisTransformer's channelDifferences). false: 6.
    bool transformChannelDifferences = false;
    // 0: MEAN in `storage`. > 0: every mean value is a multiple q * meanStep, stored as coded
    // integers (format v3, section QMEA instead of MEAN); set it with quantizeMeans.
    float meanStep = 0;

    int viewCount() const { return int(viewAzEl.size()); }
    int gridColumns() const { return cellSize > 0 ? (imageWidth + cellSize - 1) / cellSize : 0; }
    int gridRows() const { return cellSize > 0 ? (imageHeight + cellSize - 1) / cellSize : 0; }
};

// scoresPerView flags, 1 at the first score slot of every block with k > 0 (what the v2 score
// coder's contexts restart on, ScoreCoding.h).
inline std::vector<uint8_t> scoreBlockStarts(const PackModel& m) {
    std::vector<uint8_t> first(m.scoresPerView, 0);
    for (std::size_t b = 0; b < m.blocks.size() && b < m.scoreOffset.size(); ++b)
        if (m.blocks[b].k > 0 && m.scoreOffset[b] < m.scoresPerView) first[m.scoreOffset[b]] = 1;
    return first;
}

} // namespace eigenpack
