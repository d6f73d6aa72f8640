// The codec baselines of the quality chart (CodecBaselines.h: ASTC 4x4 / 6x6 / 8x8 / 12x12, BC1,
// JPEG, WebP, the 8-bit input) run on the analysis' views in a background Worker: on at most
// `maxViews` of them, spread evenly (the chart scales the bytes to the whole view set and says so).
// A new request (other images or another subset size) cancels the running one; results come back
// through snapshot(). No GUI.
#pragma once

#include "BackgroundJobs.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/io/CodecBaselines.h"

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace eigenpack::studio {

class CodecBaselineJob {
  public:
    struct Snapshot {
        std::vector<ComparePoint> points;       // of the latest finished run
        int views = 0;                          // views that run used (0: none finished)
        std::shared_ptr<const ImageSet> source; // the images it ran on
        std::string stage;                      // the codec running now, "" when none
        std::string error;
    };

    CodecBaselineJob() = default;
    ~CodecBaselineJob() { mWorker.cancel(); }
    CodecBaselineJob(const CodecBaselineJob&) = delete;
    CodecBaselineJob& operator=(const CodecBaselineJob&) = delete;

    // Starts a run when (images, maxViews) differ from the last request; images null: nothing.
    void request(std::shared_ptr<const ImageSet> images, int maxViews, CodecBaselineSettings settings = {});
    Snapshot snapshot();
    bool busy() { return mWorker.busy(); }
    // True when a run for (images, maxViews) has finished, successfully or not.
    bool isFor(const ImageSet* images, int maxViews);

  private:
    std::mutex mMutex;
    Snapshot mState;                          // guarded
    std::shared_ptr<const ImageSet> mDoneFor; // guarded: the images the last finished run was for
    int mDoneViews = 0;                       // guarded: the maxViews it ran with
    // UI thread only.
    std::shared_ptr<const ImageSet> mRequested;
    int mRequestedViews = 0;
    Worker mWorker; // last
};

} // namespace eigenpack::studio
