// eigenpack bake PROJECT|IMAGEDIR -o PACK: cell PCA over a view set, written as a pack.
// With --render-stream (PROJECT only) the views are rendered band by band straight into the
// streaming bake (StreamingBake.h): render and PCA overlap, two bands of rows are held at most.
// With --device cuda as well (a CUDA build) the whole bake runs on the GPU (BakeProjectCuda.h):
// the CUDA ray caster renders each band into the GPU bake; only per-block results reach the host.
#include "CommandSupport.h"
#include "Commands.h"
#include "Progress.h"
#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/Budget.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/BestCellSize.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/player/Error.h"
#ifdef EIGENPACK_HAVE_CUDA_BAKE
#include "eigenpack/cuda/BakeProjectCuda.h"
#endif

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
    double bytes = 0;           // > 0: global rate-distortion budget in pack bytes
    double targetPsnr = 0;      // > 0: fewest bytes reaching this predicted PSNR (RGB)
    double scoreStep = -1;      // < 0: auto (searched when budgeting, float otherwise); 0 float; > 0 quantise
    int rdMaxK = 48;            // components baked per block before the budget picks k
    bool renderStream = false;  // render the project band by band into the streaming bake
    int bandCells = 1;          // rows of cells per band with --render-stream
    std::string device = "cpu"; // --render-stream: cpu, or cuda (the whole bake on the GPU)
    double alphaWeight = kAlphaSeparateWeight; // --alpha separate: the planner's weight of alpha
    bool scoreStepGiven = false, rdMaxKGiven = false;
    std::string basisCoding;    // --basis-coding levels|transform; empty: the project's (or the default)
    std::vector<int> cellSizes; // --cell-sizes: bake at each, keep the best (BestCellSize.h)
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Prints the streamed bake's stage times and memory.
void printStreamStats(const StreamingBakeStats& st, int views, int w, int h) {
    const double whole = double(views) * w * h * 4 * sizeof(float);
    std::printf(
        "stream   %d bands of %d rows: render %.2f s (%s rays/s), PCA %.2f s, wall %.2f s, overlap %.2f s, "
        "PCA waited %.2f s for bands\n",
        st.bands, st.bandRows, st.produceSeconds,
        formatCount(double(views) * w * h / std::max(st.produceSeconds, 1e-9)).c_str(), st.bakeSeconds,
        st.wallSeconds, st.overlapSeconds, st.waitSeconds);
    std::printf("memory   peak band memory %s (at most two bands held; the whole float view set is %s)\n",
                formatBytes(double(st.peakBandBytes)).c_str(), formatBytes(whole).c_str());
}

// The request the command line asks for: the input's (or --settings-from's) bake settings with
// the flags applied, and the project's rate-distortion budget unless the flags give one.
BakeRequest requestFrom(const BakeOptions& o, BakeSettings settings) {
    // --settings-from's project, or the input when it is a project file: read once, when needed.
    std::optional<Project> loaded;
    auto project = [&]() -> const Project& {
        if (!loaded) loaded = loadProject(o.settingsFrom.empty() ? o.input : o.settingsFrom);
        return *loaded;
    };
    const bool fromProject = !o.settingsFrom.empty() || !fs::is_directory(o.input);
    if (!o.settingsFrom.empty()) settings = project().bake;
    BakeRequest request;
    request.bake = applyOverrides(settings, o.overrides);
    RdBudgetSettings& rd = request.rd;
    rd.maxK = o.rdMaxK;
    rd.scoreStep = o.scoreStep;
    if (o.bytes > 0) {
        rd.mode = RdBudgetMode::Bytes;
        rd.bytes = o.bytes;
    } else if (o.targetPsnr > 0) {
        rd.mode = RdBudgetMode::TargetPsnr;
        rd.targetPsnr = o.targetPsnr;
    } else if (fromProject) {
        // The project's own budget (bake.rate_distortion, as the studio writes it).
        if (project().rdBudget.active()) {
            rd = project().rdBudget;
            if (o.scoreStepGiven) rd.scoreStep = o.scoreStep;
            if (o.rdMaxKGiven) rd.maxK = o.rdMaxK;
            if (rd.maxK < 1) throw Error("--rd-max-k must be at least 1");
        }
    }
    if (!rd.active() && o.scoreStep > 0) request.scoreStep = float(o.scoreStep);
    // The basis coding: the flag, else the project's (also under --bytes / --target-psnr).
    if (!o.basisCoding.empty()) {
        if (!rd.active())
            throw Error("--basis-coding codes the rows of a budgeted pack: add --bytes or --target-psnr (or "
                        "a project with bake.rate_distortion)");
        rd.transformBasis = o.basisCoding == "transform";
    } else if (fromProject) {
        rd.transformBasis = project().rdBudget.transformBasis;
    }
    return request;
}

// The k-per-cell map as a PNG, scaled up (nearest) to about the view size: one pixel per cell is
// too small to look at.
void writeKMap(const fs::path& file, const PackModel& model) {
    int w = 0, h = 0;
    std::vector<uint8_t> rgb = kMapRgb(model, w, h);
    int scale = std::max(1, std::min(model.imageWidth / std::max(1, w), model.imageHeight / std::max(1, h)));
    std::vector<uint8_t> big(size_t(w * scale) * size_t(h * scale) * 3);
    for (int y = 0; y < h * scale; ++y)
        for (int x = 0; x < w * scale; ++x)
            for (int c = 0; c < 3; ++c)
                big[(size_t(y) * size_t(w * scale) + size_t(x)) * 3 + size_t(c)] =
                    rgb[(size_t(y / scale) * size_t(w) + size_t(x / scale)) * 3 + size_t(c)];
    writePngRgb8(file, w * scale, h * scale, big);
}

void runBake(const BakeOptions& o) {
    if (o.bytes > 0 && o.targetPsnr > 0) throw Error("--bytes and --target-psnr exclude each other");
    if (o.rdMaxK < 1) throw Error("--rd-max-k must be at least 1");
    if (o.bandCells < 1) throw Error("--band-cells must be at least 1");
    if (o.device != "cpu" && o.device != "cuda")
        throw Error("--device must be cpu or cuda, got '" + o.device + "'");
    if (o.device == "cuda" && !o.renderStream)
        throw Error("--device cuda bakes on the GPU as it renders: add --render-stream (and give a project)");
#ifndef EIGENPACK_HAVE_CUDA_BAKE
    if (o.device == "cuda")
        throw Error(
            "--device cuda: this build has no CUDA (configure with -DEIGENPACK_WITH_CUDA=ON on a machine "
            "with the CUDA toolkit)");
#endif
    if (!(o.alphaWeight >= 0)) throw Error("--alpha-weight must be >= 0");
    if (!o.cellSizes.empty()) {
        if (o.overrides.cellSize) throw Error("--cell and --cell-sizes exclude each other");
        if (o.renderStream)
            throw Error("--cell-sizes bakes the views in memory once per size: leave out --render-stream");
    }
    if (o.renderStream && fs::is_directory(o.input))
        throw Error(fs::path(o.input),
                    "--render-stream renders a project: give its project file, not an image folder");
    BakeSettings inputSettings;
    std::string name;
    auto t0 = std::chrono::steady_clock::now();
    ImageSet set;
    std::optional<Project> project;
    if (o.renderStream) {
        project = loadProject(o.input);
        inputSettings = project->bake;
        name = project->name;
    } else {
        set = imageSetFromInput(o.input, &inputSettings, nullptr, &name);
    }
    const double loadSeconds = secondsSince(t0);
    const BakeRequest request = requestFrom(o, inputSettings);
    const BakeSettings& settings = request.bake;
    if (!o.cellSizes.empty() && !request.rd.active())
        throw Error("--cell-sizes: the budget chooses the cell size: add --bytes or --target-psnr (or bake a "
                    "project that has a rate-distortion budget)");
    // Separate alpha at weight 0 is the pipeline's (bakeProject, AlphaSplit.h fitSeparateAlpha);
    // a weight above 0 is a PCA in the planner's metric over the views in memory.
    const bool alphaSeparate = settings.separateAlpha;
    const bool alphaWeighted = alphaSeparate && o.alphaWeight > 0;
    if (o.alphaWeight > 0 && !alphaSeparate) throw Error("--alpha-weight needs --alpha separate");
    if (alphaWeighted && !o.cellSizes.empty())
        throw Error("--cell-sizes with --alpha-weight > 0: not supported; bake each --cell and compare");
    if (alphaWeighted && o.renderStream)
        throw Error("--alpha separate with --alpha-weight > 0 bakes from the views in memory: leave out "
                    "--render-stream");
    if (alphaSeparate && o.device == "cuda")
        throw Error("--device cuda: the GPU bake has no separate alpha yet: bake with --device cpu, or "
                    "--alpha keep / drop");
    const int viewCount = project ? ViewSet(project->viewSet).size() : set.size();
    const int width = project ? project->imageWidth : set.width();
    const int height = project ? project->imageHeight : set.height();

    std::string cellText = std::to_string(settings.cellSize) + " px cells";
    if (!o.cellSizes.empty()) {
        cellText = "cells of";
        for (size_t i = 0; i < o.cellSizes.size(); ++i)
            cellText +=
                (i ? i + 1 == o.cellSizes.size() ? " or " : ", " : " ") + std::to_string(o.cellSizes[i]);
        cellText += " px (the budget's choice)";
    }
    std::printf("bake     %s: %d views of %d x %d%s, %s, %s, %s, %s\n", name.c_str(), viewCount, width,
                height, project ? " (rendered in bands)" : "", cellText.c_str(),
                settings.channelMode == ChannelMode::JointRgba
                    ? (alphaSeparate        ? "joint RGBA, alpha separate"
                       : settings.dropAlpha ? "joint RGB (alpha dropped)"
                                            : "joint RGBA")
                    : (settings.dropAlpha ? "per channel, RGB (alpha dropped)" : "per channel"),
                settings.budget.mode == BudgetMode::FixedK
                    ? ("fixed k = " + std::to_string(settings.budget.fixedK)).c_str()
                    : ("explained variance " + std::to_string(settings.budget.explainedVariance).substr(0, 6))
                          .c_str(),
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
    double bakeSeconds = 0;
    BakedPack baked;
#ifdef EIGENPACK_HAVE_CUDA_BAKE
    if (project && o.device == "cuda") {
        const Volume volume = loadProjectVolume(*project);
        GpuBakeSettings gpu;
        gpu.bandCellRows = o.bandCells;
        GpuBakeStats st;
        CudaRenderStats rs;
        const auto tGpu = std::chrono::steady_clock::now();
        BakeRequest noBudget = request; // the budget after, timed as the CPU path's
        noBudget.rd = {};
        noBudget.scoreStep = 0;
        noBudget.bake = fullBakeSettings(request);
        PackModel full = bakeProjectOnGpu(*project, volume, noBudget, gpu, progress, &st, &rs).pack;
        bakeSeconds = secondsSince(tGpu);
        for (auto& [stage, bar] : bars)
            bar->finish();
        std::printf(
            "gpu      %s, %d bands of %d rows: render %.2f s (kernel %.2f s), gather %.2f s, PCA %.2f s, "
            "host %.2f s; %d blocks on the GPU, %d on the CPU; %s band on the device, %s of results "
            "downloaded (the float views: %s)\n",
            CudaRayCaster::deviceName().c_str(), st.bands, st.bandRows, st.produceSeconds, rs.kernelSeconds,
            st.gatherSeconds, st.pcaSeconds, st.hostSeconds, st.gpuBlocks, st.cpuBlocks,
            formatBytes(double(st.deviceBandBytes)).c_str(), formatBytes(double(st.downloadedBytes)).c_str(),
            formatBytes(double(viewCount) * width * height * 16).c_str());
        baked = applyBudget(std::move(full), request, progress);
    } else
#endif
        if (project) {
        const Volume volume = loadProjectVolume(*project);
        StreamingBakeSettings stream;
        stream.bandCellRows = o.bandCells;
        StreamingBakeStats st;
        baked = bakeProjectStreamed(*project, volume, request, stream, progress, &st);
        for (auto& [stage, bar] : bars)
            bar->finish();
        printStreamStats(st, viewCount, width, height);
        bakeSeconds = st.bakeSeconds;
    } else if (alphaWeighted) {
        // Joint PCA in the planner's metric (alpha scaled by sqrt(weight)), planned with the same
        // weight (AlphaSplit.h bakePackAlphaWeighted; no growth).
        BakeSettings weighted = fullBakeSettings(request);
        setAlphaMode(weighted, AlphaMode::Keep);
        PackModel full = bakePackAlphaWeighted(set, weighted, o.alphaWeight, progress);
        set = ImageSet{};
        for (auto& [stage, bar] : bars)
            bar->finish();
        bakeSeconds = secondsSince(tBake);
        if (request.rd.active()) {
            const RdOptions options = rdOptions(request.rd);
            const RdPlanner planner(full, rdPlannerSteps(request.rd), o.alphaWeight, options.int8Basis);
            baked = planBudget(planner, request.rd, progress);
        } else {
            baked = applyBudget(std::move(full), request, progress);
        }
    } else if (!o.cellSizes.empty()) {
        // One bake per size from the views in memory, each measured against them.
        BestCellSizeBake best =
            bakeBestCellSize(set, request, o.cellSizes, progress, [&](const CellSizeTrial& t) {
                for (auto& [stage, bar] : bars)
                    bar->finish();
                bars.clear();
                if (!t.failed.empty())
                    std::printf("cell     %d px: cannot meet the budget (%s)\n", t.cellSize,
                                t.failed.c_str());
                else
                    std::printf("cell     %d px: %s, predicted %.2f dB, measured %.2f dB\n", t.cellSize,
                                formatBytes(double(t.bytes)).c_str(), t.predictedPsnr, t.psnr);
                std::fflush(stdout);
            });
        std::printf("cell     kept %d px: %s; %zu bakes and evaluations in %.2f s (the figures below are "
                    "the kept bake's, its PCA stage the whole search)\n",
                    best.cellSize,
                    request.rd.mode == RdBudgetMode::Bytes ? "the highest measured PSNR"
                    : best.reached ? "the smallest pack reaching the target (measured)"
                                   : "no size reaches the target (measured): the highest PSNR",
                    best.trials.size(), secondsSince(tBake));
        baked = std::move(best.baked);
        set = ImageSet{};
        bakeSeconds = secondsSince(tBake);
    } else {
        // The views go once the PCA is done: planning needs only the baked model.
        baked = bakeProject(std::move(set), request, progress, [&] {
            for (auto& [stage, bar] : bars)
                bar->finish();
            bakeSeconds = secondsSince(tBake);
        });
    }
    for (auto& [stage, bar] : bars)
        bar->finish();
    const double bakeCpuSeconds = double(std::clock() - cpuBake) / CLOCKS_PER_SEC;
    const PackModel& model = baked.pack;
    if (baked.rd) {
        const RdBudgetSettings& rd = request.rd;
        std::printf("budget   %s: score step %s, predicted %.2f dB PSNR (RGB) in %s, measured size %s\n",
                    rd.mode == RdBudgetMode::Bytes ? ("<= " + formatBytes(rd.bytes)).c_str()
                                                   : (">= " + std::to_string(rd.targetPsnr) + " dB").c_str(),
                    baked.scoreStep > 0 ? std::to_string(baked.scoreStep).c_str() : "float32",
                    baked.predicted.psnr, formatBytes(baked.predicted.bytes).c_str(),
                    formatBytes(double(baked.bytes)).c_str());
        if (baked.growth.rounds > 0)
            std::printf("grow     %d re-bake%s of %d capped cells (+%d components, %d still capped): %.1f s "
                        "re-baking, %.1f s re-planning\n",
                        baked.growth.rounds, baked.growth.rounds == 1 ? "" : "s", baked.growth.blocksGrown,
                        baked.growth.componentsAdded, baked.growth.cappedLeft, baked.growth.bakeSeconds,
                        baked.growth.planSeconds);
    }

    fs::path out = o.out;
    if (out.has_parent_path()) fs::create_directories(out.parent_path());
    // The planner's last attempt is the file; serialise only when there was no planner.
    const auto tWrite = std::chrono::steady_clock::now();
    std::vector<std::byte> bytes = baked.rd ? std::move(baked.file) : serializePack(model);
    writeFileAtomic(out, bytes);
    const double writeSeconds = secondsSince(tWrite);
    double total = secondsSince(t0);
    if (baked.rd) {
        // Stages of the budgeted bake (wall clock): the planner's share is costing the score
        // steps, the search over them and the coding of the chosen pack.
        const RdTimings& t = baked.timings;
        std::printf("stages   %s %.2f s, PCA %.2f s, plan: costs %.2f s (%d score steps), search %.2f s "
                    "(%d candidates), coding %.2f s (%d attempt%s), write %.2f s; total %.2f s = %.2fx "
                    "(load + PCA)\n",
                    project ? "render (in the PCA stage)" : "load", project ? 0.0 : loadSeconds, bakeSeconds,
                    t.costSeconds, t.stepsCosted, t.searchSeconds, t.candidatesSearched, t.codingSeconds,
                    t.codingAttempts, t.codingAttempts == 1 ? "" : "s", writeSeconds, total,
                    total / std::max(1e-9, (project ? 0.0 : loadSeconds) + bakeSeconds));
    }

    if (!o.kMap.empty()) writeKMap(o.kMap, model);
    double raw = double(viewCount) * width * height * 4 * 4;
    std::printf("\n%s", packInfoText(model, bytes).c_str());
    std::printf("\nbaked in %.2f s (PCA stage), %.2f s in all; %.2f s CPU (%s); pack %s = %.1f%% of the "
                "float views (%s)\n",
                bakeSeconds, total, bakeCpuSeconds,
                project ? "render + PCA, all threads" : "PCA stage, all threads",
                formatBytes(double(bytes.size())).c_str(), 100.0 * double(bytes.size()) / raw,
                formatBytes(raw).c_str());
    std::printf("wrote    %s%s%s\n", out.string().c_str(), o.kMap.empty() ? "" : " + k map ", o.kMap.c_str());
}

} // namespace

void addBakeCommand(CLI::App& app) {
    auto options = std::make_shared<BakeOptions>();
    CLI::App* cmd =
        app.add_subcommand("bake", "Cell PCA of a view set (project or image folder) into a pack");
    cmd->add_option("input", options->input, "Project file (.json) or image-set folder (with manifest.json)")
        ->required()
        ->check(CLI::ExistingPath);
    cmd->add_option("-o,--out", options->out, "Pack file to write")->required();
    cmd->add_option("--k-map", options->kMap, "Also write the k-per-cell map as a PNG");
    cmd->add_option("--settings-from", options->settingsFrom,
                    "Take the bake settings from this project (e.g. when baking its rendered image folder)")
        ->check(CLI::ExistingFile);
    addBakeOverrideOptions(*cmd, options->overrides);
    cmd->add_option(
        "--bytes", options->bytes,
        "Global rate-distortion budget: the best pack of at most this many bytes (k per cell chosen "
        "across all cells; quantised, entropy-coded scores unless --score-step 0)");
    cmd->add_option(
        "--target-psnr", options->targetPsnr,
        "Global rate-distortion budget: the smallest pack whose predicted PSNR (RGB, dB) reaches this");
    CLI::Option* step = cmd->add_option("--score-step", options->scoreStep,
                                        "Score quantisation step (quantised, entropy-coded pack; 0: float32 "
                                        "scores; default: searched when budgeting)");
    CLI::Option* maxK =
        cmd->add_option("--rd-max-k", options->rdMaxK, "Components baked per cell before a budget chooses k")
            ->capture_default_str();
    cmd->add_option("--basis-coding", options->basisCoding,
                    "With a budget: levels (coded pixel values: the least GPU memory) or transform (each "
                    "cell's eigen-images DCT-coded: the smallest file, about twice the players' GPU memory; "
                    "docs/spatial-coding.md). Default: the project's bake.rate_distortion.basis_coding")
        ->check(CLI::IsMember({"levels", "transform"}));
    cmd->add_option("--cell-sizes", options->cellSizes,
                    "With a budget: bake at each of these cell sizes (e.g. 5,10,20) and keep the pack the "
                    "budget likes best, measured over every view (one bake and one evaluation per size)")
        ->delimiter(',')
        ->check(CLI::Range(1, 256));
    cmd->add_flag(
        "--render-stream", options->renderStream,
        "Render the project band by band straight into the bake (no image set on disk or in memory; "
        "render and PCA overlap, at most two bands of rows held; the same pack as baking the project)");
    cmd->add_option("--band-cells", options->bandCells, "Rows of cells per band with --render-stream")
        ->capture_default_str();
    cmd->add_option(
           "--device", options->device,
           "With --render-stream: cpu, or cuda to render and bake on the GPU (a CUDA build; the views "
           "never reach the host)")
        ->capture_default_str();
    cmd->add_option(
           "--alpha-weight", options->alphaWeight,
           "With --alpha separate: the PCA's and the budget's weight of alpha's squared error beside "
           "one RGB value's (3 g^2 for a background of grey g: 0 black, alpha regressed on the RGB "
           "components at no score bytes; 0.03 grey 0.1; 3 white; 1 is --alpha keep's PCA)")
        ->capture_default_str();
    cmd->callback([options, step, maxK] {
        options->scoreStepGiven = step->count() > 0;
        options->rdMaxKGiven = maxK->count() > 0;
        runBake(*options);
    });
}

} // namespace eigenpack::cli
