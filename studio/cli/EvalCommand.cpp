// eigenpack eval PACK --views DIR: reconstruct every view and compare it with the ground truth.
#include "CommandSupport.h"
#include "Commands.h"
#include "Progress.h"
#include "RuntimeFigures.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/io/CodecBaselines.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

struct EvalOptions {
    std::string pack;
    std::string views;
    bool json = false;
    std::string heatMap;
    std::string seams;
    int seamKernel = 3;
    bool playerBench = false;
    bool codecs = false;
};

// ASTC 6x6 and BC1 on the same views: at their own rate (the views' size) and at the pack's
// bytes (each view coded at the largest size that fits, upscaled back for the metrics).
std::vector<ComparePoint> textureCodecs(const ImageSet& truth, uint64_t packBytes) {
    std::vector<ComparePoint> out;
    for (int block : {6, 0}) {
        CodecBaselineSettings s;
        s.astcBlocks = block > 0 ? std::vector<int>{block} : std::vector<int>{};
        s.bc1 = block == 0;
        s.jpegQualities.clear();
        s.webpQualities.clear();
        s.raw8 = false;
        for (ComparePoint& p : codecBaselines(truth, s))
            out.push_back(p);
        const std::array<int, 2> size =
            codedSizeForBytes(truth.width(), truth.height(), truth.size(), block, packBytes);
        if (size[0] == 0 || (size[0] == truth.width() && size[1] == truth.height()))
            continue; // none / the run above
        s.codedWidth = size[0];
        s.codedHeight = size[1];
        for (ComparePoint& p : codecBaselines(truth, s))
            out.push_back(p);
    }
    return out;
}

double finiteOr(double v, double fallback) {
    return std::isfinite(v) ? v : fallback;
}

void runEval(const EvalOptions& o) {
    LoadedPack p = loadPackFile(o.pack);
    ImageSet truth = imageSetFromInput(o.views);
    const PackModel& m = p.model;
    if (truth.size() != m.viewCount())
        throw Error(o.views, "has " + std::to_string(truth.size()) + " views, the pack " +
                                 std::to_string(m.viewCount()));
    if (truth.width() != m.imageWidth || truth.height() != m.imageHeight)
        throw Error(o.views, "images are " + std::to_string(truth.width()) + " x " +
                                 std::to_string(truth.height()) + ", the pack's " +
                                 std::to_string(m.imageWidth) + " x " + std::to_string(m.imageHeight));
    SeamSmoothing seams = seamSmoothingFrom(o.seams, o.seamKernel);

    // Reconstruction time: the reference CPU path, one frame after another on one thread.
    ImageRGBA image;
    auto t0 = std::chrono::steady_clock::now();
    for (int v = 0; v < m.viewCount(); ++v)
        reconstructView(m, v, image);
    double reconSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    auto t1 = std::chrono::steady_clock::now();
    for (int v = 0; v < m.viewCount(); ++v)
        smoothSeams(image, m.cellSize, seams);
    double smoothSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();

    // The figures: the pipeline's evaluation on all cores (seams as given).
    Progress progress("metrics", m.viewCount());
    EvaluateOptions eo;
    eo.seams = &seams;
    eo.progress = [&](int done, int) { progress.update(done); };
    const SetMetrics s = evaluatePack(m, truth, eo);
    progress.finish();

    if (!o.heatMap.empty()) {
        reconstructView(m, s.worstPsnrView, image);
        smoothSeams(image, m.cellSize, seams);
        writeImage(o.heatMap, errorHeatMap(truth.images[size_t(s.worstPsnrView)], image));
    }

    double msPerFrame = 1000.0 * reconSeconds / m.viewCount();
    double msSmooth = 1000.0 * smoothSeconds / m.viewCount();
    std::vector<SectionBytes> sections = bytesBySection(p.bytes);
    const RuntimeFigures runtime = runtimeFigures(p.bytes, o.pack, o.playerBench);
    std::vector<ComparePoint> codecs;
    if (o.codecs) codecs = textureCodecs(truth, p.bytes.size());
    if (o.json) {
        nlohmann::json j;
        j["pack"] = o.pack;
        j["views"] = m.viewCount();
        j["width"] = m.imageWidth;
        j["height"] = m.imageHeight;
        // JSON has no infinity: a lossless pack reports PSNR as null.
        auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
        j["psnr"] = num(s.psnrOverall); // the set PSNR (docs/metrics.md)
        j["psnr_mean"] = num(s.psnrMean);
        j["psnr_worst"] = num(s.psnrWorst);
        j["psnr_overall"] = num(s.psnrOverall);
        j["ssim_mean"] = s.ssimMean;
        j["ssim_worst"] = s.ssimWorst;
        j["ssim_uniform7_mean"] = s.ssimUniform7Mean;
        j["ssim_uniform7_worst"] = s.ssimUniform7Worst;
        j["worst_psnr_view"] = s.worstPsnrView;
        j["worst_ssim_view"] = s.worstSsimView;
        j["pack_bytes"] = p.bytes.size();
        j["ms_per_frame"] = msPerFrame;
        j["seam_ms_per_frame"] = msSmooth;
        j["seams"] = toString(seams.mode);
        auto& b = j["bytes_by_section"] = nlohmann::json::object();
        for (const auto& sec : sections)
            b[sec.id] = sec.bytes;
        j["runtime"] = runtimeFiguresJson(runtime);
        if (o.codecs) {
            auto& c = j["codecs"] = nlohmann::json::array();
            for (const ComparePoint& q : codecs)
                c.push_back({{"method", q.method},
                             {"params", q.params},
                             {"bytes", q.bytes},
                             {"psnr", finiteOr(q.psnrDb, 999)},
                             {"ssim", q.ssim}});
        }
        std::printf("%s\n", j.dump().c_str());
        return;
    }
    std::printf("\neval     %s against %s (%d views, %d x %d), seams %s\n", o.pack.c_str(), o.views.c_str(),
                m.viewCount(), m.imageWidth, m.imageHeight, toString(seams.mode));
    std::printf(
        "  PSNR   set %6.2f dB (10 log10 1 / mean MSE)   mean of views %6.2f dB   worst %6.2f dB (view %d)\n",
        finiteOr(s.psnrOverall, 999), finiteOr(s.psnrMean, 999), finiteOr(s.psnrWorst, 999), s.worstPsnrView);
    std::printf("  SSIM   mean %.4f      worst %.4f (view %d)      [Wang 2004, 11x11 Gaussian]\n", s.ssimMean,
                s.ssimWorst, s.worstSsimView);
    std::printf("  SSIM7  mean %.4f      worst %.4f              [scikit-image default, 7x7 uniform]\n",
                s.ssimUniform7Mean, s.ssimUniform7Worst);
    std::printf("  pack   %s:", formatBytes(double(p.bytes.size())).c_str());
    for (const auto& sec : sections)
        std::printf("  %s %s", sec.id.c_str(), formatBytes(double(sec.bytes)).c_str());
    std::printf("\n  time   %.3f ms per frame reconstruction (reference CPU path, 1 thread) = %.0f FPS",
                msPerFrame, 1000.0 / msPerFrame);
    if (seams.mode != SeamMode::Off) std::printf("; seams +%.3f ms", msSmooth);
    std::printf("\n");
    if (!o.heatMap.empty())
        std::printf("  heat   error map of view %d -> %s\n", s.worstPsnrView, o.heatMap.c_str());
    std::fputs(runtimeFiguresText(runtime).c_str(), stdout);
    for (const ComparePoint& q : codecs)
        std::printf("  codec  %-4s %-26s %10s  PSNR %6.2f dB  SSIM %.4f%s\n", q.method.c_str(),
                    q.params.c_str(), formatBytes(double(q.bytes)).c_str(), finiteOr(q.psnrDb, 999), q.ssim,
                    q.bytes <= p.bytes.size() ? "  (within the pack's bytes)" : "");
}

} // namespace

void addEvalCommand(CLI::App& app) {
    auto o = std::make_shared<EvalOptions>();
    CLI::App* cmd = app.add_subcommand("eval", "Reconstruct every view of a pack and measure PSNR / SSIM");
    cmd->add_option("pack", o->pack, "Pack file")->required();
    cmd->add_option("--views", o->views, "Ground truth: image-set folder or project file")
        ->required()
        ->check(CLI::ExistingPath);
    cmd->add_flag("--json", o->json, "Print one JSON object");
    cmd->add_option("--heat-map", o->heatMap, "Write the worst view's error heat map (PNG)");
    addSeamOption(*cmd, o->seams, o->seamKernel);
    cmd->add_flag("--player-bench", o->playerBench,
                  "Also measure the desktop player's frame time on this machine (eigenpack-player --bench)");
    cmd->add_flag("--codecs", o->codecs,
                  "Also code the views with ASTC 6x6 and BC1: at the views' size and at the pack's bytes "
                  "(each view downscaled to fit, upscaled back to be measured)");
    cmd->callback([o] { runEval(*o); });
}

} // namespace eigenpack::cli
