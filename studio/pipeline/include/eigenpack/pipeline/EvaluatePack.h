// Step 3 of the pipeline: a pack's quality over a view set. The one metrics-over-views of `eval`,
// `report`, `compare`, the studio's bake summary and its live analysis (all of them through
// measureViews, MeasureViews.h, as are the codec baselines): the set PSNR is Metrics.h setPsnr,
// docs/metrics.md.
#pragma once

#include "eigenpack/core/Deblock.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/Smoothing.h"
#include "eigenpack/player/PackModel.h"

#include <functional>
#include <vector>

namespace eigenpack {

struct EvaluateOptions {
    std::vector<int> views;               // view indices (the pack's and the set's); empty: all
    const SeamSmoothing* seams = nullptr; // applied to every reconstruction when given (borrowed)
    const DeblockSettings* deblock = nullptr;
    SsimSet ssims = SsimSet::Both;                     // which SSIMs (Metrics.h measureView)
    int threads = 0;                                   // parallelFor's: 0 = hardware concurrency
    std::function<void(int done, int total)> progress; // after each view, under a lock
};

// Reconstructs the listed views of `pack` (reference CPU path, then seams / deblocking as given)
// and measures them against `truth`. Throws Error when the pack and the set differ in view count
// or image size, or for a view index outside them.
SetMetrics evaluatePack(const PackModel& pack, const ImageSet& truth, const EvaluateOptions& options = {});

} // namespace eigenpack
