// The stored renders of a pack (an image set's view_NNNN.png, in view order), for the player's
// error overlay: one view at a time is decoded and uploaded (linear, premultiplied RGBA8, as the
// reconstruction), so the player keeps only the file names.
#pragma once

#include "eigenpack/player/gl/GlApi.h"

#include <filesystem>
#include <vector>

namespace eigenpack::desktop {

class ReferenceViews {
  public:
    // Lists DIR/view_NNNN.png. Throws Error when the directory has none or not viewCount of them.
    ReferenceViews(const std::filesystem::path& dir, int viewCount);
    ReferenceViews(const ReferenceViews&) = delete;
    ReferenceViews& operator=(const ReferenceViews&) = delete;
    ~ReferenceViews();

    // The GL texture of stored view `view` (loaded on first use after a change). Throws Error
    // for an unreadable PNG.
    GLuint texture(int view);
    int loadedView() const { return mLoaded; }

  private:
    std::vector<std::filesystem::path> mFiles;
    GLuint mTexture = 0;
    int mLoaded = -1;
};

} // namespace eigenpack::desktop
