// eigenpack eval PACK --views DIR: reconstruct every view and compare it with the ground truth.
// --novel N --project FILE: also N held-out directions between the stored views, rendered by the
// ray caster, against the player's blend of the surrounding views (any view-set layout).
#include "CommandSupport.h"
#include "Commands.h"
#include "Progress.h"
#include "RuntimeFigures.h"
#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/io/CodecBaselines.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/renderer/RayCaster.h"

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
    int novel = 0;                // held-out directions (0: none)
    std::string project;          // renders them (default: --views when it is a project file)
    float novelMaxElevation = 90; // |elevation| of the held-out directions at most this
};

// Novel-view error: held-out directions, the pack's blend against exact renders.
struct NovelFigures {
    int directions = 0;
    double psnr = 0; // the player's blend of the surrounding views' scores (set PSNR)
    double ssimMean = 0;
    double psnrNearest = 0;    // the pack's nearest stored view
    double psnrTruthBlend = 0; // the same weights over the exact stored renders: the layout's own error
};

// N directions spread evenly over the band |elevation| <= maxElevation (a Fibonacci lattice,
// uniform in area): the same directions for every view set, none of them a grid's.
std::vector<std::array<float, 2>> heldOutDirections(int n, float maxElevationDeg) {
    std::vector<std::array<float, 2>> out;
    const double golden = 3.14159265358979 * (3.0 - std::sqrt(5.0));
    const double zMax = std::sin(double(maxElevationDeg) * 3.14159265358979 / 180.0);
    for (int i = 0; i < n; ++i) {
        const double z = zMax * (1.0 - (2.0 * i + 1.0) / n);
        const double az = std::fmod(golden * i * 180.0 / 3.14159265358979, 360.0);
        out.push_back({float(az), float(std::asin(z) * 180.0 / 3.14159265358979)});
    }
    return out;
}

NovelFigures novelViews(const EvalOptions& o, const std::vector<std::byte>& bytes, const PackModel& m,
                        const ImageSet& truth) {
    const std::string projectFile = !o.project.empty() ? o.project : o.views;
    if (fs::is_directory(projectFile))
        throw Error(fs::path(projectFile),
                    "--novel renders held-out directions: give the project (--project FILE)");
    const Project project = loadProject(projectFile);
    const Volume volume = loadProjectVolume(project);
    const ViewSetSettings vs = projectViewSet(project, volume).settings();
    if (project.imageWidth != m.imageWidth || project.imageHeight != m.imageHeight)
        throw Error(fs::path(projectFile), "renders " + std::to_string(project.imageWidth) + " x " +
                                               std::to_string(project.imageHeight) + ", the pack is " +
                                               std::to_string(m.imageWidth) + " x " +
                                               std::to_string(m.imageHeight));
    const RayCaster caster(volume, project.transferFunction, project.render);
    const PlayerPack player = PlayerPack::fromBytes(bytes, o.pack, StorageType::Float32);
    std::vector<float> scores(player.scoresPerView());
    std::vector<double> mseBlend, mseNearest, mseTruth;
    double ssimSum = 0;
    const auto directions = heldOutDirections(o.novel, o.novelMaxElevation);
    Progress progress("novel", int(directions.size()));
    ImageRGBA blended, nearest;
    for (const auto& [az, el] : directions) {
        const ImageRGBA exact = caster.render(
            orbitCamera(az, el, vs.boundingRadius, vs.projection, vs.fovYDeg), m.imageWidth, m.imageHeight);
        const SurroundingViews around = player.surrounding(az, el, BlendMode::Bilinear);
        player.blendScores(around, scores);
        reconstructFromScores(m, scores, blended);
        int best = 0;
        ImageRGBA truthBlend(m.imageWidth, m.imageHeight);
        for (int k = 0; k < around.count; ++k) {
            if (around.weight[size_t(k)] > around.weight[size_t(best)]) best = k;
            const ImageRGBA& t = truth.images[size_t(around.index[size_t(k)])];
            for (size_t i = 0; i < t.rgba.size(); ++i)
                truthBlend.rgba[i] += around.weight[size_t(k)] * t.rgba[i];
        }
        reconstructView(m, around.index[size_t(best)], nearest);
        mseBlend.push_back(mse(exact, blended));
        mseNearest.push_back(mse(exact, nearest));
        mseTruth.push_back(mse(exact, truthBlend));
        ssimSum += ssim(exact, blended);
        progress.update(int(mseBlend.size()));
    }
    progress.finish();
    NovelFigures f;
    f.directions = int(directions.size());
    f.psnr = setPsnr(mseBlend);
    f.psnrNearest = setPsnr(mseNearest);
    f.psnrTruthBlend = setPsnr(mseTruth);
    f.ssimMean = directions.empty() ? 0 : ssimSum / double(directions.size());
    return f;
}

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
    const AlphaMetrics alpha = measureAlpha(m, truth); // reconstructions without seam smoothing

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
    NovelFigures novel;
    if (o.novel > 0) novel = novelViews(o, p.bytes, m, truth);
    if (o.json) {
        nlohmann::json j;
        j["pack"] = o.pack;
        j["views"] = m.viewCount();
        j["view_layout"] = viewLayoutName(m.viewLayout);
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
        j["alpha"] = {{"psnr", num(alpha.psnr)},
                      {"max_error", alpha.maxError},
                      {"coverage_agreement", alpha.coverageAgreement},
                      {"silhouette_agreement", alpha.silhouetteAgreement},
                      {"psnr_over_white", num(alpha.psnrOverWhite)}};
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
        if (o.novel > 0)
            j["novel"] = {{"directions", novel.directions},
                          {"max_elevation_deg", o.novelMaxElevation},
                          {"psnr", num(novel.psnr)},
                          {"ssim_mean", novel.ssimMean},
                          {"psnr_nearest", num(novel.psnrNearest)},
                          {"psnr_truth_blend", num(novel.psnrTruthBlend)}};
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
    std::printf(
        "  alpha  PSNR %6.2f dB   max error %.4f   coverage (alpha >= 0.5) agrees at %.4f%% of pixels, "
        "%.3f%% of the silhouette's   RGB over white %6.2f dB\n",
        finiteOr(alpha.psnr, 999), alpha.maxError, 100.0 * alpha.coverageAgreement,
        100.0 * alpha.silhouetteAgreement, finiteOr(alpha.psnrOverWhite, 999));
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
    if (o.novel > 0)
        std::printf(
            "  novel  %d held-out directions (|elevation| <= %.0f deg): blend PSNR %6.2f dB  SSIM %.4f; "
            "nearest stored view %6.2f dB; the same blend of the exact renders %6.2f dB\n",
            novel.directions, double(o.novelMaxElevation), finiteOr(novel.psnr, 999), novel.ssimMean,
            finiteOr(novel.psnrNearest, 999), finiteOr(novel.psnrTruthBlend, 999));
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
    cmd->add_option("--novel", o->novel,
                    "Also N held-out directions between the stored views: exact renders (ray caster) against "
                    "the player's blend of the surrounding views")
        ->check(CLI::Range(0, 100000));
    cmd->add_option("--project", o->project,
                    "The project that renders the --novel directions (default: --views)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--novel-max-elevation", o->novelMaxElevation,
                    "Held-out directions within this |elevation| (degrees, default 90: the whole sphere)")
        ->check(CLI::Range(0.0f, 90.0f));
    cmd->callback([o] { runEval(*o); });
}

} // namespace eigenpack::cli
