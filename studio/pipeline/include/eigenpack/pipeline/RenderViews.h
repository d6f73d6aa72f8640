// Step 1 of the pipeline: ray-cast a project's views. The one render-every-view loop of the CLI
// (`render`, `bake PROJECT`, `report PROJECT`), the studio's bake and its live analysis.
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/renderer/Volume.h"

#include <atomic>
#include <functional>

namespace eigenpack {

struct RenderViewsControl {
    // Checked before each view: when it reads true, renderViews throws Error("render cancelled").
    const std::atomic<bool>* cancel = nullptr;
    // Called after each view with (views done, view count), on the calling thread.
    std::function<void(int done, int total)> progress;
    // When set, receives the rays and samples of all views (RayCaster::render's, summed).
    RenderStats* stats = nullptr;
};

// Ray-casts every view of `views` at the project's image size with its transfer function and
// render settings, in view order (each view on all cores). The images do not depend on the
// thread count. `volume` is the project's (loadProjectVolume), borrowed for the call.
ImageSet renderViews(const Project& project, const Volume& volume, const ViewSet& views,
                     const RenderViewsControl& control = {});

// The same over all of the project's views (projectViewSet).
ImageSet renderViews(const Project& project, const Volume& volume, const RenderViewsControl& control = {});

} // namespace eigenpack
