#include "eigenpack/core/MeasureViews.h"

#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"

#include <mutex>
#include <string>

namespace eigenpack {

SetMetrics measureViews(const ImageSet& reference, const std::function<void(int, ImageRGBA&)>& produce,
                        const MeasureOptions& options) {
    std::vector<int> views = options.views;
    if (views.empty())
        for (int v = 0; v < reference.size(); ++v)
            views.push_back(v);
    if (views.empty()) throw Error("measure views: empty image set");
    for (int v : views)
        if (v < 0 || v >= reference.size())
            throw Error("measure views: view " + std::to_string(v) + " is not in the set of " +
                        std::to_string(reference.size()));
    // Per-view slots filled in any order, summarised in list order: the figures do not depend on
    // the thread count.
    std::vector<ViewMetrics> metrics(views.size());
    std::vector<ImageRGBA> buffers(size_t(parallelThreads(options.threads)));
    std::mutex progressLock;
    int done = 0;
    parallelFor(
        views.size(),
        [&](size_t i, int worker) {
            ImageRGBA& out = buffers[size_t(worker)];
            produce(views[i], out);
            metrics[i] = measureView(reference.images[size_t(views[i])], out, options.ssims);
            if (options.progress) {
                std::lock_guard lock(progressLock);
                options.progress(++done, int(views.size()));
            }
        },
        options.threads);
    return summarize(std::move(metrics));
}

} // namespace eigenpack
