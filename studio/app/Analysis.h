// The live estimates pipeline, run on a background Worker and never blocking the UI.
//
// What is estimated on what: the analysis renders the project's view set (every
// `azimuthStride`-th azimuth; 1 = all views, the default) at the project's image size, bakes it
// ONCE with the project's bake settings but a fixed generous k (kAnalysisK or more), and then for
// every budget change calls rebudget() (instant). The pack bytes shown are
// packFileSize(rebudget(full, budget)): with stride 1 exactly the size the bake will write for
// the current settings. Quality is predicted from the discarded eigenvalues (Estimate.h,
// RGBA MSE) and measured on a sample of views (RGB PSNR / SSIM, seam smoothing applied as set).
// Each stage is cached by a key of the settings it depends on, so a budget change skips render
// and PCA, a cell-size change skips the render.
//
// With the project's rate-distortion budget on (Project.h RdBudgetSettings), the bake uses
// exactly rd.maxK components (as `eigenpack bake` does), an RdPlanner over it is built once and
// cached, and each target is planner.pack(): the model shown is then the v2 pack the bake writes
// (byte-exact with stride 1), and the curve is a sweep of byte budgets. A target's answer comes
// in two steps of one job: first the planner's plan (an allocation over the cached hulls, no
// coding: the bytes are the plan's estimate, rdExact false), published as soon as the sample is
// measured, then the same result with the pack coded (exact bytes and sections, rdExact true).
#pragma once

#include "BackgroundJobs.h"
#include "Document.h"
#include "QualityChart.h"
#include "eigenpack/core/Estimate.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/player/PackModel.h"

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace eigenpack::studio {

inline constexpr int kAnalysisK = 64;

struct AnalysisInput {
    Project project;
    std::shared_ptr<const Volume> volume;
    std::shared_ptr<const ImageSet> imageFolder; // used instead of rendering when set
    int azimuthStride = 1;
    int sampleViews = 12;
};

struct AnalysisKeys {
    std::string images; // what the renders depend on
    std::string bake;   // + cell grid, channel mode, storage, thresholds, k
    std::string result; // + budget, seams, sampling
};
AnalysisKeys analysisKeys(const AnalysisInput& in);
// The k the analysis bakes with for these settings (enough for every budget in the sweep; with
// the rate-distortion budget on, exactly its maxK).
int analysisK(const BudgetSettings& budget);
int analysisK(const Project& project);

struct AnalysisResult {
    std::string key;
    std::shared_ptr<const ImageSet> images; // ground truth of the analysed views
    std::shared_ptr<const PackModel> full;  // baked with analysisK components
    std::shared_ptr<const PackModel> model; // rebudget(full, project budget), or the rate-distortion pack
    PackEstimate estimate;                  // of `model` (sections from the serialised pack when rd)
    std::vector<QualityPoint> curve; // qualityCurve(full, budget); rd: the byte-budget sweep (RGB PSNR)
    // Rate-distortion budget (rd = true): what the planner chose and predicted (RGB, all views).
    bool rd = false;
    float rdScoreStep = 0;
    bool rdQuantizedBasis = false;
    RdPrediction rdPredicted;
    // For the quality chart: the budget sweep and the current setting, bytes for the analysed
    // views, PSNR on RGB predicted for all views and measured (10 log10(1 / mean MSE)) on the
    // sample views without seam smoothing, as the codec baselines are measured.
    std::vector<QualityChartInput::Sweep> chartSweep;
    QualityChartInput::Sweep chartCurrent;
    int kBaked = 0;
    int analysedViews = 0, projectViews = 0;
    std::vector<int> sampleViews; // indices into images
    double measuredPsnr = 0;      // the set PSNR (RGB) of the sample, seams as set (evaluatePack)
    double measuredSsim = 0;      // Gaussian11, mean over the sample
    double measuredRgbaPsnr = 0;  // from the mean RGBA MSE over the sample, no smoothing (vs predicted)
    double reconstructMs = 0;     // reconstructView (reference CPU) per frame, mean over the sample
    double smoothMs = 0;          // smoothSeams per frame (0 when off)
    // Wall-clock seconds of this result's job: the budget stage (rd: planner.pack for the target,
    // the sweep too when the planner was new) and the whole job (render / PCA skipped when cached,
    // budget, sample measurements) -- what moving the budget costs.
    double budgetSeconds = 0, jobSeconds = 0;
    // The job until its first answer was published (rd: the plan's estimate, before the coding).
    double answerSeconds = 0;
    // rd: the pack coded (estimate.packBytes / sections are the file's) or still the plan's
    // estimate (rdEstimatedBytes, sections one "estimate" row); file is the coded pack.
    bool rdExact = false;
    double rdEstimatedBytes = 0;
    std::shared_ptr<const std::vector<std::byte>> file;
    std::shared_ptr<const RdPlanner> rdPlanner; // rd: the planner that made rdPlan (for the coding)
    RdPlan rdPlan;
    bool rdPlannerReused = false; // rd: the cached planner (its costs and hulls) answered
    int rdStepsCosted = 0;        // rd: score steps costed by this job (0 when all were cached)
    double rdCodingSeconds = 0;   // rd: coding the target's pack (truncate, quantise, serialise)
    BakeTiming measured;          // render / PCA time of the analysis itself
    BakeTiming bakeEstimate;      // extrapolated to the full project (Estimate.h)
};

struct AnalysisStatus {
    std::string stage; // "render", "pca", "estimate", "" when idle
    int done = 0, total = 0;
    std::string error; // of the last job for the current settings
};

class Analysis {
  public:
    // Every frame: starts a job once the settings' keys have been stable for `debounceSeconds`
    // and differ from what was last submitted.
    void update(const AnalysisInput& input, double now, double debounceSeconds = 0.25);
    // A job runs or waits, or the settings changed and one is about to start.
    bool busy();
    bool upToDate(); // the latest result is for the current settings
    AnalysisStatus status();
    std::shared_ptr<const AnalysisResult> result();

  private:
    void run(const AnalysisInput& in, const AnalysisKeys& keys, const std::atomic<bool>& cancel);
    // The stages of run(), on the worker; each takes its cached result when the keys match.
    std::shared_ptr<const ImageSet> renderStage(const AnalysisInput& in, const AnalysisKeys& keys,
                                                const std::atomic<bool>& cancel, BakeTiming& measured);
    std::shared_ptr<const PackModel> bakeStage(const AnalysisInput& in, const AnalysisKeys& keys,
                                               const std::shared_ptr<const ImageSet>& images,
                                               const std::atomic<bool>& cancel, BakeTiming& measured);
    // False when cancelled.
    bool rdBudgetStage(const AnalysisInput& in, const AnalysisKeys& keys,
                       const std::shared_ptr<const PackModel>& full, AnalysisResult& result,
                       const std::atomic<bool>& cancel);
    // [stage 5, rd] the answer's pack coded: a copy of `answer` with the exact bytes (and, when
    // the coder needed a smaller allocation, its pack re-measured). Null when cancelled.
    std::shared_ptr<AnalysisResult> rdCodingStage(const AnalysisInput& in, const AnalysisResult& answer,
                                                  const std::atomic<bool>& cancel);
    void setStage(const char* stage, int done, int total);

    std::mutex mMutex; // guards everything below that the job touches
    std::string mImagesKey, mBakeKey;
    std::shared_ptr<const ImageSet> mImages;
    std::shared_ptr<const PackModel> mFull;
    BakeTiming mMeasured;
    // Rate-distortion planner over mPlannerFull (which it references) and its budget sweep.
    std::string mPlannerKey;
    std::shared_ptr<const PackModel> mPlannerFull;
    std::shared_ptr<const RdPlanner> mPlanner;
    std::vector<QualityPoint> mRdCurve;
    std::vector<QualityChartInput::Sweep> mRdSweep;
    std::shared_ptr<const AnalysisResult> mResult;
    AnalysisStatus mStatus;

    // UI thread only.
    std::string mCurrentKey, mSubmittedKey, mSeenKey;
    double mSeenSince = 0;

    Worker mWorker; // last: joined first, before the state its jobs use goes away
};

} // namespace eigenpack::studio
