// The studio application: owns the window, the open document, the background analysis, every
// panel and the script runner; runs the frame loop. Panels get an App& in draw() and call the
// actions below, so menus, buttons and scripts go through the same code.
//
// [SECTION] index of App.cpp: options + lifetime | project actions | modals | frame loop |
//           autosave | state dump + screenshot
#pragma once

#include "Analysis.h"
#include "Autosave.h"
#include "BakePanel.h"
#include "ComparePanel.h"
#include "Document.h"
#include "EstimatePanel.h"
#include "GlWindow.h"
#include "ImageFolderLoader.h"
#include "PreviewPanel.h"
#include "ProjectPanel.h"
#include "QualityChartPanel.h"
#include "RecentFiles.h"
#include "ScriptRunner.h"
#include "TransferFunctionPanel.h"
#include "ViewSetPanel.h"

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

struct GLFWwindow;

namespace eigenpack::studio {

enum class PanelId { Preview, TransferFunction, Estimates, Compare, Bake };
const char* panelName(PanelId p); // "preview", "tf", "estimates", "compare", "bake"
std::optional<PanelId> panelFromName(const std::string& name);

struct AppOptions {
    std::filesystem::path project;    // empty: projects/default/project.json when present
    std::filesystem::path screenshot; // written after `frames` frames, then the app quits
    int frames = 0;
    std::filesystem::path script;
    double autosaveSeconds = 30;
    int width = 1280, height = 800;
    std::string panel;
};

// UI frame time (build + draw + swap, not the idle wait), overall and while background work ran.
// Screenshot encoding (a test artefact) is not counted.
struct FrameStats {
    int count = 0, busyCount = 0;
    double sumMs = 0, maxMs = 0, busySumMs = 0, busyMaxMs = 0;
    static constexpr size_t kMaxSamples = 1000000;
    std::vector<float> busyMs; // busy frames, for percentiles
    void add(double ms, bool busy);
    double busyPercentile(double p) const; // 0 when there were no busy frames
};

enum class Modal { None, UnsavedChanges, RecoverAutosave };
enum class PendingAction { None, New, Open, Quit };

struct App {
    explicit App(AppOptions opts);
    App(const App&) = delete;
    App& operator=(const App&) = delete;

    int run(); // the frame loop; returns the exit code

    // [project actions] request* ask about unsaved changes first; do* act at once.
    void requestNew();
    void requestOpen(const std::filesystem::path& file);
    void requestQuit();
    void doNew();
    bool doOpen(const std::filesystem::path& file);
    bool doSave(const std::filesystem::path& file); // empty: the document's own file
    // false: message says why. `grid`: the OpenVDB grid / .vti array (empty: the default).
    bool openVolume(const std::filesystem::path& file, const std::string& grid = {});
    // Loads in the background. A folder without manifest.json is not loaded: the project panel
    // asks for its layout (turntable, grid or layout file) and calls the overload with it.
    void openImageFolder(const std::filesystem::path& dir);
    void openImageFolder(const std::filesystem::path& dir, const ImportLayout& layout);
    enum class Answer { Save, Discard, Cancel };
    void answerUnsaved(Answer a);
    void answerRecover(bool recover);

    // No background job running or about to start (analysis, preview, bake, image folder, and the
    // codec baselines while the compare view shows the chart).
    bool idle();
    nlohmann::json stateJson();
    void requestScreenshot(const std::filesystem::path& file) { pendingScreenshot = file; }
    AnalysisInput analysisInput() const;

    AppOptions options;
    GlWindow gl; // destroyed last
    GLFWwindow* window = nullptr;
    Document doc;
    RecentFiles recent;
    Analysis analysis;
    int selectedView = 0; // the stored view the preview marks and the compare view shows
    int azimuthStride = 1;
    PanelId panel = PanelId::Preview;
    bool panelRequested = false;
    std::string message; // last error or notice, shown in the status bar
    FrameStats frames;
    bool quit = false;
    double now = 0; // seconds since start, this frame

    Modal modal = Modal::None;
    PendingAction pending = PendingAction::None;
    std::filesystem::path pendingPath;
    double lastAutosave = 0;
    uint64_t autosavedRevision = 0;
    int autosaveWrites = 0;
    AutosaveKill killDuringAutosave = AutosaveKill::None; // script `kill-during-autosave`
    std::filesystem::path pendingScreenshot;

    ProjectPanel projectPanel;
    ViewSetPanel viewSetPanel;
    TransferFunctionPanel tfPanel;
    PreviewPanel preview;
    EstimatePanel estimates;
    ComparePanel compare;
    QualityChartPanel qualityChart; // under the compare view
    BakePanel bake;
    ImageFolderLoader imageLoader;
    ScriptRunner script;

  private:
    void frame();
    void drawMenu();
    void drawModals();
    void drawStatusBar();
    void autosaveTick();
    void writeScreenshot(const std::filesystem::path& file);
    void performPending();
};

} // namespace eigenpack::studio
