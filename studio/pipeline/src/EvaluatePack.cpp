#include "eigenpack/pipeline/EvaluatePack.h"

#include "eigenpack/core/MeasureViews.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"

#include <string>

namespace eigenpack {

SetMetrics evaluatePack(const PackModel& pack, const ImageSet& truth, const EvaluateOptions& options) {
    if (truth.size() != pack.viewCount())
        throw Error("evaluate: the view set has " + std::to_string(truth.size()) + " views, the pack " +
                    std::to_string(pack.viewCount()));
    if (truth.width() != pack.imageWidth || truth.height() != pack.imageHeight)
        throw Error("evaluate: the views are " + std::to_string(truth.width()) + " x " +
                    std::to_string(truth.height()) + ", the pack's " + std::to_string(pack.imageWidth) +
                    " x " + std::to_string(pack.imageHeight));
    MeasureOptions m;
    m.views = options.views;
    m.ssims = options.ssims;
    m.threads = options.threads;
    m.progress = options.progress;
    return measureViews(
        truth,
        [&](int view, ImageRGBA& out) {
            reconstructView(pack, view, out);
            if (options.seams && options.seams->mode != SeamMode::Off)
                smoothSeams(out, pack.cellSize, *options.seams);
            if (options.deblock) deblockCells(out, pack.cellSize, *options.deblock);
        },
        m);
}

} // namespace eigenpack
