#include "BakePanel.h"

#include "App.h"
#include "EstimatePanel.h"
#include "RdBudget.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"

#include <chrono>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <iterator>

namespace eigenpack::studio {
namespace fs = std::filesystem;

const char* toString(BakeState s) {
    // In enum order (BakePanel.h).
    constexpr const char* kNames[] = {"idle", "running", "done", "cancelled", "failed"};
    const size_t i = size_t(s);
    return i < std::size(kNames) ? kNames[i] : "?";
}

namespace {

fs::path projectFolder(const Project& p) {
    return p.file.empty() ? fs::current_path() : p.file.parent_path();
}

double since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

BakePanel::Snapshot BakePanel::snapshot() {
    std::lock_guard lock(mMutex);
    return mState;
}

void BakePanel::setStage(const std::string& stage, int done, int total, double seconds) {
    std::lock_guard lock(mMutex);
    mState.stage = stage;
    mState.stages[stage] = {done, total, seconds};
}

void BakePanel::cancel() {
    mCancel = true;
}

void BakePanel::start(App& app) {
    const Project project = app.doc.project;
    const fs::path pack =
        packPath.empty() ? projectFolder(project) / (project.name + ".pack") : fs::path(packPath);
    const fs::path images =
        imagesPath.empty() ? projectFolder(project) / (project.name + "_views") : fs::path(imagesPath);
    {
        std::lock_guard lock(mMutex);
        mState = {};
        mState.state = BakeState::Running;
    }
    mCancel = false;
    mWorker.submit([this, project, volume = app.doc.volume, folder = app.doc.imageFolder, pack, images,
                    exportImages = exportImages,
                    options = ImageSetWriteOptions{exr, png}](const std::atomic<bool>&) {
        const auto t0 = std::chrono::steady_clock::now();
        try {
            // [render] every view of the project (or the open image folder as it is)
            ImageSet set;
            auto tr = std::chrono::steady_clock::now();
            if (folder) {
                set = *folder;
                setStage("render", set.size(), set.size(), 0);
            } else {
                RenderViewsControl control;
                control.cancel = &mCancel;
                control.progress = [&](int done, int total) { setStage("render", done, total, since(tr)); };
                set = renderViews(project, *volume, control);
            }
            // [pca] + [budget]: the pipeline's bake, with its own progress and the cancel flag
            const auto tp = std::chrono::steady_clock::now();
            BakeProgress progress;
            progress.cancel = &mCancel;
            progress.report = [&](const char*, int done, int total) {
                setStage("pca", done, total, since(tp));
            };
            std::chrono::steady_clock::time_point tb;
            const BakeRequest request = bakeRequest(project);
            BakedPack baked = bakeProject(set, request, progress, [&] {
                tb = std::chrono::steady_clock::now();
                if (request.rd.active()) setStage("budget", 0, 1, 0);
            });
            BakeSummary rdInfo;
            if (baked.rd) {
                setStage("budget", 1, 1, since(tb));
                rdInfo.rd = true;
                rdInfo.rdTarget = rdTargetText(project.rdBudget);
                rdInfo.scoreStep = baked.scoreStep;
                rdInfo.quantizedBasis = baked.quantizedBasis;
                rdInfo.rdPredictedPsnr = baked.predicted.psnr;
            }
            const PackModel& model = baked.pack;
            // [write]
            const auto tw = std::chrono::steady_clock::now();
            if (pack.has_parent_path()) fs::create_directories(pack.parent_path());
            writePack(pack, model);
            setStage("write", 1, 1, since(tw));
            if (exportImages) {
                const auto ti = std::chrono::steady_clock::now();
                saveImageSet(images, set, options, [&](int done, int total) {
                    if (mCancel) throw Error("bake cancelled");
                    setStage("images", done, total, since(ti));
                });
            }
            // [measure] the written model over every view (a few ms per view, all cores)
            const auto tm = std::chrono::steady_clock::now();
            setStage("measure", 0, 1, 0);
            EvaluateOptions eo;
            eo.ssims = SsimSet::Gaussian11;
            const SetMetrics measured = evaluatePack(model, set, eo);
            setStage("measure", 1, 1, since(tm));
            const PackEstimate e = estimatePack(model);
            std::lock_guard lock(mMutex);
            BakeSummary summary = rdInfo;
            summary.packBytes = e.packBytes;
            summary.k = e.k;
            summary.predictedPsnr = e.predictedPsnr;
            summary.measuredPsnr = measured.psnrOverall;
            summary.measuredSsim = measured.ssimMean;
            summary.seconds = since(t0);
            summary.views = set.size();
            summary.packPath = pack.string();
            summary.imagesPath = exportImages ? images.string() : std::string();
            mState.summary = summary;
            mState.state = BakeState::Done;
            mState.stage.clear();
        } catch (const std::exception& e) {
            std::lock_guard lock(mMutex);
            mState.state = mCancel ? BakeState::Cancelled : BakeState::Failed;
            mState.error = e.what();
        }
    });
}

void BakePanel::draw(App& app) {
    const Snapshot s = snapshot();
    const Project& p = app.doc.project;
    ImGui::PushItemWidth(420);
    const std::string defaultPack = (projectFolder(p) / (p.name + ".pack")).string();
    ImGui::InputTextWithHint("pack file", defaultPack.c_str(), &packPath);
    if (exportImages) {
        const std::string defaultImages = (projectFolder(p) / (p.name + "_views")).string();
        ImGui::InputTextWithHint("image folder", defaultImages.c_str(), &imagesPath);
    }
    ImGui::PopItemWidth();
    ImGui::Checkbox("also export the view images", &exportImages);
    if (exportImages) {
        ImGui::SameLine();
        ImGui::Checkbox("EXR", &exr);
        ImGui::SameLine();
        ImGui::Checkbox("PNG", &png);
    }
    const bool running = s.state == BakeState::Running;
    ImGui::BeginDisabled(running);
    if (ImGui::Button("Bake and export", ImVec2(200, 0))) start(app);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!running);
    if (ImGui::Button("Cancel", ImVec2(100, 0))) cancel();
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::Text("state: %s", toString(s.state));

    const char* stages[] = {"render", "pca", "budget", "write", "images", "measure"};
    for (const char* name : stages) {
        auto it = s.stages.find(name);
        const std::string n = name;
        const bool always =
            n == "render" || n == "pca" || n == "write" || (n == "budget" && p.rdBudget.active());
        if (it == s.stages.end() && !(running && always)) continue;
        const BakeStageProgress st = it == s.stages.end() ? BakeStageProgress{} : it->second;
        char overlay[96];
        std::snprintf(overlay, sizeof overlay, "%d / %d   %.1f s", st.done, st.total, st.seconds);
        ImGui::ProgressBar(st.total > 0 ? float(st.done) / float(st.total) : 0.0f, ImVec2(420, 0), overlay);
        ImGui::SameLine();
        ImGui::TextUnformatted(name);
    }
    if (!s.error.empty()) ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "%s", s.error.c_str());
    if (s.state == BakeState::Done) {
        char buf[48];
        ImGui::Separator();
        ImGui::Text("Done in %.1f s: %d views -> %s", s.summary.seconds, s.summary.views,
                    s.summary.packPath.c_str());
        if (s.summary.rd) {
            ImGui::Text(
                "rate-distortion budget %s: pack %s (%llu bytes), quantised, score step %.4g, %s basis",
                s.summary.rdTarget.c_str(), formatBytes(double(s.summary.packBytes), buf, sizeof buf),
                static_cast<unsigned long long>(s.summary.packBytes), s.summary.scoreStep,
                s.summary.quantizedBasis ? "coded"
                                         : (p.bake.storage == StorageType::Float16 ? "fp16" : "fp32"));
            ImGui::Text("PSNR (RGB, all views): predicted %.2f dB, measured %.2f dB; SSIM %.4f",
                        s.summary.rdPredictedPsnr, s.summary.measuredPsnr, s.summary.measuredSsim);
        } else {
            ImGui::Text("pack %s (%llu bytes), predicted PSNR (%s) %.2f dB",
                        formatBytes(double(s.summary.packBytes), buf, sizeof buf),
                        static_cast<unsigned long long>(s.summary.packBytes),
                        p.bake.dropAlpha       ? "RGB + alpha 0"
                        : p.bake.separateAlpha ? "RGB; alpha fit error not counted"
                                               : "RGBA",
                        s.summary.predictedPsnr);
            ImGui::Text("measured over all views: PSNR (RGB) %.2f dB, SSIM %.4f", s.summary.measuredPsnr,
                        s.summary.measuredSsim);
        }
        ImGui::Text("k mean %.2f, max %d; blocks %d pca / %d constant / %d empty", s.summary.k.meanK,
                    s.summary.k.maxK, s.summary.k.pcaBlocks, s.summary.k.constantBlocks,
                    s.summary.k.emptyBlocks);
        if (!s.summary.imagesPath.empty()) ImGui::Text("images: %s", s.summary.imagesPath.c_str());
        if (const auto r = app.analysis.result(); r && app.analysis.upToDate())
            ImGui::Text("live estimate was %llu bytes (%s)",
                        static_cast<unsigned long long>(r->estimate.packBytes),
                        r->estimate.packBytes == s.summary.packBytes ? "exact" : "differs");
    }
}

} // namespace eigenpack::studio
