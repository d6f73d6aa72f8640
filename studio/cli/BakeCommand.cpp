// eigenpack bake PROJECT|IMAGEDIR -o PACK: cell PCA over a view set, written as a pack.
// With --render-stream (PROJECT only) the views are rendered band by band straight into the
// streaming bake (StreamingBake.h): render and PCA overlap, two bands of rows are held at most.
#include "CommandSupport.h"
#include "Commands.h"
#include "Progress.h"

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/Budget.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/core/StreamingBake.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <optional>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

struct BakeOptions {
    std::string input;
    std::string out;
    std::string kMap;
    std::string settingsFrom;
    BakeOverrides overrides;
    double bytes = 0;        // > 0: global rate-distortion budget in pack bytes
    double targetPsnr = 0;   // > 0: fewest bytes reaching this predicted PSNR (RGB)
    double scoreStep = -1;   // < 0: auto (searched when budgeting, float otherwise); 0 float; > 0 quantise
    int rdMaxK = 48;         // components baked per block before the budget picks k
    bool renderStream = false; // render the project band by band into the streaming bake
    int bandCells = 1;         // rows of cells per band with --render-stream
    bool scoreStepGiven = false, rdMaxKGiven = false;
};

// Renders the project band by band into bakePackStreamed; prints the stage times and memory.
PackModel streamedBake(const Project& project, const BakeSettings& settings, int bandCells,
                       const BakeProgress& progress, double& pcaSeconds) {
    Volume volume = loadProjectVolume(project);
    ViewSet viewSet = projectViewSet(project, volume);
    RayCaster caster(volume, project.transferFunction, project.render);
    const int w = project.imageWidth, h = project.imageHeight;
    RenderStats total;
    BandSource source = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& views) {
        for (int v = 0; v < viewSet.size(); ++v) {
            RenderStats stats;
            views[size_t(v)] = caster.renderRows(viewSet[v].camera, w, h, firstRow, rowCount, &stats);
            total.rays += stats.rays;
            total.samples += stats.samples;
        }
    };
    StreamingBakeSettings stream;
    stream.bandCellRows = bandCells;
    StreamingBakeStats st;
    PackModel model = bakePackStreamed(viewSet, w, h, source, settings, stream, progress, &st);
    pcaSeconds = st.bakeSeconds;
    const double whole = double(viewSet.size()) * w * h * 4 * sizeof(float);
    std::printf("stream   %d bands of %d rows: render %.2f s (%s rays/s), PCA %.2f s, wall %.2f s, overlap %.2f s, "
                "PCA waited %.2f s for bands\n",
                st.bands, st.bandRows, st.produceSeconds,
                formatCount(double(viewSet.size()) * w * h / std::max(st.produceSeconds, 1e-9)).c_str(),
                st.bakeSeconds, st.wallSeconds, st.overlapSeconds, st.waitSeconds);
    std::printf("memory   peak band memory %s (at most two bands held; the whole float view set is %s)\n",
                formatBytes(double(st.peakBandBytes)).c_str(), formatBytes(whole).c_str());
    return model;
}

void runBake(const BakeOptions& o) {
    if (o.bytes > 0 && o.targetPsnr > 0) throw Error("--bytes and --target-psnr exclude each other");
    if (o.rdMaxK < 1) throw Error("--rd-max-k must be at least 1");
    if (o.bandCells < 1) throw Error("--band-cells must be at least 1");
    if (o.renderStream && fs::is_directory(o.input))
        throw Error(fs::path(o.input), "--render-stream renders a project: give its project file, not an image folder");
    BakeSettings settings;
    std::string name;
    auto t0 = std::chrono::steady_clock::now();
    ImageSet set;
    std::optional<Project> project;
    if (o.renderStream) {
        project = loadProject(o.input);
        settings = project->bake;
        name = project->name;
    } else {
        set = imageSetFromInput(o.input, &settings, nullptr, &name);
    }
    if (!o.settingsFrom.empty()) settings = loadProject(o.settingsFrom).bake;
    settings = applyOverrides(settings, o.overrides);
    const int viewCount = project ? ViewSet(project->viewSet).size() : set.size();
    const int width = project ? project->imageWidth : set.width();
    const int height = project ? project->imageHeight : set.height();
    // The project's own rate-distortion budget (bake.rate_distortion, as the studio writes it)
    // applies unless the command line gives one.
    BakeOptions opt = o;
    if (o.bytes <= 0 && o.targetPsnr <= 0 && (!o.settingsFrom.empty() || !fs::is_directory(o.input))) {
        const RdBudgetSettings rd = loadProject(o.settingsFrom.empty() ? o.input : o.settingsFrom).rdBudget;
        if (rd.mode == RdBudgetMode::Bytes) opt.bytes = rd.bytes;
        if (rd.mode == RdBudgetMode::TargetPsnr) opt.targetPsnr = rd.targetPsnr;
        if (rd.active() && !o.scoreStepGiven) opt.scoreStep = rd.scoreStep;
        if (rd.active() && !o.rdMaxKGiven) opt.rdMaxK = rd.maxK;
        if (opt.rdMaxK < 1) throw Error("--rd-max-k must be at least 1");
    }

    std::printf("bake     %s: %d views of %d x %d%s, %d px cells, %s, %s, %s\n", name.c_str(), viewCount, width, height,
                project ? " (rendered in bands)" : "", settings.cellSize,
                settings.channelMode == ChannelMode::JointRgba ? (settings.dropAlpha ? "joint RGB (alpha dropped)" : "joint RGBA")
                                                                : (settings.dropAlpha ? "per channel, RGB (alpha dropped)" : "per channel"),
                settings.budget.mode == BudgetMode::FixedK
                    ? ("fixed k = " + std::to_string(settings.budget.fixedK)).c_str()
                    : ("explained variance " + std::to_string(settings.budget.explainedVariance).substr(0, 6)).c_str(),
                settings.storage == StorageType::Float16 ? "fp16" : "fp32");
    std::fflush(stdout);

    std::map<std::string, std::unique_ptr<Progress>> bars;
    BakeProgress progress;
    progress.report = [&](const char* stage, int done, int total) {
        auto& bar = bars[stage];
        if (!bar) bar = std::make_unique<Progress>(stage, total);
        bar->update(done);
        if (done >= total) bar->finish();
    };
    auto tBake = std::chrono::steady_clock::now();
    const std::clock_t cpuBake = std::clock(); // process CPU time, all threads: fairer on a shared machine
    const bool budgeted = opt.bytes > 0 || opt.targetPsnr > 0;
    if (budgeted) { // a generous k_max; the global budget truncates it
        settings.budget.mode = BudgetMode::FixedK;
        settings.budget.fixedK = opt.rdMaxK;
        settings.budget.maxK = opt.rdMaxK;
    }
    double bakeSeconds = 0;
    PackModel model;
    if (project) {
        model = streamedBake(*project, settings, o.bandCells, progress, bakeSeconds);
        for (auto& [stage, bar] : bars) bar->finish();
    } else {
        model = bakePack(set, settings, progress);
        for (auto& [stage, bar] : bars) bar->finish();
        bakeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tBake).count();
    }
    const double bakeCpuSeconds = double(std::clock() - cpuBake) / CLOCKS_PER_SEC;
    if (budgeted) {
        RdOptions rd;
        rd.target = opt.bytes > 0 ? RdTargetKind::Bytes : RdTargetKind::Psnr;
        rd.bytes = opt.bytes;
        rd.psnrDb = opt.targetPsnr;
        rd.scoreStep = float(opt.scoreStep);
        RdResult r = rateDistortionPack(model, rd);
        std::printf("budget   %s: score step %s, predicted %.2f dB PSNR (RGB) in %s, measured size %s\n",
                    opt.bytes > 0 ? ("<= " + formatBytes(opt.bytes)).c_str() : (">= " + std::to_string(opt.targetPsnr) + " dB").c_str(),
                    r.scoreStep > 0 ? std::to_string(r.scoreStep).c_str() : "float32", r.predicted.psnr,
                    formatBytes(r.predicted.bytes).c_str(), formatBytes(double(r.bytes)).c_str());
        model = std::move(r.pack);
    } else if (opt.scoreStep > 0) {
        quantizeScores(model, float(opt.scoreStep));
    }

    fs::path out = o.out;
    if (out.has_parent_path()) fs::create_directories(out.parent_path());
    writePack(out, model);
    std::vector<std::byte> bytes = serializePack(model);
    double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    if (!o.kMap.empty()) {
        int w = 0, h = 0;
        std::vector<uint8_t> rgb = kMapRgb(model, w, h);
        // One pixel per cell is too small to look at: scale up (nearest) to about the view size.
        int scale = std::max(1, std::min(model.imageWidth / std::max(1, w), model.imageHeight / std::max(1, h)));
        std::vector<uint8_t> big(size_t(w * scale) * size_t(h * scale) * 3);
        for (int y = 0; y < h * scale; ++y)
            for (int x = 0; x < w * scale; ++x)
                for (int c = 0; c < 3; ++c)
                    big[(size_t(y) * size_t(w * scale) + size_t(x)) * 3 + size_t(c)] =
                        rgb[(size_t(y / scale) * size_t(w) + size_t(x / scale)) * 3 + size_t(c)];
        writePngRgb8(o.kMap, w * scale, h * scale, big);
    }
    double raw = double(viewCount) * width * height * 4 * 4;
    std::printf("\n%s", packInfoText(model, bytes).c_str());
    std::printf("\nbaked in %.2f s (PCA stage), %.2f s in all; %.2f s CPU (%s); pack %s = %.1f%% of the float views (%s)\n",
                bakeSeconds, total, bakeCpuSeconds, project ? "render + PCA, all threads" : "PCA stage, all threads",
                formatBytes(double(bytes.size())).c_str(), 100.0 * double(bytes.size()) / raw, formatBytes(raw).c_str());
    std::printf("wrote    %s%s%s\n", out.string().c_str(), o.kMap.empty() ? "" : " + k map ", o.kMap.c_str());
}

} // namespace

void addBakeCommand(CLI::App& app) {
    auto options = std::make_shared<BakeOptions>();
    CLI::App* cmd = app.add_subcommand("bake", "Cell PCA of a view set (project or image folder) into a pack");
    cmd->add_option("input", options->input, "Project file (.json) or image-set folder (with manifest.json)")
        ->required()
        ->check(CLI::ExistingPath);
    cmd->add_option("-o,--out", options->out, "Pack file to write")->required();
    cmd->add_option("--k-map", options->kMap, "Also write the k-per-cell map as a PNG");
    cmd->add_option("--settings-from", options->settingsFrom,
                    "Take the bake settings from this project (e.g. when baking its rendered image folder)")
        ->check(CLI::ExistingFile);
    addBakeOverrideOptions(*cmd, options->overrides);
    cmd->add_option("--bytes", options->bytes,
                    "Global rate-distortion budget: the best pack of at most this many bytes (k per cell chosen "
                    "across all cells; quantised, entropy-coded scores unless --score-step 0)");
    cmd->add_option("--target-psnr", options->targetPsnr,
                    "Global rate-distortion budget: the smallest pack whose predicted PSNR (RGB, dB) reaches this");
    CLI::Option* step = cmd->add_option("--score-step", options->scoreStep,
                    "Score quantisation step (quantised, entropy-coded pack; 0: float32 scores; default: searched when budgeting)");
    CLI::Option* maxK =
        cmd->add_option("--rd-max-k", options->rdMaxK, "Components baked per cell before a budget chooses k")
            ->capture_default_str();
    cmd->add_flag("--render-stream", options->renderStream,
                  "Render the project band by band straight into the bake (no image set on disk or in memory; "
                  "render and PCA overlap, at most two bands of rows held; the same pack as baking the project)");
    cmd->add_option("--band-cells", options->bandCells, "Rows of cells per band with --render-stream")
        ->capture_default_str();
    cmd->callback([options, step, maxK] {
        options->scoreStepGiven = step->count() > 0;
        options->rdMaxKGiven = maxK->count() > 0;
        runBake(*options);
    });
}

} // namespace eigenpack::cli
