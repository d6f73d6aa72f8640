// The live estimates pipeline (see Analysis.h).
// [SECTION] index: view subset + keys | update / status (UI thread) | run: [stage 1] render,
//                  [stage 2] bake with a generous k, [stage 3] budget, curve, sample measurements
#include "Analysis.h"

#include "eigenpack/Bake.h"
#include "eigenpack/Error.h"
#include "eigenpack/Metrics.h"
#include "eigenpack/RayCaster.h"
#include "eigenpack/Rebudget.h"
#include "eigenpack/Reconstructor.h"
#include "eigenpack/Smoothing.h"

#include <chrono>
#include <cmath>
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

} // namespace

int analysisK(const BudgetSettings& budget) {
    return std::max({kAnalysisK, budget.maxK, budget.mode == BudgetMode::FixedK ? budget.fixedK : 0});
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
    bake["constant_threshold"] = in.project.bake.budget.constantThreshold;
    bake["transparent_alpha"] = in.project.bake.budget.transparentAlpha;
    bake["k"] = analysisK(in.project.bake.budget);
    nlohmann::json result = {
        {"budget", j["bake"]["budget"]}, {"seams", j["seams"]}, {"sample", in.sampleViews}};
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

void Analysis::run(const AnalysisInput& in, const AnalysisKeys& keys, const std::atomic<bool>& cancel) {
    try {
        std::shared_ptr<const ImageSet> images;
        std::shared_ptr<const PackModel> full;
        BakeTiming measured;
        {
            std::lock_guard lock(mMutex);
            if (mImagesKey == keys.images) {
                images = mImages;
                measured.renderSeconds = mMeasured.renderSeconds;
            }
            if (images && mBakeKey == keys.bake) {
                full = mFull;
                measured.pcaSeconds = mMeasured.pcaSeconds;
            }
        }
        int projectViews = 0;
        if (in.imageFolder) {
            projectViews = in.imageFolder->size();
        } else {
            projectViews = projectViewSet(in.project, *in.volume).size();
        }

        // [stage 1] render the analysed views (or take the image folder's)
        if (!images) {
            auto set = std::make_shared<ImageSet>();
            const auto t0 = std::chrono::steady_clock::now();
            if (in.imageFolder) {
                set->viewSet = analysisViewSet(in.imageFolder->viewSet, in.azimuthStride);
                for (const View& v : set->viewSet.views()) {
                    // Same order as the source when stride 1; else pick the matching source view.
                    int src = v.index;
                    if (in.azimuthStride > 1) {
                        const SurroundingViews s =
                            in.imageFolder->viewSet.surrounding(v.azimuthDeg, v.elevationDeg);
                        src = s.count > 0 ? s.index[0] : 0;
                    }
                    set->images.push_back(in.imageFolder->images[size_t(src)]);
                }
            } else {
                set->viewSet = analysisViewSet(projectViewSet(in.project, *in.volume), in.azimuthStride);
                const RayCaster caster(*in.volume, in.project.transferFunction, in.project.render);
                const int n = set->viewSet.size();
                set->images.resize(size_t(n));
                for (int i = 0; i < n; ++i) {
                    if (cancel) return;
                    setStage("render", i, n);
                    set->images[size_t(i)] =
                        caster.render(set->viewSet[i].camera, in.project.imageWidth, in.project.imageHeight);
                }
            }
            measured.renderSeconds = secondsSince(t0);
            images = set;
            std::lock_guard lock(mMutex);
            mImagesKey = keys.images;
            mImages = images;
            mMeasured.renderSeconds = measured.renderSeconds;
            mBakeKey.clear();
            mFull.reset();
        }
        if (cancel) return;

        // [stage 2] bake once with a generous k; budgets are truncations of this
        const int kBaked = analysisK(in.project.bake.budget);
        if (!full) {
            BakeSettings s = in.project.bake;
            s.budget.mode = BudgetMode::FixedK;
            s.budget.fixedK = kBaked;
            BakeProgress progress;
            progress.cancel = &cancel;
            progress.report = [this](const char* stage, int done, int total) {
                setStage(stage, done, total);
            };
            const auto t0 = std::chrono::steady_clock::now();
            setStage("pca", 0, 1);
            full = std::make_shared<const PackModel>(bakePack(*images, s, progress));
            measured.pcaSeconds = secondsSince(t0);
            std::lock_guard lock(mMutex);
            mBakeKey = keys.bake;
            mFull = full;
            mMeasured.pcaSeconds = measured.pcaSeconds;
        }
        if (cancel) return;

        // [stage 3] the current budget, the curve, measurements on a sample
        setStage("estimate", 0, 1);
        auto r = std::make_shared<AnalysisResult>();
        r->key = keys.result;
        r->images = images;
        r->full = full;
        r->model = std::make_shared<const PackModel>(rebudget(*full, in.project.bake.budget));
        r->estimate = estimatePack(*r->model);
        r->curve = qualityCurve(*full, in.project.bake.budget);
        r->kBaked = kBaked;
        r->analysedViews = images->size();
        r->projectViews = projectViews;
        r->measured = measured;
        const BakeWorkload from{images->size(), images->width(), images->height(), in.project.bake.cellSize,
                                in.project.bake.channelMode};
        BakeWorkload to = from;
        to.views = projectViews;
        r->bakeEstimate = extrapolateBakeTime(measured, from, to);

        const int n = images->size();
        const int samples = std::min(n, std::max(1, in.sampleViews));
        double psnrSum = 0, ssimSum = 0, rgbaMse = 0, reconSeconds = 0, smoothSeconds = 0;
        ImageRGBA rec;
        for (int s = 0; s < samples; ++s) {
            if (cancel) return;
            const int v = int((long long)s * n / samples);
            r->sampleViews.push_back(v);
            auto t0 = std::chrono::steady_clock::now();
            reconstructView(*r->model, v, rec);
            reconSeconds += secondsSince(t0);
            const ImageRGBA& truth = images->images[size_t(v)];
            rgbaMse += mse(truth, rec, true);
            if (in.project.seams.mode != SeamMode::Off) {
                t0 = std::chrono::steady_clock::now();
                smoothSeams(rec, in.project.bake.cellSize, in.project.seams);
                smoothSeconds += secondsSince(t0);
            }
            const ViewMetrics m = measureView(truth, rec);
            psnrSum += std::isfinite(m.psnr) ? m.psnr : 100.0;
            ssimSum += m.ssim;
        }
        r->measuredPsnr = psnrSum / samples;
        r->measuredSsim = ssimSum / samples;
        r->measuredRgbaPsnr = psnrFromMse(rgbaMse / samples);
        r->reconstructMs = 1000.0 * reconSeconds / samples;
        r->smoothMs = 1000.0 * smoothSeconds / samples;

        std::lock_guard lock(mMutex);
        mResult = r;
        mStatus.stage.clear();
        mStatus.error.clear();
    } catch (const std::exception& e) {
        std::lock_guard lock(mMutex);
        mStatus.stage.clear();
        if (!cancel) mStatus.error = e.what();
    }
}

} // namespace eigenpack::studio
