// Bake and export: renders every view (renderViews), bakes the pack with the project's settings
// (bakeProject: the function `eigenpack bake PROJECT` calls, rate-distortion budget included), writes it
// (and the images as EXR / PNG when asked), on a background worker with a progress bar per stage
// and Cancel; a summary when done.
#pragma once

#include "BackgroundJobs.h"
#include "eigenpack/core/Estimate.h"

#include <atomic>
#include <map>
#include <mutex>
#include <string>

namespace eigenpack::studio {

struct App;

struct BakeStageProgress {
    int done = 0, total = 0;
    double seconds = 0;
};

enum class BakeState { Idle, Running, Done, Cancelled, Failed };
const char* toString(BakeState s);

struct BakeSummary {
    uint64_t packBytes = 0;
    PackKStats k;
    double predictedPsnr = 0; // RGBA, from the discarded eigenvalues
    // Over every view of the written pack (evaluatePack: the set PSNR, RGB; mean Gaussian-11 SSIM).
    double measuredPsnr = 0, measuredSsim = 0;
    // The rate-distortion budget, when on: its target, what the planner chose and predicted (RGB).
    bool rd = false;
    std::string rdTarget;
    float scoreStep = 0;
    bool quantizedBasis = false;
    double rdPredictedPsnr = 0;
    double seconds = 0;
    int views = 0;
    std::string packPath, imagesPath;
};

struct BakePanel {
    std::string packPath; // empty: <project folder>/<name>.pack
    bool exportImages = false;
    std::string imagesPath; // empty: <project folder>/<name>_views
    bool exr = true, png = false;

    BakePanel() = default;
    ~BakePanel() { mCancel = true; } // the worker (destroyed next) then joins a stopping bake
    BakePanel(const BakePanel&) = delete;
    BakePanel& operator=(const BakePanel&) = delete;

    void draw(App& app);
    void start(App& app);
    void cancel();
    bool busy() { return mWorker.busy(); }

    // Snapshot for the UI / state dump.
    struct Snapshot {
        BakeState state = BakeState::Idle;
        std::string stage, error;
        std::map<std::string, BakeStageProgress> stages;
        BakeSummary summary;
    };
    Snapshot snapshot();

  private:
    void setStage(const std::string& stage, int done, int total, double seconds);

    std::mutex mMutex;
    Snapshot mState; // guarded
    std::atomic<bool> mCancel{false};
    Worker mWorker; // last
};

} // namespace eigenpack::studio
