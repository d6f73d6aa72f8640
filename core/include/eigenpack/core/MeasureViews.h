// Metrics over a view set: every view produced one at a time (a reconstruction, a codec's decode)
// and measured against its reference, on parallelFor's threads. The one metrics-over-views loop
// of eval, report, compare, the codec baselines and the studio (evaluatePack in the pipeline is
// it with a pack's reconstruction as the producer).
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/Metrics.h"

#include <functional>
#include <vector>

namespace eigenpack {

struct MeasureOptions {
    std::vector<int> views;        // indices into the reference set; empty: every view, in order
    SsimSet ssims = SsimSet::Both; // which SSIMs (measureView)
    int threads = 0;               // parallelFor's: 0 = hardware concurrency
    // Called after each measured view with (views done, views to measure), under a lock, from
    // whichever thread measured it.
    std::function<void(int done, int total)> progress;
};

// SetMetrics of the listed views (SetMetrics::views[i] is options.views[i], so the worst-view
// indices are positions in that list). produce(view, out) fills `out` (the worker's own buffer,
// reused) and is called concurrently. An exception of produce or of the metrics (e.g. a size
// mismatch) reaches the caller: the one of the lowest list position (parallelFor).
SetMetrics measureViews(const ImageSet& reference,
                        const std::function<void(int view, ImageRGBA& out)>& produce,
                        const MeasureOptions& options = {});

} // namespace eigenpack
