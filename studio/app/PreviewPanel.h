// Preview panel: an orbit view of the volume ray-cast live on a background worker (mouse drag
// orbits, wheel zooms, arrow keys step), progressive (a low-resolution frame at once, refined
// once the camera and transfer function have been still for a moment), with the view set's
// camera directions drawn over it and a stored view to inspect.
#pragma once

#include "BackgroundJobs.h"
#include "GlTexture.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/Image.h"
#include "eigenpack/renderer/RayCaster.h"

#include <memory>
#include <mutex>
#include <string>

namespace eigenpack::studio {

struct App;

struct PreviewPanel {
    static constexpr int kLowResolution = 96;
    static constexpr int kHighResolution = 320;
    static constexpr double kRefineAfterSeconds = 0.25;

    float azimuthDeg = 30, elevationDeg = 20, zoom = 1;
    bool showViewSet = true;
    bool showStoredView = false; // show the analysed render of the selected view instead
    GlTexture texture;
    GlTexture storedTexture;
    const void* storedTextureSource = nullptr;
    int storedTextureView = -1;
    double lastRenderMs = 0;
    int lastResolution = 0;

    // Draws the preview image into the current window at `side` pixels (shared with the TF panel).
    void drawImage(App& app, float side, bool interactive);
    void draw(App& app);
    // Every frame, panel visible or not: submit / refine renders, upload finished frames.
    void update(App& app);
    bool busy() { return mKey.empty() || mWorker.busy() || !mRefined; }

  private:
    struct Frame {
        ImageRGBA image;
        int resolution = 0;
        double ms = 0;
        uint64_t sequence = 0;
    };
    // Touched only by jobs (one at a time on mWorker).
    struct RenderContext {
        std::shared_ptr<const Volume> volume;
        std::string tfKey, settingsKey;
        std::unique_ptr<RayCaster> caster;
    };

    std::string mKey;
    double mKeyTime = 0;
    bool mRefined = true;
    uint64_t mUploaded = 0;
    ViewSet mViewSet;
    std::string mViewSetKey;

    std::mutex mMutex;
    Frame mFrame; // guarded by mMutex
    RenderContext mContext;
    Worker mWorker; // last
};

} // namespace eigenpack::studio
