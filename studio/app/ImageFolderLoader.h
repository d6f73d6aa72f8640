// Loads an image-set folder (loadImageSet) on a background worker, so opening 900 EXR views
// does not freeze the UI. The UI thread starts a load, polls progress, and takes the result once.
// A folder without manifest.json is imported with a layout (importImages, ImageFolderImport.h).
#pragma once

#include "BackgroundJobs.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/io/ImageFolderImport.h"

#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace eigenpack::studio {

struct ImageFolderLoader {
    struct Result {
        std::filesystem::path dir;
        std::shared_ptr<const ImageSet> set; // null on failure
        std::string error;                   // names the file (Error from loadImageSet)
    };

    // Replaces (cancels) a load in progress. With a layout: imports the folder's images.
    void start(const std::filesystem::path& dir, std::optional<ImportLayout> layout = std::nullopt);
    std::optional<Result> take();   // the finished load, once
    bool busy();                    // loading, or a result not taken yet
    std::pair<int, int> progress(); // images done, total

  private:
    std::mutex mMutex;
    std::optional<Result> mResult; // guarded
    int mDone = 0, mTotal = 0;     // guarded
    Worker mWorker;                // last
};

} // namespace eigenpack::studio
