// The live estimates pipeline (see Analysis.h).
// [SECTION] index: view subset + keys | update / status (UI thread) | run: [stage 1] render,
//                  [stage 2] bake with a generous k, [stage 3] budget, curve, sample measurements
#include "Analysis.h"

#include "RdBudget.h"
#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/core/Smoothing.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

namespace eigenpack::studio {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The analysed views: every stride-th azimuth of each elevation row (all views for stride 1).
ViewSet analysisViewSet(const ViewSet& full, int stride) {
    if (stride <= 1 || !full.isGrid()) return full;
    std::vector<std::array<float, 2>> azEl;
    const int azimuths = full.settings().azimuthCount;
    for (const View& v : full.views())
        if ((v.index % azimuths) % stride == 0) azEl.push_back({v.azimuthDeg, v.elevationDeg});
    return ViewSet(full.settings(), azEl);
}

// The set PSNR (RGB) of the model on the sample views, as the codec baselines measure it (no
// seam smoothing): the pipeline's evaluation without SSIM.
double samplePsnr(const PackModel& model, const ImageSet& images, const std::vector<int>& sample) {
    EvaluateOptions eo;
    eo.views = sample;
    eo.ssims = SsimSet::None;
    return evaluatePack(model, images, eo).psnrOverall;
}

// Every block's k (the allocation rdPredict takes).
std::vector<int> blockKs(const PackModel& model) {
    std::vector<int> k;
    for (const BlockModel& b : model.blocks)
        k.push_back(b.k);
    return k;
}

constexpr int kSweepPoints = 14;         // rate-distortion sweep: byte budgets
constexpr int kMeasuredSweepPoints = 16; // fixed k / explained variance: at most this many measured

} // namespace

int analysisK(const BudgetSettings& budget) {
    return std::max({kAnalysisK, budget.maxK, budget.mode == BudgetMode::FixedK ? budget.fixedK : 0});
}

int analysisK(const Project& project) {
    return project.rdBudget.active() ? project.rdBudget.maxK : analysisK(project.bake.budget);
}

AnalysisKeys analysisKeys(const AnalysisInput& in) {
    const nlohmann::json j = projectToJson(in.project);
    nlohmann::json images = {{"volume", j["volume"]},     {"transfer_function", j["transfer_function"]},
                             {"view_set", j["view_set"]}, {"image", j["image"]},
                             {"render", j["render"]},     {"stride", in.azimuthStride}};
    if (!in.project.volume.isPhantom())
        images["resolved"] = in.project.resolve(in.project.volume.path).string();
    if (in.imageFolder)
        images = {{"image_folder", reinterpret_cast<uintptr_t>(in.imageFolder.get())},
                  {"stride", in.azimuthStride}};
    // The PCA depends on the data pointer too: a reloaded volume (new value window) re-renders.
    images["volume_ptr"] = reinterpret_cast<uintptr_t>(in.volume.get());
    nlohmann::json bake = j["bake"];
    bake.erase("budget");
    bake.erase("rate_distortion");
    bake["constant_threshold"] = in.project.bake.budget.constantThreshold;
    bake["transparent_alpha"] = in.project.bake.budget.transparentAlpha;
    bake["k"] = analysisK(in.project);
    nlohmann::json result = {{"budget", j["bake"]["budget"]},
                             {"rate_distortion", j["bake"].value("rate_distortion", nlohmann::json())},
                             {"seams", j["seams"]},
                             {"sample", in.sampleViews}};
    AnalysisKeys k;
    k.images = images.dump();
    k.bake = k.images + bake.dump();
    k.result = k.bake + result.dump();
    return k;
}

void Analysis::update(const AnalysisInput& input, double now, double debounceSeconds) {
    const AnalysisKeys keys = analysisKeys(input);
    mCurrentKey = keys.result;
    if (keys.result != mSeenKey) {
        mSeenKey = keys.result;
        mSeenSince = now;
    }
    if (keys.result == mSubmittedKey || now - mSeenSince < debounceSeconds) return;
    mSubmittedKey = keys.result;
    {
        std::lock_guard lock(mMutex);
        mStatus.error.clear();
    }
    mWorker.submit([this, input, keys](const std::atomic<bool>& cancel) { run(input, keys, cancel); });
}

bool Analysis::busy() {
    // Before the first update() nothing has been asked for yet, but it will be: count as busy.
    return mCurrentKey.empty() || mWorker.busy() || mCurrentKey != mSubmittedKey;
}

bool Analysis::upToDate() {
    std::lock_guard lock(mMutex);
    return mResult && mResult->key == mCurrentKey;
}

AnalysisStatus Analysis::status() {
    std::lock_guard lock(mMutex);
    return mStatus;
}

std::shared_ptr<const AnalysisResult> Analysis::result() {
    std::lock_guard lock(mMutex);
    return mResult;
}

void Analysis::setStage(const char* stage, int done, int total) {
    std::lock_guard lock(mMutex);
    mStatus.stage = stage;
    mStatus.done = done;
    mStatus.total = total;
}

// [stage 1] render the analysed views (or take the image folder's); cached by keys.images.
std::shared_ptr<const ImageSet> Analysis::renderStage(const AnalysisInput& in, const AnalysisKeys& keys,
                                                      const std::atomic<bool>& cancel, BakeTiming& measured) {
    {
        std::lock_guard lock(mMutex);
        if (mImagesKey == keys.images) {
            measured.renderSeconds = mMeasured.renderSeconds;
            return mImages;
        }
    }
    auto set = std::make_shared<ImageSet>();
    const auto t0 = std::chrono::steady_clock::now();
    if (in.imageFolder) {
        set->viewSet = analysisViewSet(in.imageFolder->viewSet, in.azimuthStride);
        for (const View& v : set->viewSet.views()) {
            // Same order as the source when stride 1; else pick the matching source view.
            int src = v.index;
            if (in.azimuthStride > 1) {
                const SurroundingViews s = in.imageFolder->viewSet.surrounding(v.azimuthDeg, v.elevationDeg);
                src = s.count > 0 ? s.index[0] : 0;
            }
            set->images.push_back(in.imageFolder->images[size_t(src)]);
        }
    } else {
        RenderViewsControl control;
        control.cancel = &cancel;
        control.progress = [this](int done, int total) { setStage("render", done, total); };
        *set =
            renderViews(in.project, *in.volume,
                        analysisViewSet(projectViewSet(in.project, *in.volume), in.azimuthStride), control);
    }
    measured.renderSeconds = secondsSince(t0);
    std::lock_guard lock(mMutex);
    mImagesKey = keys.images;
    mImages = set;
    mMeasured.renderSeconds = measured.renderSeconds;
    mBakeKey.clear();
    mFull.reset();
    return set;
}

// [stage 2] bake once with a generous k (budgets are truncations of it); cached by keys.bake.
std::shared_ptr<const PackModel> Analysis::bakeStage(const AnalysisInput& in, const AnalysisKeys& keys,
                                                     const std::shared_ptr<const ImageSet>& images,
                                                     const std::atomic<bool>& cancel, BakeTiming& measured) {
    {
        std::lock_guard lock(mMutex);
        if (mImages == images && mFull && mBakeKey == keys.bake) {
            measured.pcaSeconds = mMeasured.pcaSeconds;
            return mFull;
        }
    }
    const int kBaked = analysisK(in.project);
    const RdBudgetSettings& rd = in.project.rdBudget;
    // The pipeline's bake without its budget step: with the rate-distortion budget on,
    // exactly what `eigenpack bake` bakes before planning (fullBakeSettings); else a
    // generous fixed k that every per-block budget truncates.
    BakeRequest request;
    request.bake = in.project.bake;
    request.bake.budget.mode = BudgetMode::FixedK;
    request.bake.budget.fixedK = kBaked;
    if (rd.active()) request.bake = fullBakeSettings(bakeRequest(in.project));
    // A per-block budget chooses k on RGB with separate alpha, as the bake does (the RGB-only bake,
    // then the fit): the RGB-only bake is truncated and alpha fitted after (blockBudgetStage).
    else if (request.bake.separateAlpha)
        setAlphaMode(request.bake, AlphaMode::Drop);
    BakeProgress progress;
    progress.cancel = &cancel;
    progress.report = [this](const char* stage, int done, int total) { setStage(stage, done, total); };
    const auto t0 = std::chrono::steady_clock::now();
    setStage("pca", 0, 1);
    auto full = std::make_shared<const PackModel>(bakeProject(*images, request, progress).pack);
    measured.pcaSeconds = secondsSince(t0);
    std::lock_guard lock(mMutex);
    mBakeKey = keys.bake;
    mFull = full;
    mMeasured.pcaSeconds = measured.pcaSeconds;
    return full;
}

// [stage 3, rd] planner (cached with the bake), the byte-budget sweep, the target's pack.
bool Analysis::rdBudgetStage(const AnalysisInput& in, const AnalysisKeys& keys,
                             const std::shared_ptr<const PackModel>& full, AnalysisResult& result,
                             const std::atomic<bool>& cancel) {
    AnalysisResult* r = &result;
    const ImageSet* images = result.images.get();
    const RdBudgetSettings& rd = in.project.rdBudget;
    const int samples = int(result.sampleViews.size());
    const std::vector<float> steps = rdPlannerSteps(rd);
    nlohmann::json stepsJson = steps;
    const std::string plannerKey = keys.bake + stepsJson.dump() + std::to_string(samples) +
                                   (rd.transformBasis ? " transform" : " levels");
    std::shared_ptr<const RdPlanner> planner;
    std::vector<QualityPoint> rdCurve;
    std::vector<QualityChartInput::Sweep> rdSweep;
    {
        std::lock_guard lock(mMutex);
        if (mPlannerKey == plannerKey && mPlannerFull == full) {
            planner = mPlanner;
            rdCurve = mRdCurve;
            rdSweep = mRdSweep;
        }
    }
    const RdOptions options = rdOptions(rd);
    const auto t0 = std::chrono::steady_clock::now();
    r->rdPlannerReused = planner != nullptr;
    int stepsBefore = planner ? planner->stepsCosted() : 0;
    if (!planner) {
        setStage("rd plan", 0, 1);
        planner = std::make_shared<const RdPlanner>(*full, steps, options.alphaWeight, options.int8Basis,
                                                    options.transformBasis);
        // The target's steps first: the ladder spans what it costed.
        planner->plan(options, [this](int done, int total) { setStage("rd plan", done, total); });
        const std::vector<double> budgets = rdSweepBudgets(*planner, kSweepPoints);
        // The ladder's points are plans, not coded packs: bytes are the plans' estimates (within
        // a few per cent of the coded packs', RateDistortion_test), PSNR measured on the sample
        // views of each plan's pack.
        for (size_t i = 0; i < budgets.size(); ++i) {
            if (cancel) return false;
            setStage("rd sweep", int(i), int(budgets.size()));
            RdOptions point = options;
            point.target = RdTargetKind::Bytes;
            point.bytes = budgets[i];
            RdPlan p;
            try {
                p = planner->plan(point);
            } catch (const Error&) {
                continue; // a budget below every k = 0 pack: not a point
            }
            QualityPoint q;
            q.budget = in.project.bake.budget;
            q.packBytes = uint64_t(std::llround(p.predicted.bytes));
            q.predictedPsnr = p.predicted.psnr;
            rdCurve.push_back(q);
            char label[48];
            std::snprintf(label, sizeof label, "<= %.2f MB", budgets[i] / 1e6);
            rdSweep.push_back({p.predicted.bytes, p.predicted.psnr,
                               samplePsnr(planner->planModel(p), *images, r->sampleViews), label});
        }
        if (cancel) return false;
        std::lock_guard lock(mMutex);
        mPlannerKey = plannerKey;
        mPlannerFull = full;
        mPlanner = planner;
        mRdCurve = rdCurve;
        mRdSweep = rdSweep;
    }
    setStage("estimate", 0, 1);
    // The answer: the target's plan over the cached hulls and its pack (truncated and quantised,
    // not coded); rdCodingStage codes it after the answer is shown.
    r->rdPlan = planner->plan(options);
    // As bakeProject: where the target's plan keeps every baked component of a cell while the
    // next may still pay, those cells are re-baked with more (rdPlanGrowing) over a copy of the
    // bake, so the answer is the pack `eigenpack bake` writes. Not cached: a capped target grows
    // again; the ladder above stays the capped bake's.
    if (rd.active() && !rdCappedBlocks(*planner, r->rdPlan, std::numeric_limits<int>::max()).empty()) {
        setStage("rd grow", 0, 1);
        struct Grown {
            PackModel pack;
            std::unique_ptr<RdPlanner> planner;
        };
        auto grown = std::make_shared<Grown>();
        grown->pack = *full;
        RdGrownPlan g =
            rdPlanGrowing(bakeRegrow(*images, bakeRequest(in.project)), grown->pack, steps,
                          options.alphaWeight, options.int8Basis, options.transformBasis, options);
        grown->planner = std::move(g.planner);
        planner = std::shared_ptr<const RdPlanner>(grown, grown->planner.get());
        r->rdPlan = std::move(g.plan);
    }
    r->rdPlanner = planner;
    r->rdStepsCosted = planner->stepsCosted() - stepsBefore;
    r->rd = true;
    r->rdScoreStep = r->rdPlan.scoreStep;
    r->rdQuantizedBasis = r->rdPlan.quantizedBasis;
    r->rdPredicted = r->rdPlan.predicted;
    r->rdEstimatedBytes = r->rdPlan.predicted.bytes;
    r->model = std::make_shared<const PackModel>(planner->planModel(r->rdPlan));
    const uint64_t estimated = uint64_t(std::llround(r->rdEstimatedBytes));
    r->estimate.packBytes = estimated;
    r->estimate.sections = {{"estimate (coding)", estimated}};
    r->estimate.predictedMse = predictedMse(*r->model);
    r->estimate.predictedPsnr = psnrFromMse(r->estimate.predictedMse);
    r->estimate.k = packKStats(*r->model);
    r->curve = rdCurve;
    r->chartSweep = rdSweep;
    // Without seam smoothing the sample stage measures this same PSNR (run() copies it there):
    // the sample views are reconstructed once, not twice.
    const bool measuredLater = in.project.seams.mode == SeamMode::Off;
    r->chartCurrent = {r->rdEstimatedBytes, r->rdPredicted.psnr,
                       measuredLater ? 0.0 : samplePsnr(*r->model, *images, r->sampleViews),
                       rdTargetText(rd)};
    r->budgetSeconds = secondsSince(t0);
    return true;
}

namespace {

// [stage 3, per-block budget] rebudget the full bake, its quality curve and the chart's sweep.
bool blockBudgetStage(const AnalysisInput& in, const PackModel& fullModel, AnalysisResult& result,
                      const std::atomic<bool>& cancel) {
    AnalysisResult* r = &result;
    const PackModel* full = &fullModel;
    const ImageSet* images = result.images.get();
    // The pack a budget gives: truncated, with separate alpha fitted on the kept components.
    auto budgeted = [&](const BudgetSettings& budget) {
        PackModel p = rebudget(*full, budget);
        if (in.project.bake.separateAlpha) fitSeparateAlpha(p, *images);
        return p;
    };
    r->model = std::make_shared<const PackModel>(budgeted(in.project.bake.budget));
    r->estimate = estimatePack(*r->model);
    r->curve = qualityCurve(*full, in.project.bake.budget);
    // The chart's sweep on RGB: predicted from the same eigenvalues as the rate-distortion
    // planner (RGB share of each component), measured on the sample for at most
    // kMeasuredSweepPoints budgets of the curve.
    const RdProblem rgb = rdProblem(*full, RdCostSettings{});
    const size_t m = r->curve.size();
    const size_t shown = std::min<size_t>(m, kMeasuredSweepPoints);
    for (size_t i = 0; i < shown; ++i) {
        if (cancel) return false;
        const QualityPoint& q = r->curve[shown == 1 ? 0 : i * (m - 1) / (shown - 1)];
        const PackModel p = budgeted(q.budget);
        char label[48];
        if (q.budget.mode == BudgetMode::FixedK)
            std::snprintf(label, sizeof label, "k = %d", q.budget.fixedK);
        else
            std::snprintf(label, sizeof label, "ev %.4f", q.budget.explainedVariance);
        r->chartSweep.push_back({double(q.packBytes), rdPredict(rgb, blockKs(p)).psnr,
                                 samplePsnr(p, *images, r->sampleViews), label});
    }
    char label[48];
    if (in.project.bake.budget.mode == BudgetMode::FixedK)
        std::snprintf(label, sizeof label, "k = %d", in.project.bake.budget.fixedK);
    else
        std::snprintf(label, sizeof label, "ev %.4f", in.project.bake.budget.explainedVariance);
    r->chartCurrent = {double(r->estimate.packBytes), rdPredict(rgb, blockKs(*r->model)).psnr,
                       samplePsnr(*r->model, *images, r->sampleViews), label};
    return true;
}

// [stage 4] measurements on the sample: reconstruction time, RGBA error, the set PSNR / SSIM.
bool measureSampleStage(const AnalysisInput& in, AnalysisResult& result, const std::atomic<bool>& cancel) {
    AnalysisResult* r = &result;
    const ImageSet* images = result.images.get();
    const int samples = int(result.sampleViews.size());
    double rgbaMse = 0, reconSeconds = 0, smoothSeconds = 0;
    ImageRGBA rec;
    for (int s = 0; s < samples; ++s) {
        if (cancel) return false;
        const int v = r->sampleViews[size_t(s)];
        auto t0 = std::chrono::steady_clock::now();
        reconstructView(*r->model, v, rec);
        reconSeconds += secondsSince(t0);
        rgbaMse += mse(images->images[size_t(v)], rec, true);
        if (in.project.seams.mode != SeamMode::Off) {
            t0 = std::chrono::steady_clock::now();
            smoothSeams(rec, in.project.bake.cellSize, in.project.seams);
            smoothSeconds += secondsSince(t0);
        }
    }
    // The figures: the pipeline's evaluation of the sample, seams as set.
    EvaluateOptions eo;
    eo.views = r->sampleViews;
    eo.seams = &in.project.seams;
    eo.ssims = SsimSet::Gaussian11;
    const SetMetrics sample = evaluatePack(*r->model, *images, eo);
    r->measuredPsnr = sample.psnrOverall;
    r->measuredSsim = sample.ssimMean;
    r->measuredRgbaPsnr = psnrFromMse(rgbaMse / samples);
    r->reconstructMs = 1000.0 * reconSeconds / samples;
    r->smoothMs = 1000.0 * smoothSeconds / samples;
    return true;
}

} // namespace

std::shared_ptr<AnalysisResult> Analysis::rdCodingStage(const AnalysisInput& in, const AnalysisResult& answer,
                                                        const std::atomic<bool>& cancel) {
    const RdResult coded = answer.rdPlanner->code(answer.rdPlan, rdOptions(in.project.rdBudget));
    if (cancel) return nullptr;
    auto r = std::make_shared<AnalysisResult>(answer);
    r->rdExact = true;
    r->rdCodingSeconds = coded.timings.codingSeconds;
    r->file = std::make_shared<const std::vector<std::byte>>(coded.file);
    r->estimate.packBytes = coded.bytes;
    r->estimate.sections = bytesBySection(coded.file); // the v2 sections (QSCR, int8 basis) as written
    r->chartCurrent.bytes = double(coded.bytes);
    if (coded.k != answer.rdPlan.k) {
        // The coder spent more than the plan estimated: a smaller allocation was coded, so the
        // figures are those of the pack the Bake button writes.
        r->rdPredicted = coded.predicted;
        r->model = std::make_shared<const PackModel>(coded.pack);
        r->estimate.predictedMse = predictedMse(*r->model);
        r->estimate.predictedPsnr = psnrFromMse(r->estimate.predictedMse);
        r->estimate.k = packKStats(*r->model);
        r->chartCurrent.predictedPsnr = coded.predicted.psnr;
        if (!measureSampleStage(in, *r, cancel)) return nullptr;
        r->chartCurrent.measuredPsnr = in.project.seams.mode == SeamMode::Off
                                           ? r->measuredPsnr
                                           : samplePsnr(*r->model, *r->images, r->sampleViews);
    }
    return r;
}

void Analysis::run(const AnalysisInput& in, const AnalysisKeys& keys, const std::atomic<bool>& cancel) {
    try {
        const auto tJob = std::chrono::steady_clock::now();
        BakeTiming measured;
        const int projectViews =
            in.imageFolder ? in.imageFolder->size() : projectViewSet(in.project, *in.volume).size();
        const std::shared_ptr<const ImageSet> images = renderStage(in, keys, cancel, measured);
        if (cancel) return;
        const std::shared_ptr<const PackModel> full = bakeStage(in, keys, images, cancel, measured);
        if (cancel) return;

        setStage("estimate", 0, 1);
        auto r = std::make_shared<AnalysisResult>();
        r->key = keys.result;
        r->images = images;
        r->full = full;
        const int n = images->size();
        const int samples = std::min(n, std::max(1, in.sampleViews));
        for (int s = 0; s < samples; ++s)
            r->sampleViews.push_back(int((long long)s * n / samples));
        const auto tBudget = std::chrono::steady_clock::now();
        const bool done = in.project.rdBudget.active() ? rdBudgetStage(in, keys, full, *r, cancel)
                                                       : blockBudgetStage(in, *full, *r, cancel);
        if (!r->rd) r->budgetSeconds = secondsSince(tBudget);
        if (!done || cancel) return;
        r->kBaked = analysisK(in.project);
        r->analysedViews = images->size();
        r->projectViews = projectViews;
        r->measured = measured;
        const BakeWorkload from{images->size(), images->width(), images->height(), in.project.bake.cellSize,
                                in.project.bake.channelMode};
        BakeWorkload to = from;
        to.views = projectViews;
        r->bakeEstimate = extrapolateBakeTime(measured, from, to);
        if (!measureSampleStage(in, *r, cancel)) return;
        if (r->rd && in.project.seams.mode == SeamMode::Off) r->chartCurrent.measuredPsnr = r->measuredPsnr;
        r->answerSeconds = secondsSince(tJob);
        r->jobSeconds = r->answerSeconds;
        {
            std::lock_guard lock(mMutex);
            mResult = r;
            mStatus.stage = r->rd ? "rd coding" : "";
            mStatus.done = 0;
            mStatus.total = 1;
            mStatus.error.clear();
        }
        if (!r->rd) return;
        std::shared_ptr<AnalysisResult> coded = rdCodingStage(in, *r, cancel);
        if (!coded || cancel) return;
        coded->jobSeconds = secondsSince(tJob);
        std::lock_guard lock(mMutex);
        mResult = coded;
        mStatus.stage.clear();
    } catch (const std::exception& e) {
        std::lock_guard lock(mMutex);
        mStatus.stage.clear();
        if (!cancel) mStatus.error = e.what();
    }
}

} // namespace eigenpack::studio
