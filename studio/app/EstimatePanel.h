// Live estimates panel: pack bytes by section, predicted and measured quality, reconstruction
// time / FPS, bake-time estimate, and the quality-against-bytes curve with the current setting
// marked. Shows the latest Analysis result; says when it is stale and what is running.
//
// Runtime (player) figures: for each new result, the pack is serialised and read back as a
// runtime player reads it (PlayerPack), and the panel shows what the GL / WebGL player would hold
// and read (estimateRuntime: the code that plans the allocation), the modelled frame time per
// device class, and the GL player's reconstruction measured on the studio's own GL context. That
// measured figure is the panel's FPS; the CPU reference time stays, labelled as such.
#pragma once

#include "eigenpack/player/RuntimeEstimate.h"

#include <cstddef>
#include <memory>
#include <string>

namespace eigenpack::studio {

struct App;
struct AnalysisResult;

// What the runtime player needs for one analysis result (EstimatePanel::runtimeFigures).
struct StudioRuntimeFigures {
    bool valid = false;       // estimate below is for `result`
    std::string error;        // building the PlayerPack or the estimate failed (valid false)
    RuntimeEstimate estimate; // in the format the player picks (PlayerPack::recommendedGpuFormat)
    // The GL player's reconstruction on the studio's context (gl::GlReconstructor, fragment pass).
    bool measured = false;
    std::string measureError; // why not measured
    double glMs = 0;          // mean reconstruct() time over glFrames calls, glFinish-bounded
    int glFrames = 0;
    int glView = 0;        // the stored view whose coefficients were uploaded
    double decodeMs = 0;   // decodeScores + fillCoefficients of that view (the per-view CPU work)
    size_t glGpuBytes = 0; // GlReconstructor::gpuBytes(): what it allocated
    int glWidth = 0, glHeight = 0;
    std::string renderer; // GL_RENDERER
    double glFps() const { return glMs > 0 ? 1000.0 / glMs : 0.0; }
};

struct EstimatePanel {
    void draw(App& app);
    // The analysis stage and progress bar (also used in the status bar and the compare panel).
    static void drawStatus(App& app);
    // The runtime figures of the current analysis result, computed (and the GL reconstruction
    // measured) once per result. Main thread only, with the studio's GL context current.
    const StudioRuntimeFigures& runtimeFigures(App& app);

  private:
    void drawCurve(App& app, float width, float height);
    void drawRuntime(App& app);

    std::shared_ptr<const AnalysisResult> mRuntimeFor; // the result mRuntime describes
    StudioRuntimeFigures mRuntime;
};

// "12.3 MB", "456 KB", "789 B" (decimal units).
const char* formatBytes(double bytes, char* buffer, int size);

} // namespace eigenpack::studio
