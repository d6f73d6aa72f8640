// Compare view: ground truth | reconstruction | error heat map | k per cell, side by side for the
// same stored view, zoomed and panned together with nearest filtering so cell seams show; a
// toggle applies the project's seam smoothing (or band smoothing when the project has none).
// The pictures come from the latest Analysis result (the reconstruction of one view is a few ms,
// done here on the UI thread when the view, the result or the toggle changes).
#pragma once

#include "Analysis.h"
#include "GlTexture.h"
#include "eigenpack/core/Metrics.h"

namespace eigenpack::studio {

struct App;

struct ComparePanel {
    float zoom = 1;
    float centreX = 0.5f, centreY = 0.5f; // of the visible window, in texture coordinates
    bool smoothing = false;
    GlTexture truth, reconstruction, error, kMap;
    ViewMetrics metrics;
    int shownView = -1;
    std::shared_ptr<const AnalysisResult> shownResult; // held so a new result never reuses its address
    bool shownSmoothing = false;

    void draw(App& app);
    void update(App& app); // rebuilds the four pictures when their inputs changed

  private:
    bool mHaveTextures = false;
};

} // namespace eigenpack::studio
