// eigenpack report PROJECT|IMAGEDIR -o DIR: sweep cell sizes x budgets; a table (CSV + Markdown)
// and plots of quality against pack bytes and against reconstruction time (the thesis'
// figures 4.17-4.19, for our data). One PCA per cell size: every budget is a truncation of it.
#include "CommandSupport.h"
#include "Commands.h"
#include "CompareCommand.h"
#include "Progress.h"
#include "SvgPlot.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/core/SpeedBench.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"
#ifdef EIGENPACK_HAVE_OPENCL
#include "eigenpack/opencl/OpenClReconstructor.h"
#endif

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

struct ReportOptions {
    std::string input;
    std::string out;
    std::vector<int> cells{5, 10, 20, 30};
    std::vector<int> fixedK{1, 2, 4, 8, 16, 32};
    std::vector<double> variances{0.9, 0.95, 0.98, 0.99, 0.995, 0.999};
    int maxK = 0;        // 0: per cell size, max(64, cell^2 / 3)
    int metricViews = 0; // 0: all
    std::string storage = "fp16";
    bool speed = false;  // also time the fast backends (CPU SIMD, OpenCL) per row
    std::string cudaFps; // --cuda-fps: cuda_bench --sweep JSON lines (measured on a GPU machine)
    bool compare = false;
    CompareOptions compareOptions;
};

struct Row {
    int cell;
    std::string budget;
    double meanK; // PackInfo.h meanK
    uint64_t bytes;
    double psnr; // the set PSNR (Metrics.h setPsnr)
    double psnrMean, psnrWorst, ssimMean, ssimWorst, ssim7Mean;
    double msPerFrame;
    double fpsCpu = 0, fpsOpenCl = 0; // --speed: fast backends, RGBA8 output, fp16 basis
    double fpsCuda = 0;               // --cuda-fps: measured elsewhere for this layout (fixed k only)
};

// Frames/s that `cuda_bench --sweep W H` measured per (width, height, cell, k), fp16 -> RGBA8,
// and the device named in its cuda-read line.
struct CudaSweep {
    std::string device = "CUDA";
    std::map<std::array<int, 4>, double> fps;
};

CudaSweep readCudaSweep(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path, "cannot open the CUDA sweep file");
    CudaSweep sweep;
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        if (line.empty()) continue;
        nlohmann::json j;
        try {
            j = nlohmann::json::parse(line);
            const std::string backend = j.at("backend").get<std::string>();
            if (backend == "cuda-read") {
                sweep.device = j.value("device", sweep.device);
            } else if (backend == "cuda" && j.value("storage", "") == "fp16" &&
                       j.value("output", "") == "rgba8") {
                const double fps = j.at("fps").get<double>();
                if (!(fps > 0) || !std::isfinite(fps))
                    throw Error(path, "line " + std::to_string(number) + ": fps is not positive");
                sweep.fps[{j.at("width").get<int>(), j.at("height").get<int>(), j.at("cell").get<int>(),
                           j.at("k").get<int>()}] = fps;
            }
        } catch (const nlohmann::json::exception& e) {
            throw Error(path,
                        "line " + std::to_string(number) + " is not a cuda_bench JSON line: " + e.what());
        }
    }
    if (sweep.fps.empty())
        throw Error(path, "no cuda fp16 -> rgba8 lines (expected the output of cuda_bench --sweep)");
    return sweep;
}

// Frames/s of the fast backends on this row's pack (fp16 basis, RGBA8 output).
void timeFastBackends(const PackModel& model, Row& r) {
    const RuntimePack pack = buildRuntimePack(model, StorageType::Float16);
    CpuSimdReconstructor cpu(pack);
    r.fpsCpu = benchBackend(cpu, pack, OutputFormat::Rgba8, 0, 0.3).fps;
#ifdef EIGENPACK_HAVE_OPENCL
    if (openClAvailable()) {
        OpenClReconstructor cl(pack);
        r.fpsOpenCl = benchBackend(cl, pack, OutputFormat::Rgba8, 0, 0.3).fps;
    }
#endif
}

Row evaluate(const PackModel& model, const ImageSet& truth, const std::vector<int>& views, int cell,
             std::string budget) {
    Row r{};
    r.cell = cell;
    r.budget = std::move(budget);
    r.bytes = serializePack(model).size();
    r.meanK = meanK(model);

    // Time first, alone on one thread (the metrics below keep every core busy).
    {
        ImageRGBA image;
        size_t n = std::min<size_t>(views.size(), 24);
        reconstructView(model, views[0], image); // warm the caches and the allocation
        auto t0 = std::chrono::steady_clock::now();
        for (size_t i = 0; i < n; ++i)
            reconstructView(model, views[i], image);
        r.msPerFrame =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
            double(n);
    }
    EvaluateOptions eo;
    eo.views = views;
    const SetMetrics s = evaluatePack(model, truth, eo);
    r.psnr = s.psnrOverall;
    r.psnrMean = s.psnrMean;
    r.psnrWorst = s.psnrWorst;
    r.ssimMean = s.ssimMean;
    r.ssimWorst = s.ssimWorst;
    r.ssim7Mean = s.ssimUniform7Mean;
    return r;
}

// The study of one cell size: one PCA with up to maxK components, every budget a truncation of it.
void sweepCellSize(const ReportOptions& o, const ImageSet& set, const BakeSettings& base,
                   const std::vector<int>& views, int cell, std::vector<Row>& rows) {
    BakeRequest request;
    BakeSettings& bake = request.bake;
    bake = base;
    bake.cellSize = cell;
    bake.storage = o.storage == "fp32" ? StorageType::Float32 : StorageType::Float16;
    bake.budget.mode = BudgetMode::FixedK;
    int maxK = o.maxK > 0 ? o.maxK : std::max(64, cell * cell / 3);
    bake.budget.fixedK = maxK;
    bake.budget.maxK = maxK;
    std::printf("cell %2d px: PCA with up to %d components\n", cell, maxK);
    std::fflush(stdout);
    auto t0 = std::chrono::steady_clock::now();
    const PackModel full = bakeProject(set, request).pack;
    double bakeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::vector<std::pair<std::string, BudgetSettings>> budgets;
    for (int k : o.fixedK) {
        BudgetSettings b = bake.budget;
        b.mode = BudgetMode::FixedK;
        b.fixedK = k;
        budgets.push_back({"k=" + std::to_string(k), b});
    }
    for (double v : o.variances) {
        BudgetSettings b = bake.budget;
        b.mode = BudgetMode::ExplainedVariance;
        b.explainedVariance = v;
        std::ostringstream label;
        label << "ev=" << v;
        budgets.push_back({label.str(), b});
    }
    Progress progress("settings", int(budgets.size()));
    int done = 0;
    for (const auto& [label, b] : budgets) {
        const PackModel model = rebudget(full, b);
        rows.push_back(evaluate(model, set, views, cell, label));
        if (o.speed) timeFastBackends(model, rows.back());
        progress.update(++done);
    }
    progress.finish();
    std::printf("  PCA %.1f s\n", bakeSeconds);
}

// The sweep's table: report.csv for scripts, report.md for docs. Returns the Markdown table.
std::string writeReportTables(const ReportOptions& o, const std::vector<Row>& rows, const ImageSet& set,
                              const std::vector<int>& views, const std::string& name,
                              const std::optional<CudaSweep>& cuda, const fs::path& out) {
    const bool withCuda = cuda.has_value();
    // Table: CSV for scripts, Markdown for docs.
    std::string csv = "cell_px,budget,mean_k,pack_bytes,psnr_mean_db,psnr_worst_db,ssim_mean,ssim_worst,"
                      "ssim7_mean,ms_per_frame,fps_cpu_fast,fps_opencl,fps_cuda,psnr_db\n";
    std::string md =
        "| cell px | budget | mean k | pack bytes | PSNR set / mean / worst (dB) | SSIM mean / worst | "
        "SSIM 7x7 mean | ms / frame |";
    if (o.speed) md += " FPS CPU fast | FPS OpenCL |";
    if (withCuda) md += " FPS CUDA (" + cuda->device + ") |";
    md += "\n|---|---|---|---|---|---|---|---|";
    if (o.speed) md += "---|---|";
    if (withCuda) md += "---|";
    md += "\n";
    for (const Row& r : rows) {
        char line[512];
        std::snprintf(
            line, sizeof line, "%d,%s,%.2f,%llu,%.3f,%.3f,%.5f,%.5f,%.5f,%.3f,%.1f,%.1f,%.1f,%.3f\n", r.cell,
            r.budget.c_str(), r.meanK, static_cast<unsigned long long>(r.bytes), r.psnrMean, r.psnrWorst,
            r.ssimMean, r.ssimWorst, r.ssim7Mean, r.msPerFrame, r.fpsCpu, r.fpsOpenCl, r.fpsCuda, r.psnr);
        csv += line;
        std::snprintf(line, sizeof line,
                      "| %d | %s | %.1f | %s | %.2f / %.2f / %.2f | %.4f / %.4f | %.4f | %.2f |", r.cell,
                      r.budget.c_str(), r.meanK, formatBytes(double(r.bytes)).c_str(), r.psnr, r.psnrMean,
                      r.psnrWorst, r.ssimMean, r.ssimWorst, r.ssim7Mean, r.msPerFrame);
        md += line;
        if (o.speed) {
            std::snprintf(line, sizeof line, " %.0f | %.0f |", r.fpsCpu, r.fpsOpenCl);
            md += line;
        }
        if (withCuda) {
            if (r.fpsCuda > 0)
                std::snprintf(line, sizeof line, " %.0f |", r.fpsCuda);
            else
                std::snprintf(line, sizeof line, " – |");
            md += line;
        }
        md += "\n";
    }
    writeFileAtomic(out / "report.csv", csv);
    writeFileAtomic(out / "report.md",
                    "# Report: " + name + "\n\n" + std::to_string(set.size()) + " views of " +
                        std::to_string(set.width()) + " x " + std::to_string(set.height()) +
                        ", metrics over " + std::to_string(views.size()) + " views, storage " + o.storage +
                        ".\n\n" +
                        (withCuda ? "FPS CUDA: measured by `cuda_bench --sweep` on " + cuda->device +
                                        " for the same layout (cell size and k, fp16 basis, RGBA8); "
                                        "only fixed-k rows have a matching layout.\n\n"
                                  : std::string()) +
                        md);

    return md;
}

// The sweep's plots: quality against bytes and time (and frames/s with --speed / --cuda-fps).
void writeReportPlots(const ReportOptions& o, const std::vector<Row>& rows, const ImageSet& set,
                      const std::string& name, const std::optional<CudaSweep>& cuda, const fs::path& out) {
    const bool withCuda = cuda.has_value();
    // Plots: one series per (cell size, budget family).
    // sortByX: a curve along x (bytes); otherwise in budget order (time is noisy, not monotone).
    auto series = [&](auto xOf, auto yOf, bool sortByX) {
        std::vector<PlotSeries> all;
        for (int cell : o.cells)
            for (const char* family : {"k=", "ev="}) {
                PlotSeries s;
                s.label = std::to_string(cell) + " px, " + (family[0] == 'k' ? "fixed k" : "expl. var.");
                for (const Row& r : rows)
                    if (r.cell == cell && r.budget.rfind(family, 0) == 0) {
                        s.x.push_back(xOf(r));
                        s.y.push_back(yOf(r));
                    }
                std::vector<size_t> order(s.x.size());
                for (size_t i = 0; i < order.size(); ++i)
                    order[i] = i;
                if (sortByX)
                    std::sort(order.begin(), order.end(),
                              [&](size_t a, size_t b) { return s.x[a] < s.x[b]; });
                PlotSeries sorted{s.label, {}, {}, {}};
                for (size_t i : order) {
                    sorted.x.push_back(s.x[i]);
                    sorted.y.push_back(s.y[i]);
                }
                all.push_back(sorted);
            }
        return all;
    };
    auto bytesOf = [](const Row& r) { return double(r.bytes); };
    auto msOf = [](const Row& r) { return r.msPerFrame; };
    auto psnrOf = [](const Row& r) { return r.psnr; };
    auto ssimOf = [](const Row& r) { return r.ssimMean; };
    std::string where = name + ", " + std::to_string(set.size()) + " views";
    writeSvgPlot(out / "psnr_vs_bytes.svg",
                 {"PSNR against pack bytes (" + where + ")", "pack bytes", "set PSNR (dB)", true},
                 series(bytesOf, psnrOf, true));
    writeSvgPlot(out / "ssim_vs_bytes.svg",
                 {"SSIM against pack bytes (" + where + ")", "pack bytes", "mean SSIM", true},
                 series(bytesOf, ssimOf, true));
    writeSvgPlot(out / "psnr_vs_time.svg",
                 {"PSNR against reconstruction time (" + where + ")",
                  "ms per frame (reference CPU, 1 thread)", "set PSNR (dB)", true},
                 series(msOf, psnrOf, false));
    writeSvgPlot(out / "ssim_vs_time.svg",
                 {"SSIM against reconstruction time (" + where + ")",
                  "ms per frame (reference CPU, 1 thread)", "mean SSIM", true},
                 series(msOf, ssimOf, false));
    if (o.speed) {
        auto fpsCpuOf = [](const Row& r) { return r.fpsCpu; };
        auto fpsClOf = [](const Row& r) { return r.fpsOpenCl; };
        writeSvgPlot(out / "psnr_vs_fps_cpu.svg",
                     {"PSNR against frames/s, CPU SIMD, all cores (" + where + ")",
                      "frames/s (RGBA8, fp16 basis)", "set PSNR (dB)", true},
                     series(fpsCpuOf, psnrOf, false));
        writeSvgPlot(out / "ssim_vs_fps_cpu.svg",
                     {"SSIM against frames/s, CPU SIMD, all cores (" + where + ")",
                      "frames/s (RGBA8, fp16 basis)", "mean SSIM", true},
                     series(fpsCpuOf, ssimOf, false));
        if (std::any_of(rows.begin(), rows.end(), [](const Row& r) { return r.fpsOpenCl > 0; })) {
            writeSvgPlot(out / "psnr_vs_fps_opencl.svg",
                         {"PSNR against frames/s, OpenCL (" + where + ")", "frames/s (RGBA8, fp16 basis)",
                          "set PSNR (dB)", true},
                         series(fpsClOf, psnrOf, false));
            writeSvgPlot(out / "ssim_vs_fps_opencl.svg",
                         {"SSIM against frames/s, OpenCL (" + where + ")", "frames/s (RGBA8, fp16 basis)",
                          "mean SSIM", true},
                         series(fpsClOf, ssimOf, false));
        }
    }
    if (withCuda) {
        // Fixed-k rows only (the sweep's layouts); series() skips nothing, so filter here.
        auto fpsCudaOf = [](const Row& r) { return r.fpsCuda; };
        auto cudaSeries = [&](auto yOf) {
            std::vector<PlotSeries> all;
            for (const PlotSeries& s : series(fpsCudaOf, yOf, false)) {
                PlotSeries kept{s.label, {}, {}, {}};
                for (size_t i = 0; i < s.x.size(); ++i)
                    if (s.x[i] > 0) {
                        kept.x.push_back(s.x[i]);
                        kept.y.push_back(s.y[i]);
                    }
                if (!kept.x.empty()) all.push_back(kept);
            }
            return all;
        };
        writeSvgPlot(out / "psnr_vs_fps_cuda.svg",
                     {"PSNR against frames/s, CUDA on " + cuda->device + " (" + where + ")",
                      "frames/s (RGBA8, fp16 basis)", "set PSNR (dB)", true},
                     cudaSeries(psnrOf));
        writeSvgPlot(out / "ssim_vs_fps_cuda.svg",
                     {"SSIM against frames/s, CUDA on " + cuda->device + " (" + where + ")",
                      "frames/s (RGBA8, fp16 basis)", "mean SSIM", true},
                     cudaSeries(ssimOf));
    }
    std::printf(
        "\nwrote    %s/{report.csv, report.md, psnr_vs_bytes.svg, ssim_vs_bytes.svg, psnr_vs_time.svg, "
        "ssim_vs_time.svg}\n",
        out.string().c_str());
}

void runReport(const ReportOptions& o) {
    std::string name;
    BakeSettings base;
    std::optional<CudaSweep> cuda; // read first: a bad file fails before the long sweep
    if (!o.cudaFps.empty()) cuda = readCudaSweep(o.cudaFps);
    ImageSet set = imageSetFromInput(o.input, &base, nullptr, &name);
    if (base.separateAlpha) { // the sweep bakes cells with bakePack: keep, as a project without bake.alpha
        std::printf(
            "report   the project's bake.alpha separate is not swept: the sweep keeps alpha in the PCA\n");
        setAlphaMode(base, AlphaMode::Keep);
    }
    fs::path out = o.out;
    fs::create_directories(out);

    std::vector<int> views;
    int n = o.metricViews > 0 ? std::min(o.metricViews, set.size()) : set.size();
    for (int i = 0; i < n; ++i)
        views.push_back(int(int64_t(i) * set.size() / n));

    std::vector<Row> rows;
    for (int cell : o.cells)
        sweepCellSize(o, set, base, views, cell, rows);
    if (cuda) {
        for (Row& r : rows)
            if (r.budget.rfind("k=", 0) == 0) {
                const auto it =
                    cuda->fps.find({set.width(), set.height(), r.cell, std::stoi(r.budget.substr(2))});
                if (it != cuda->fps.end()) r.fpsCuda = it->second;
            }
    }
    const std::string md = writeReportTables(o, rows, set, views, name, cuda, out);
    std::printf("\n%s", md.c_str());
    writeReportPlots(o, rows, set, name, cuda, out);
}

} // namespace

void addReportCommand(CLI::App& app) {
    auto o = std::make_shared<ReportOptions>();
    CLI::App* cmd =
        app.add_subcommand("report", "Sweep cell sizes x budgets: table and plots of quality vs bytes/time");
    cmd->add_option("input", o->input, "Project file or image-set folder")
        ->required()
        ->check(CLI::ExistingPath);
    cmd->add_option("-o,--out", o->out, "Output folder")->required();
    cmd->add_option("--cells", o->cells, "Cell sizes in pixels")->capture_default_str();
    cmd->add_option("--k", o->fixedK, "Fixed-k budgets")->capture_default_str();
    cmd->add_option("--variance", o->variances, "Explained-variance budgets")->capture_default_str();
    cmd->add_option("--max-k", o->maxK,
                    "Components computed per cell; budgets are truncations (0: max(64, cell^2/3))")
        ->capture_default_str();
    cmd->add_option("--metric-views", o->metricViews, "Evaluate on this many evenly spread views (0: all)")
        ->capture_default_str();
    cmd->add_option("--storage", o->storage, "fp16 or fp32")
        ->check(CLI::IsMember({"fp16", "fp32"}))
        ->capture_default_str();
    cmd->add_flag("--speed", o->speed,
                  "Also time the fast backends (CPU SIMD, OpenCL) per setting: FPS columns and plots");
    cmd->add_option(
           "--cuda-fps", o->cudaFps,
           "JSON lines of `cuda_bench --sweep W H` (run on a GPU machine): adds a CUDA FPS column and plots "
           "for the fixed-k rows")
        ->check(CLI::ExistingFile);
    cmd->add_flag("--compare", o->compare,
                  "Instead of the sweep: compare the pack's compression steps with ASTC, BC1, JPEG and WebP "
                  "(compare.csv, compare.md, compare_psnr.svg; docs/compression.md)");
    addCompareOptions(*cmd, o->compareOptions);
    cmd->callback([o] {
        if (o->compare) {
            CompareOptions c = o->compareOptions;
            c.input = o->input;
            c.out = o->out;
            runCompare(c);
        } else {
            runReport(*o);
        }
    });
}

} // namespace eigenpack::cli
