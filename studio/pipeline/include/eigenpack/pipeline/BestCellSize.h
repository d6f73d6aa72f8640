// The budget chooses the cell size: one cell size for the whole pack, the one whose pack is best
// at the budget (issue 16 item 3). Per-region cell sizes were measured first and buy at most
// +0.26 dB over this on the shared volumes (docs/compression.md, "Adaptive cells and inter-view
// prediction: measured first"), so the pack format keeps one cell size.
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/pipeline/BakeProject.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace eigenpack {

// One cell size tried: its pack's size and its quality over every view, or why it has none.
struct CellSizeTrial {
    int cellSize = 0;
    std::string failed;       // non-empty: this size could not be baked (bakeProject's Error text)
    uint64_t bytes = 0;       // the pack file
    double predictedPsnr = 0; // the planner's (RGB), dB
    double psnr = 0;          // measured: evaluatePack's set PSNR over all views (what eval prints)
};

struct BestCellSizeBake {
    BakedPack baked; // the pack kept (bakeProject at its cell size, byte for byte)
    int cellSize = 0;
    bool reached = true; // PSNR target: whether the kept pack reaches it (else the highest PSNR)
    std::vector<CellSizeTrial> trials; // one per size, in the order asked
};

// Bakes `views` with request's budget (which must be active) at each of `cellSizes` and keeps,
// for a byte budget, the pack of the highest measured PSNR; for a PSNR target, the smallest pack
// whose measured PSNR reaches it, or the highest PSNR when none does. Ties go to the earlier size.
// A size whose bake fails (a byte budget below its pack with no components, or any other
// Error of bakeProject's at that size) is a trial with `failed` set; only when every size fails is that
// an Error, naming each size's reason.
// Measured rather than predicted: the planner's prediction of transform-coded rows in large cells
// runs up to about 0.5 dB above the pack (docs/compression.md), which could pick the wrong size.
// Costs one bake and one reconstruction of every view per size. `tried` (optional) is told of
// each size as it is done. Throws Error for an empty list, a size below 1, a budget that is off,
// or (bakeProject's) bad settings or an impossible budget.
BestCellSizeBake bakeBestCellSize(const ImageSet& views, const BakeRequest& request,
                                  const std::vector<int>& cellSizes, const BakeProgress& progress = {},
                                  const std::function<void(const CellSizeTrial&)>& tried = {});

} // namespace eigenpack
