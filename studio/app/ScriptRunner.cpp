// Scripted UI actions (see ScriptRunner.h for the command list).
// [SECTION] index: helpers + `set KEY VALUE` | load / fail | step (waits) | runLine (commands)
#include "ScriptRunner.h"

#include "App.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/pipeline/SettingNames.h"
#include "eigenpack/player/Error.h"

#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace eigenpack::studio {

namespace {

constexpr double kDefaultTimeout = 300;

std::string trim(std::string s) {
    if (auto hash = s.find('#'); hash != std::string::npos) s.erase(hash);
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return {};
    const auto e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

bool parseBool(const std::string& v) {
    if (v == "1" || v == "true" || v == "on") return true;
    if (v == "0" || v == "false" || v == "off") return false;
    throw Error("expected 0/1, got '" + v + "'");
}

// Applies `set KEY VALUE` to the app like the corresponding widget would.
void setValue(App& app, const std::string& key, const std::string& value) {
    Project& p = app.doc.project;
    bool edit = true;
    if (key == "cell_size")
        p.bake.cellSize = std::stoi(value);
    else if (key == "channel_mode" || key == "alpha") {
        BakeSettings b = p.bake;
        if (key == "channel_mode")
            b.channelMode = parseSetting(kChannelModeNames, value, key);
        else
            setAlphaMode(b, parseSetting(kAlphaNames, value, key));
        if (b.separateAlpha && b.channelMode != ChannelMode::JointRgba) // what loadProject refuses
            throw Error("alpha separate needs channel_mode joint-rgba");
        p.bake = b;
    } else if (key == "storage")
        p.bake.storage = parseSetting(kStorageNames, value, key);
    else if (key == "budget.mode") {
        // fixed-k / explained-variance: bake.budget (the rate-distortion budget off); bytes /
        // target-psnr: the rate-distortion budget (bake.rate_distortion).
        const std::optional<BudgetMode> perBlock = settingFromName(kBudgetModeNames, value);
        const std::optional<RdBudgetMode> rd = settingFromName(kRdBudgetModeNames, value);
        if (!perBlock && !(rd && *rd != RdBudgetMode::Off))
            throw Error("budget.mode: fixed-k, explained-variance, bytes or target-psnr, got '" + value +
                        "'");
        p.rdBudget.mode = perBlock ? RdBudgetMode::Off : *rd;
        if (perBlock) p.bake.budget.mode = *perBlock;
    } else if (key == "budget.bytes") {
        p.rdBudget.bytes = std::stod(value);
        if (!(p.rdBudget.bytes > 0)) throw Error("budget.bytes must be > 0");
    } else if (key == "budget.target_psnr")
        p.rdBudget.targetPsnr = std::stod(value);
    else if (key == "budget.score_step")
        p.rdBudget.scoreStep = value == "auto" ? -1.0 : std::stod(value);
    else if (key == "budget.basis_coding") {
        if (value != "levels" && value != "transform")
            throw Error("budget.basis_coding must be levels or transform, got '" + value + "'");
        p.rdBudget.transformBasis = value == "transform";
    } else if (key == "budget.rd_max_k") {
        p.rdBudget.maxK = std::stoi(value);
        if (p.rdBudget.maxK < 1) throw Error("budget.rd_max_k must be at least 1");
    } else if (key == "budget.fixed_k")
        p.bake.budget.fixedK = std::stoi(value);
    else if (key == "budget.explained_variance")
        p.bake.budget.explainedVariance = std::stod(value);
    else if (key == "budget.max_k")
        p.bake.budget.maxK = std::stoi(value);
    else if (key == "view_set.azimuth_count")
        p.viewSet.azimuthCount = std::stoi(value);
    else if (key == "view_set.elevation_count")
        p.viewSet.elevationCount = std::stoi(value);
    else if (key == "view_set.hemisphere")
        p.viewSet.hemisphere = parseBool(value);
    else if (key == "view_set.layout") {
        // the project JSON's names: azimuth-elevation, octahedral, hemi-octahedral
        p.viewSet.layout = viewSetSettingsFromJson(nlohmann::json{{"layout", value}}).layout;
    } else if (key == "view_set.octahedral_size")
        p.viewSet.octahedralSize = std::stoi(value);
    else if (key == "image.width")
        p.imageWidth = std::stoi(value);
    else if (key == "image.height")
        p.imageHeight = std::stoi(value);
    else if (key == "seams.mode") {
        const auto m = seamModeFromName(value);
        if (!m) throw Error("seams.mode: off, band or whole, got '" + value + "'");
        p.seams.mode = *m;
    } else if (key == "tf.preset") {
        const auto t = tfPresetFromName(value);
        if (!t) throw Error("tf.preset: unknown preset '" + value + "'");
        p.transferFunction = TransferFunction::preset(*t);
    } else {
        edit = false;
        if (key == "preview.azimuth")
            app.preview.azimuthDeg = std::stof(value);
        else if (key == "preview.elevation")
            app.preview.elevationDeg = std::stof(value);
        else if (key == "preview.zoom")
            app.preview.zoom = std::stof(value);
        else if (key == "preview.stored")
            app.preview.showStoredView = parseBool(value);
        else if (key == "view")
            app.selectedView = std::stoi(value);
        else if (key == "tf.selected")
            app.tfPanel.selected = std::stoi(value);
        else if (key == "tf.opacity_axis")
            app.tfPanel.opacityAxisMax = std::stof(value);
        else if (key == "compare.zoom")
            app.compare.zoom = std::stof(value);
        else if (key == "compare.centre_x")
            app.compare.centreX = std::stof(value);
        else if (key == "compare.centre_y")
            app.compare.centreY = std::stof(value);
        else if (key == "compare.smoothing")
            app.compare.smoothing = parseBool(value);
        else if (key == "chart.codec_views")
            app.qualityChart.codecViews = std::max(1, std::stoi(value));
        else if (key == "analysis.stride")
            app.azimuthStride = std::max(1, std::stoi(value));
        else if (key == "autosave_seconds")
            app.options.autosaveSeconds = std::stod(value);
        else
            throw Error("unknown setting '" + key + "'");
    }
    if (edit) app.doc.markDirty();
}

} // namespace

void ScriptRunner::load(const std::filesystem::path& file) {
    std::ifstream in(file);
    if (!in) throw Error(file, "cannot read the script");
    lines.clear();
    for (std::string line; std::getline(in, line);)
        lines.push_back(line);
    next = 0;
}

void ScriptRunner::fail(App& app, const std::string& message) {
    std::fprintf(stderr, "eigenpack-studio: script line %zu: %s\n", next, message.c_str());
    exitCode = 2;
    waiting.clear();
    next = lines.size();
    app.quit = true;
}

void ScriptRunner::step(App& app) {
    if (!waiting.empty()) {
        bool done = false;
        if (waiting == "idle")
            done = app.idle();
        else if (waiting == "frames")
            done = --waitFrames <= 0;
        else if (waiting == "seconds")
            done = app.now >= waitUntil;
        else if (waiting == "bake")
            done = !app.bake.busy();
        else if (waiting == "autosave") // a new autosave, or the last one already holds every edit
            done = app.autosaveWrites > waitFrames ||
                   (app.autosaveWrites > 0 && app.doc.dirty && app.autosavedRevision == app.doc.revision);
        else if (waiting == "images") {
            done = !app.imageLoader.busy();
            if (done && app.doc.imageFolderPath != waitPath) {
                fail(app, "open-images " + waitPath.string() + ": " + app.message);
                return;
            }
        }
        if (!done && waiting != "seconds" && waiting != "frames" && app.now > waitUntil) {
            fail(app, "timed out in wait-" + waiting);
            exitCode = 3;
            return;
        }
        if (!done) return;
        waiting.clear();
    }
    while (next < lines.size()) {
        const std::string line = trim(lines[next++]);
        if (line.empty()) continue;
        try {
            runLine(app, line);
        } catch (const std::exception& e) {
            fail(app, "'" + line + "': " + e.what());
        }
        return; // one command per frame, so the UI reacts in between
    }
}

bool ScriptRunner::runLine(App& app, const std::string& line) {
    std::istringstream in(line);
    std::string cmd;
    in >> cmd;
    std::string rest;
    std::getline(in, rest);
    rest = trim(rest);
    auto timeoutFrom = [&](double fallback) { return app.now + (rest.empty() ? fallback : std::stod(rest)); };

    if (cmd == "open") {
        app.requestOpen(rest);
    } else if (cmd == "open-volume") {
        if (!app.openVolume(rest)) throw Error(app.message);
    } else if (cmd == "open-images") {
        app.openImageFolder(rest);
        // A folder without manifest.json: the panel now asks for its layout (import-images answers).
        if (app.projectPanel.layoutDir == std::filesystem::path(rest)) return true;
        waiting = "images";
        waitPath = rest;
        waitUntil = app.now + kDefaultTimeout;
    } else if (cmd == "import-images") {
        // import-images turntable N DIR | import-images grid AZxEL DIR: a folder without a manifest.
        std::istringstream args(rest);
        std::string kind, count;
        args >> kind >> count;
        std::string dir;
        std::getline(args, dir);
        dir = trim(dir);
        ImportLayout layout;
        if (kind == "turntable") {
            layout.kind = ImportLayout::Kind::Turntable;
            layout.azimuthCount = std::stoi(count);
        } else if (kind == "grid") {
            layout.kind = ImportLayout::Kind::Grid;
            const size_t x = count.find('x');
            if (x == std::string::npos) throw Error("import-images grid needs AZxEL, got '" + count + "'");
            layout.azimuthCount = std::stoi(count.substr(0, x));
            layout.elevationCount = std::stoi(count.substr(x + 1));
        } else {
            throw Error("import-images needs 'turntable N DIR' or 'grid AZxEL DIR'");
        }
        app.openImageFolder(dir, layout);
        waiting = "images";
        waitPath = dir;
        waitUntil = app.now + kDefaultTimeout;
    } else if (cmd == "new") {
        app.requestNew();
    } else if (cmd == "save") {
        if (!app.doSave(rest)) throw Error("save failed: " + app.message);
    } else if (cmd == "close" || cmd == "quit-request") {
        app.requestQuit();
    } else if (cmd == "answer") {
        if (rest == "save")
            app.answerUnsaved(App::Answer::Save);
        else if (rest == "discard")
            app.answerUnsaved(App::Answer::Discard);
        else if (rest == "cancel")
            app.answerUnsaved(App::Answer::Cancel);
        else
            throw Error("answer save|discard|cancel");
    } else if (cmd == "recover-autosave") {
        if (app.modal != Modal::RecoverAutosave) throw Error("no autosave recovery is offered");
        app.answerRecover(true);
    } else if (cmd == "decline-autosave") {
        if (app.modal != Modal::RecoverAutosave) throw Error("no autosave recovery is offered");
        app.answerRecover(false);
    } else if (cmd == "set") {
        std::istringstream kv(rest);
        std::string key, value;
        kv >> key;
        std::getline(kv, value);
        value = trim(value);
        if (key.empty() || value.empty()) throw Error("set KEY VALUE");
        setValue(app, key, value);
    } else if (cmd == "tf-point") {
        std::istringstream a(rest);
        int index = -1;
        float value = 0, opacity = 0;
        if (!(a >> index >> value >> opacity)) throw Error("tf-point INDEX VALUE OPACITY");
        if (!TransferFunctionPanel::movePoint(app, index, value, opacity)) throw Error("no such point");
    } else if (cmd == "tf-add") {
        std::istringstream a(rest);
        float value = 0, opacity = 0;
        if (!(a >> value >> opacity)) throw Error("tf-add VALUE OPACITY");
        TransferFunctionPanel::addPoint(app, value, opacity);
    } else if (cmd == "tf-remove") {
        if (!TransferFunctionPanel::removePoint(app, std::stoi(rest)))
            throw Error("cannot remove that point");
    } else if (cmd == "panel") {
        const auto p = panelFromName(rest);
        if (!p) throw Error("unknown panel '" + rest + "'");
        app.panel = *p;
        app.panelRequested = true;
    } else if (cmd == "load-compare-csv") {
        if (!app.qualityChart.loadCsv(rest)) throw Error(app.qualityChart.csvError);
    } else if (cmd == "bake") {
        app.bake.start(app);
    } else if (cmd == "cancel-bake") {
        app.bake.cancel();
    } else if (cmd == "wait-bake") {
        waiting = "bake";
        waitUntil = timeoutFrom(kDefaultTimeout);
    } else if (cmd == "wait-idle") {
        waiting = "idle";
        waitUntil = timeoutFrom(kDefaultTimeout);
    } else if (cmd == "wait-frames") {
        waiting = "frames";
        waitFrames = std::stoi(rest);
    } else if (cmd == "wait-seconds") {
        waiting = "seconds";
        waitUntil = app.now + std::stod(rest);
    } else if (cmd == "wait-autosave") {
        waiting = "autosave";
        waitFrames = app.autosaveWrites; // the count to exceed
        waitUntil = timeoutFrom(60);
    } else if (cmd == "screenshot") {
        app.requestScreenshot(rest);
    } else if (cmd == "dump-state") {
        writeFileAtomic(rest, app.stateJson().dump(2) + "\n");
    } else if (cmd == "kill-self") {
        std::fflush(nullptr);
        std::raise(SIGKILL); // no destructors, no clean-up: what a crash or `kill -9` leaves
    } else if (cmd == "kill-during-autosave") {
        if (rest == "mid-write")
            app.killDuringAutosave = AutosaveKill::MidWrite;
        else if (rest == "before-rename")
            app.killDuringAutosave = AutosaveKill::BeforeRename;
        else
            throw Error("kill-during-autosave takes mid-write or before-rename, got '" + rest + "'");
    } else if (cmd == "reset-frame-stats") {
        app.frames = FrameStats{};
    } else if (cmd == "quit") {
        app.quit = true;
    } else {
        throw Error("unknown command '" + cmd + "'");
    }
    return true;
}

} // namespace eigenpack::studio
