#include "ImageFolderLoader.h"

#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/player/Error.h"

namespace eigenpack::studio {

void ImageFolderLoader::start(const std::filesystem::path& dir, std::optional<ImportLayout> layout) {
    {
        std::lock_guard lock(mMutex);
        mResult.reset();
        mDone = mTotal = 0;
    }
    mWorker.submit([this, dir, layout](const std::atomic<bool>& cancel) {
        Result r;
        r.dir = dir;
        try {
            auto progress = [&](int done, int total) {
                if (cancel) throw Error("image folder load cancelled"); // the loaders let callbacks cancel
                std::lock_guard lock(mMutex);
                mDone = done;
                mTotal = total;
            };
            r.set = std::make_shared<const ImageSet>(layout ? importImages(dir, *layout, progress)
                                                            : loadImageSet(dir, progress));
        } catch (const std::exception& e) {
            if (cancel) return; // superseded by a newer load
            r.error = e.what();
        }
        std::lock_guard lock(mMutex);
        mResult = std::move(r);
    });
}

std::optional<ImageFolderLoader::Result> ImageFolderLoader::take() {
    std::lock_guard lock(mMutex);
    std::optional<Result> r = std::move(mResult);
    mResult.reset();
    return r;
}

bool ImageFolderLoader::busy() {
    if (mWorker.busy()) return true;
    std::lock_guard lock(mMutex);
    return mResult.has_value();
}

std::pair<int, int> ImageFolderLoader::progress() {
    std::lock_guard lock(mMutex);
    return {mDone, mTotal};
}

} // namespace eigenpack::studio
