// How many components each block keeps, and statistics / a picture of that choice.
#pragma once

#include "eigenpack/player/PackModel.h"

#include <cstdint>
#include <vector>

namespace eigenpack {

enum class BudgetMode { FixedK, ExplainedVariance };

struct BudgetSettings {
    BudgetMode mode = BudgetMode::ExplainedVariance;
    int fixedK = 8;                  // FixedK: components per block (fewer if the rank is lower)
    double explainedVariance = 0.99; // ExplainedVariance: fraction of the block's scatter to keep, (0, 1]
    int maxK = 64;                   // ExplainedVariance: upper bound on k
    double constantThreshold =
        1e-6; // per-value variance (scatter / (views * values)) below which a block is Constant
    float transparentAlpha = 1.0f / 1024; // a block whose alpha stays below this in every view is Empty
};

// Throws Error naming the bad setting.
void validateBudget(const BudgetSettings& settings);

// Components to keep given a block's descending eigenvalues (scatter) and total scatter.
// FixedK: min(fixedK, rank). ExplainedVariance: the smallest k whose eigenvalues sum to at
// least explainedVariance * totalEnergy, capped by maxK and the rank. 0 only when the rank is 0.
int chooseK(const std::vector<double>& eigenvalues, double totalEnergy, const BudgetSettings& settings);

// Over a pack's blocks. minK / maxK / medianK are over Pca blocks (0 when there are none;
// medianK is the lower median); histogram[k] counts Pca blocks with k components (size = largest
// k + 1, empty when there are no Pca blocks). The mean k is PackInfo.h meanK (all blocks).
struct KStats {
    int blocks = 0, empty = 0, constant = 0, pca = 0;
    int minK = 0, maxK = 0, medianK = 0;
    std::vector<int> histogram;
};

KStats kStatistics(const PackModel& pack);

// An 8-bit RGB picture of k, row-major, top row first: one pixel per cell (JointRgba;
// width = grid columns, height = grid rows) or a 2 x 2 square per cell (PerChannel: channel
// c at (2 col + c % 2, 2 row + c / 2)). Pca blocks run along a viridis-like ramp from k = 1
// (dark violet) to the pack's largest k (yellow); Empty blocks are near-black, Constant grey.
std::vector<uint8_t> kMapRgb(const PackModel& pack, int& width, int& height);

inline constexpr uint8_t kMapEmptyGrey = 16;
inline constexpr uint8_t kMapConstantGrey = 128;

} // namespace eigenpack
