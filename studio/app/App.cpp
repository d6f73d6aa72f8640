// The studio application (see App.h).
// [SECTION] index: options + lifetime | project actions | modals | frame loop | autosave |
//                  state dump + screenshot
#include "App.h"

#include "Autosave.h"
#include "EstimatePanel.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/pipeline/RuntimeEstimateJson.h"
#include "eigenpack/player/Error.h"

#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <algorithm>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <imgui.h>
#include <nlohmann/json.hpp>
#include <thread>

namespace eigenpack::studio {
namespace fs = std::filesystem;

//-----------------------------------------------------------------------------
// [SECTION] options + lifetime
//-----------------------------------------------------------------------------

const char* panelName(PanelId p) {
    switch (p) {
    case PanelId::Preview:
        return "preview";
    case PanelId::TransferFunction:
        return "tf";
    case PanelId::Estimates:
        return "estimates";
    case PanelId::Compare:
        return "compare";
    case PanelId::Bake:
        return "bake";
    }
    return "?";
}

std::optional<PanelId> panelFromName(const std::string& name) {
    for (PanelId p :
         {PanelId::Preview, PanelId::TransferFunction, PanelId::Estimates, PanelId::Compare, PanelId::Bake})
        if (name == panelName(p)) return p;
    return std::nullopt;
}

void FrameStats::add(double ms, bool busy) {
    ++count;
    sumMs += ms;
    maxMs = std::max(maxMs, ms);
    if (busy) {
        ++busyCount;
        busySumMs += ms;
        busyMaxMs = std::max(busyMaxMs, ms);
        if (busyMs.size() < kMaxSamples) busyMs.push_back(float(ms)); // percentiles over the first ~4.6 h
    }
}

double FrameStats::busyPercentile(double p) const {
    if (busyMs.empty()) return 0;
    std::vector<float> sorted = busyMs;
    std::sort(sorted.begin(), sorted.end());
    const size_t i = std::min(sorted.size() - 1, size_t(p / 100.0 * double(sorted.size())));
    return sorted[i];
}

App::App(AppOptions opts)
    : options(std::move(opts)), gl(options.width, options.height, "Eigenpack Studio"), window(gl.window) {
    recent.store = studioConfigDir() / "recent.json";
    recent.load();
    if (!options.script.empty()) script.load(options.script);
    if (auto p = panelFromName(options.panel)) {
        panel = *p;
        panelRequested = true;
    }

    fs::path project = options.project;
    if (project.empty() && fs::exists("projects/default/project.json"))
        project = "projects/default/project.json";
#ifdef EIGENPACK_SOURCE_DIR
    if (project.empty() && fs::exists(fs::path(EIGENPACK_SOURCE_DIR) / "projects/default/project.json"))
        project = fs::path(EIGENPACK_SOURCE_DIR) / "projects/default/project.json";
#endif
    doc = newDocument();
    if (!project.empty()) doOpen(project);
}

//-----------------------------------------------------------------------------
// [SECTION] project actions
//-----------------------------------------------------------------------------

void App::requestNew() {
    if (doc.dirty) {
        modal = Modal::UnsavedChanges;
        pending = PendingAction::New;
    } else {
        doNew();
    }
}

void App::requestOpen(const fs::path& file) {
    if (doc.dirty) {
        modal = Modal::UnsavedChanges;
        pending = PendingAction::Open;
        pendingPath = file;
    } else {
        doOpen(file);
    }
}

void App::requestQuit() {
    if (doc.dirty) {
        modal = Modal::UnsavedChanges;
        pending = PendingAction::Quit;
    } else {
        quit = true;
    }
}

void App::doNew() {
    try {
        doc = newDocument();
        projectPanel = ProjectPanel{};
        message = "new project";
    } catch (const std::exception& e) {
        message = e.what();
    }
}

bool App::doOpen(const fs::path& file) {
    try {
        doc = openDocument(file);
        projectPanel = ProjectPanel{};
        projectPanel.pathInput = file.string();
        recent.add(file);
        autosavedRevision = doc.revision;
        lastAutosave = now;
        message = "opened " + file.string();
        if (autosaveIsNewer(file)) modal = Modal::RecoverAutosave;
        return true;
    } catch (const std::exception& e) {
        message = e.what();
        return false;
    }
}

bool App::doSave(const fs::path& file) {
    const fs::path target = file.empty() ? doc.project.file : file;
    if (target.empty()) {
        message = "save: no file name (use Save as)";
        return false;
    }
    try {
        saveDocument(doc, target);
        recent.add(target);
        message = "saved " + target.string();
        return true;
    } catch (const std::exception& e) {
        message = e.what();
        return false;
    }
}

bool App::openVolume(const fs::path& file, const std::string& grid) {
    VolumeSource s;
    s.grid = grid;
    std::error_code ec;
    // Stored absolute: a path typed relative to the working folder means nothing next to the project.
    s.path = fs::absolute(file, ec).lexically_normal();
    if (ec) s.path = file;
    try {
        setVolumeSource(doc, s);
        message = "volume " + file.string();
        return true;
    } catch (const std::exception& e) {
        message = e.what();
        return false;
    }
}

void App::openImageFolder(const fs::path& dir) {
    std::error_code ec;
    if (fs::is_directory(dir, ec) && !fs::exists(dir / "manifest.json", ec)) {
        projectPanel.askLayout(dir);
        message = dir.string() + " has no manifest.json: choose how its images were taken (Volume panel)";
        return;
    }
    imageLoader.start(dir);
    message = "loading " + dir.string();
}

void App::openImageFolder(const fs::path& dir, const ImportLayout& layout) {
    projectPanel.layoutDir.clear();
    imageLoader.start(dir, layout);
    message = "importing " + dir.string();
}

void App::performPending() {
    const PendingAction a = pending;
    pending = PendingAction::None;
    if (a == PendingAction::New)
        doNew();
    else if (a == PendingAction::Open)
        doOpen(pendingPath);
    else if (a == PendingAction::Quit)
        quit = true;
}

void App::answerUnsaved(Answer a) {
    if (modal != Modal::UnsavedChanges) return;
    modal = Modal::None;
    if (a == Answer::Cancel) {
        pending = PendingAction::None;
        return;
    }
    if (a == Answer::Save && !doSave({})) {
        pending = PendingAction::None;
        return;
    }
    if (a == Answer::Discard && !doc.project.file.empty()) removeAutosave(doc.project.file);
    performPending();
}

void App::answerRecover(bool recover) {
    if (modal != Modal::RecoverAutosave) return;
    modal = Modal::None;
    const fs::path file = doc.project.file;
    if (!recover) {
        removeAutosave(file);
        return;
    }
    try {
        doc = documentFromProject(loadAutosave(file));
        doc.markDirty(); // recovered changes are not in the project file yet
        autosavedRevision = doc.revision;
        message = "recovered the autosave of " + file.string();
    } catch (const std::exception& e) {
        message = e.what();
    }
}

AnalysisInput App::analysisInput() const {
    return {doc.project, doc.volume, doc.imageFolder, azimuthStride, 12};
}

bool App::idle() {
    return !analysis.busy() && !preview.busy() && !bake.busy() && !imageLoader.busy() &&
           !qualityChart.pending(*this);
}

//-----------------------------------------------------------------------------
// [SECTION] modals
//-----------------------------------------------------------------------------

void App::drawModals() {
    if (modal == Modal::UnsavedChanges && !ImGui::IsPopupOpen("Unsaved changes"))
        ImGui::OpenPopup("Unsaved changes");
    if (modal == Modal::RecoverAutosave && !ImGui::IsPopupOpen("Recover autosave"))
        ImGui::OpenPopup("Recover autosave");
    const ImVec2 centre = ImGui::GetMainViewport()->GetCenter();
    ImGui::SetNextWindowPos(centre, ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    if (ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
        ImGui::Text("'%s' has unsaved changes.", doc.project.name.c_str());
        ImGui::Text("Save them before %s?", pending == PendingAction::Quit ? "closing" : "continuing");
        ImGui::BeginDisabled(doc.project.file.empty());
        if (ImGui::Button("Save", ImVec2(100, 0))) answerUnsaved(Answer::Save);
        ImGui::EndDisabled();
        ImGui::SameLine();
        if (ImGui::Button("Discard", ImVec2(100, 0))) answerUnsaved(Answer::Discard);
        ImGui::SameLine();
        if (ImGui::Button("Cancel", ImVec2(100, 0))) answerUnsaved(Answer::Cancel);
        if (modal != Modal::UnsavedChanges) ImGui::CloseCurrentPopup();
        ImGui::EndPopup();
    }
    ImGui::SetNextWindowPos(centre, ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    if (ImGui::BeginPopupModal("Recover autosave", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
        ImGui::Text("An autosave newer than the project was found:");
        ImGui::TextUnformatted(autosavePath(doc.project.file).string().c_str());
        ImGui::Text("The studio probably stopped without saving. Recover it?");
        if (ImGui::Button("Recover", ImVec2(120, 0))) answerRecover(true);
        ImGui::SameLine();
        if (ImGui::Button("Discard it", ImVec2(120, 0))) answerRecover(false);
        if (modal != Modal::RecoverAutosave) ImGui::CloseCurrentPopup();
        ImGui::EndPopup();
    }
}

//-----------------------------------------------------------------------------
// [SECTION] frame loop
//-----------------------------------------------------------------------------

void App::drawMenu() {
    if (!ImGui::BeginMainMenuBar()) return;
    if (ImGui::BeginMenu("File")) {
        if (ImGui::MenuItem("New")) requestNew();
        if (ImGui::MenuItem("Save", nullptr, false, !doc.project.file.empty())) doSave({});
        if (ImGui::BeginMenu("Open recent", !recent.files.empty())) {
            for (const auto& f : recent.files)
                if (ImGui::MenuItem(f.string().c_str())) {
                    requestOpen(f);
                    break;
                }
            ImGui::EndMenu();
        }
        ImGui::Separator();
        if (ImGui::MenuItem("Quit")) requestQuit();
        ImGui::EndMenu();
    }
    ImGui::TextDisabled("  %s%s", doc.project.name.c_str(), doc.dirty ? " *" : "");
    ImGui::EndMainMenuBar();
}

void App::drawStatusBar() {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    const float h = ImGui::GetFrameHeight() + 6;
    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x, vp->Pos.y + vp->Size.y - h));
    ImGui::SetNextWindowSize(ImVec2(vp->Size.x, h));
    ImGui::Begin("status", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings);
    const auto r = analysis.result();
    char bytes[48] = "-";
    if (r) formatBytes(double(r->estimate.packBytes), bytes, sizeof bytes);
    ImGui::Text("pack %s%s | PSNR %.1f dB%s | frame %.1f ms (max %.0f) | %s%s%s| %s", bytes,
                analysis.upToDate() ? "" : " (stale)",
                r ? (r->rd ? r->rdPredicted.psnr : r->estimate.predictedPsnr) : 0.0,
                r && r->rd ? " RGB, rd budget" : "", frames.count ? frames.sumMs / frames.count : 0.0,
                frames.maxMs, analysis.busy() ? "estimating " : "", preview.busy() ? "preview " : "",
                bake.busy() ? "baking " : "", message.c_str());
    ImGui::End();
}

void App::frame() {
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    drawMenu();

    const ImGuiViewport* vp = ImGui::GetMainViewport();
    const float top = ImGui::GetFrameHeight();
    const float bottom = ImGui::GetFrameHeight() + 6;
    const float leftWidth = 360;
    const ImGuiWindowFlags fixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                   ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings;
    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x, vp->Pos.y + top));
    ImGui::SetNextWindowSize(ImVec2(leftWidth, vp->Size.y - top - bottom));
    ImGui::Begin("Settings", nullptr, fixed);
    projectPanel.draw(*this);
    viewSetPanel.draw(*this);
    ImGui::End();

    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x + leftWidth, vp->Pos.y + top));
    ImGui::SetNextWindowSize(ImVec2(vp->Size.x - leftWidth, vp->Size.y - top - bottom));
    ImGui::Begin("Workspace", nullptr, fixed | ImGuiWindowFlags_NoTitleBar);
    if (auto loaded = imageLoader.take()) {
        if (loaded->set) {
            doc.imageFolder = loaded->set;
            doc.imageFolderPath = loaded->dir;
            message = "image folder " + loaded->dir.string();
        } else {
            message = loaded->error;
        }
    }
    preview.update(*this);
    analysis.update(analysisInput(), now);
    compare.update(*this);
    if (ImGui::BeginTabBar("panels")) {
        const struct {
            PanelId id;
            const char* label;
        } tabs[] = {{PanelId::Preview, "Preview"},
                    {PanelId::TransferFunction, "Transfer function"},
                    {PanelId::Estimates, "Estimates"},
                    {PanelId::Compare, "Compare"},
                    {PanelId::Bake, "Bake and export"}};
        for (const auto& t : tabs) {
            const ImGuiTabItemFlags flags =
                panelRequested && panel == t.id ? ImGuiTabItemFlags_SetSelected : 0;
            if (ImGui::BeginTabItem(t.label, nullptr, flags)) {
                if (!panelRequested) panel = t.id;
                switch (t.id) {
                case PanelId::Preview:
                    preview.draw(*this);
                    break;
                case PanelId::TransferFunction:
                    tfPanel.draw(*this);
                    break;
                case PanelId::Estimates:
                    estimates.draw(*this);
                    break;
                case PanelId::Compare:
                    compare.draw(*this);
                    break;
                case PanelId::Bake:
                    bake.draw(*this);
                    break;
                }
                ImGui::EndTabItem();
            }
        }
        ImGui::EndTabBar();
    }
    panelRequested = false;
    ImGui::End();

    drawStatusBar();
    drawModals();
    ImGui::Render();
}

int App::run() {
    const auto start = std::chrono::steady_clock::now();
    auto clock = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    int frameIndex = 0;
    constexpr double kFrameSeconds = 1.0 / 60.0;
    while (!quit) {
        const double frameStart = clock();
        now = frameStart;
        glfwPollEvents();
        if (glfwWindowShouldClose(window)) {
            glfwSetWindowShouldClose(window, GLFW_FALSE);
            requestQuit(); // asks first when there are unsaved changes
        }
        script.step(*this);
        if (quit) break;
        frame();
        int w = 0, h = 0;
        glfwGetFramebufferSize(window, &w, &h);
        glViewport(0, 0, w, h);
        glClearColor(0.08f, 0.08f, 0.09f, 1);
        glClear(GL_COLOR_BUFFER_BIT);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        ++frameIndex;
        const bool lastFrame = options.frames > 0 && frameIndex >= options.frames;
        const double shotStart = clock();
        if (!pendingScreenshot.empty()) {
            writeScreenshot(pendingScreenshot);
            pendingScreenshot.clear();
        }
        if (lastFrame && !options.screenshot.empty()) writeScreenshot(options.screenshot);
        const double shotSeconds = clock() - shotStart;
        glfwSwapBuffers(window);
        autosaveTick();
        const bool busy = !idle();
        frames.add(1000.0 * (clock() - frameStart - shotSeconds), busy);
        if (lastFrame) quit = true;
        // Pace to ~60 Hz; events wake the loop early.
        const double left = kFrameSeconds - (clock() - frameStart);
        if (left > 0) glfwWaitEventsTimeout(left);
    }
    return script.exitCode;
}

//-----------------------------------------------------------------------------
// [SECTION] autosave
//-----------------------------------------------------------------------------

void App::autosaveTick() {
    if (!doc.dirty || doc.project.file.empty() || modal == Modal::RecoverAutosave) return;
    if (doc.revision == autosavedRevision || now - lastAutosave < options.autosaveSeconds) return;
    try {
        writeAutosave(doc.project, killDuringAutosave);
        ++autosaveWrites;
    } catch (const std::exception& e) {
        message = e.what();
    }
    autosavedRevision = doc.revision;
    lastAutosave = now;
}

//-----------------------------------------------------------------------------
// [SECTION] state dump + screenshot
//-----------------------------------------------------------------------------

nlohmann::json App::stateJson() {
    using nlohmann::json;
    json j;
    j["project"] = projectToJson(doc.project);
    j["project_file"] = doc.project.file.string();
    j["dirty"] = doc.dirty;
    j["modal"] = modal == Modal::UnsavedChanges    ? "unsaved-changes"
                 : modal == Modal::RecoverAutosave ? "recover-autosave"
                                                   : "";
    j["panel"] = panelName(panel);
    j["selected_view"] = selectedView;
    j["message"] = message;
    j["autosave"] = {{"path", doc.project.file.empty() ? "" : autosavePath(doc.project.file).string()},
                     {"exists", !doc.project.file.empty() && fs::exists(autosavePath(doc.project.file))},
                     {"writes", autosaveWrites}};
    const Volume& v = *doc.volume;
    j["volume"] = {{"name", v.name},         {"dims", v.dims},
                   {"spacing", v.spacing},   {"type", toString(v.sourceType)},
                   {"range", v.sourceRange}, {"window", {v.window.low, v.window.high}}};
    j["image_folder"] = {{"path", doc.imageFolderPath.string()},
                         {"views", doc.imageFolder ? doc.imageFolder->size() : 0},
                         {"asking_layout", projectPanel.layoutDir.string()}};
    j["busy"] = {{"analysis", analysis.busy()}, {"preview", preview.busy()}, {"bake", bake.busy()}};
    json e;
    const AnalysisStatus st = analysis.status();
    e["up_to_date"] = analysis.upToDate();
    e["error"] = st.error;
    e["stage"] = {{"name", st.stage}, {"done", st.done}, {"total", st.total}}; // what the job runs now
    if (const auto r = analysis.result()) {
        e["pack_bytes"] = r->estimate.packBytes;
        json sections = json::object();
        for (const SectionBytes& s : r->estimate.sections)
            sections[s.id] = s.bytes;
        e["sections"] = sections;
        e["predicted_mse_rgba"] = r->estimate.predictedMse;
        e["predicted_psnr_rgba"] = r->estimate.predictedPsnr;
        e["measured_psnr_rgba"] = r->measuredRgbaPsnr;
        e["measured_psnr_rgb"] = r->measuredPsnr;
        e["measured_ssim"] = r->measuredSsim;
        e["sample_views"] = r->sampleViews;
        e["reconstruct_ms"] = r->reconstructMs;
        e["smooth_ms"] = r->smoothMs;
        // The FPS figure is the GL player's, measured on this context; the CPU reference's is
        // reference_fps.
        const double referenceFps =
            r->reconstructMs + r->smoothMs > 0 ? 1000.0 / (r->reconstructMs + r->smoothMs) : 0.0;
        const StudioRuntimeFigures& rt = estimates.runtimeFigures(*this);
        e["reference_fps"] = referenceFps;
        e["fps"] = rt.measured ? rt.glFps() : referenceFps;
        e["fps_source"] = rt.measured ? "gl-player" : "cpu-reference";
        json runtime = {{"valid", rt.valid}, {"error", rt.error}};
        if (rt.valid) runtime.update(runtimeEstimateJson(rt.estimate));
        if (rt.measured)
            runtime["measured"] = {
                {"gl_ms", rt.glMs},    {"fps", rt.glFps()},        {"frames", rt.glFrames},
                {"view", rt.glView},   {"decode_ms", rt.decodeMs}, {"gl_gpu_bytes", rt.glGpuBytes},
                {"width", rt.glWidth}, {"height", rt.glHeight},    {"renderer", rt.renderer}};
        else
            runtime["measured"] = nullptr;
        runtime["measure_error"] = rt.measureError;
        e["runtime"] = runtime;
        e["analysed_views"] = r->analysedViews;
        e["project_views"] = r->projectViews;
        e["k_baked"] = r->kBaked;
        e["k_mean"] = r->estimate.k.meanK;
        e["measured_render_s"] = r->measured.renderSeconds;
        e["measured_pca_s"] = r->measured.pcaSeconds;
        e["bake_estimate_s"] = r->bakeEstimate.renderSeconds + r->bakeEstimate.pcaSeconds;
        e["budget_s"] = r->budgetSeconds; // this result's budget stage (a re-budget: the whole answer)
        e["job_s"] = r->jobSeconds;       // this result's whole job (cached stages skipped)
        json curve = json::array();
        for (const QualityPoint& q : r->curve)
            curve.push_back({{"bytes", q.packBytes},
                             {"psnr", std::isfinite(q.predictedPsnr) ? q.predictedPsnr : 999.0},
                             {"k", q.budget.fixedK},
                             {"explained_variance", q.budget.explainedVariance}});
        e["curve"] = curve;
        e["rd"] = r->rd;
        if (r->rd) {
            e["rd_score_step"] = r->rdScoreStep;
            e["rd_quantized_basis"] = r->rdQuantizedBasis;
            e["rd_predicted_psnr_rgb"] = r->rdPredicted.psnr;
            e["rd_predicted_bytes"] = r->rdPredicted.bytes;
            e["rd_planner_reused"] = r->rdPlannerReused;
            e["rd_steps_costed"] = r->rdStepsCosted;
            e["rd_coding_s"] = r->rdCodingSeconds;         // coding the answer's pack, after the answer
            e["rd_exact"] = r->rdExact;                    // the pack is coded: pack_bytes are the file's
            e["rd_estimated_bytes"] = r->rdEstimatedBytes; // the plan's estimate the answer showed
        }
        e["answer_s"] = r->answerSeconds; // the job until its first answer (rd: before the coding)
    }
    j["estimate"] = e;
    {
        const QualityChart c = qualityChart.chart(*this);
        auto finite = [](double v) { return std::isfinite(v) ? v : 999.0; };
        json points = json::array();
        for (const ChartPoint& p : c.points) {
            const char* series = p.series == ChartSeries::Codec            ? "codec"
                                 : p.series == ChartSeries::SweepPredicted ? "sweep-predicted"
                                 : p.series == ChartSeries::SweepMeasured  ? "sweep-measured"
                                 : p.series == ChartSeries::Csv            ? "csv"
                                                                           : "current";
            points.push_back(
                {{"series", series}, {"label", p.label}, {"bytes", p.bytes}, {"psnr", finite(p.psnr)}});
        }
        const CodecBaselineJob::Snapshot cs = qualityChart.codecs.snapshot();
        j["chart"] = {
            {"points", points},
            {"have_current", c.haveCurrent},
            {"current",
             {{"bytes", c.current.bytes}, {"psnr", finite(c.current.psnr)}, {"label", c.current.label}}},
            {"codec_scale", c.codecScale},
            {"pack_scale", c.packScale},
            {"note", c.note},
            {"codec_views", cs.views},
            {"codec_error", cs.error},
            {"csv_file", qualityChart.csvFile},
            {"csv_error", qualityChart.csvError},
            {"axes", {c.logBytesMin, c.logBytesMax, c.psnrMin, c.psnrMax}}};
    }
    const BakePanel::Snapshot b = bake.snapshot();
    json stages = json::object();
    for (const auto& [name, s] : b.stages)
        stages[name] = {{"done", s.done}, {"total", s.total}, {"seconds", s.seconds}};
    j["bake"] = {{"state", toString(b.state)},
                 {"error", b.error},
                 {"stages", stages},
                 {"pack_bytes", b.summary.packBytes},
                 {"pack", b.summary.packPath},
                 {"seconds", b.summary.seconds},
                 {"measured_psnr_rgb", b.summary.measuredPsnr},
                 {"measured_ssim", b.summary.measuredSsim},
                 {"rd", b.summary.rd},
                 {"rd_target", b.summary.rdTarget},
                 {"rd_score_step", b.summary.scoreStep},
                 {"rd_quantized_basis", b.summary.quantizedBasis},
                 {"rd_predicted_psnr_rgb", b.summary.rdPredictedPsnr}};
    j["frames"] = {{"count", frames.count},
                   {"mean_ms", frames.count ? frames.sumMs / frames.count : 0.0},
                   {"max_ms", frames.maxMs},
                   {"busy_count", frames.busyCount},
                   {"busy_mean_ms", frames.busyCount ? frames.busySumMs / frames.busyCount : 0.0},
                   {"busy_max_ms", frames.busyMaxMs},
                   {"busy_p50_ms", frames.busyPercentile(50)},
                   {"busy_p95_ms", frames.busyPercentile(95)},
                   {"busy_p99_ms", frames.busyPercentile(99)}};
    return j;
}

void App::writeScreenshot(const fs::path& file) {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window, &w, &h);
    std::vector<uint8_t> rgb(size_t(w) * size_t(h) * 3), flipped(rgb.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
    const size_t row = size_t(w) * 3;
    for (int y = 0; y < h; ++y) // GL's first row is the bottom one
        std::copy_n(rgb.data() + size_t(h - 1 - y) * row, row, flipped.data() + size_t(y) * row);
    try {
        if (file.has_parent_path()) fs::create_directories(file.parent_path());
        writePngRgb8(file, w, h, flipped);
    } catch (const std::exception& e) {
        message = e.what();
        std::fprintf(stderr, "eigenpack-studio: %s\n", e.what());
    }
}

} // namespace eigenpack::studio
