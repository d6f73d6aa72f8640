// Codec baselines in the background (see CodecBaselineJob.h).
#include "CodecBaselineJob.h"

#include "QualityChart.h"
#include "eigenpack/player/Error.h"

namespace eigenpack::studio {

void CodecBaselineJob::request(std::shared_ptr<const ImageSet> images, int maxViews,
                               CodecBaselineSettings settings) {
    if (!images || images->size() == 0) return;
    if (images == mRequested && maxViews == mRequestedViews) return;
    mRequested = images;
    mRequestedViews = maxViews;
    mWorker.submit([this, images, maxViews, settings](const std::atomic<bool>& cancel) {
        try {
            ImageSet subset;
            const std::vector<int> pick = spreadViews(images->size(), maxViews);
            std::vector<std::array<float, 2>> azEl;
            for (int v : pick) {
                subset.images.push_back(images->images[size_t(v)]);
                azEl.push_back({images->viewSet[v].azimuthDeg, images->viewSet[v].elevationDeg});
            }
            subset.viewSet = ViewSet(images->viewSet.settings(), azEl);
            std::vector<ComparePoint> points =
                codecBaselines(subset, settings, [&](const std::string& label) {
                    if (cancel) throw Error("codec baselines cancelled");
                    std::lock_guard lock(mMutex);
                    mState.stage = label;
                });
            std::lock_guard lock(mMutex);
            mState.points = std::move(points);
            mState.views = int(pick.size());
            mState.source = images;
            mState.stage.clear();
            mState.error.clear();
            mDoneFor = images;
            mDoneViews = maxViews;
        } catch (const std::exception& e) {
            std::lock_guard lock(mMutex);
            mState.stage.clear();
            if (!cancel) {
                mState.error = e.what();
                mDoneFor = images; // finished, with an error: nothing to wait for
                mDoneViews = maxViews;
            }
        }
    });
}

CodecBaselineJob::Snapshot CodecBaselineJob::snapshot() {
    std::lock_guard lock(mMutex);
    return mState;
}

bool CodecBaselineJob::isFor(const ImageSet* images, int maxViews) {
    std::lock_guard lock(mMutex);
    return images && mDoneFor.get() == images && mDoneViews == maxViews;
}

} // namespace eigenpack::studio
