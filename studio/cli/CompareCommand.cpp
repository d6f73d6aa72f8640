// eigenpack report INPUT -o DIR --compare: the pack's compression steps against ASTC, BC1, JPEG,
// WebP and video codecs (AV1, HEVC, VP9 through ffmpeg) on the same view set; seams; novel views.
// Writes compare.csv (method,params,bytes,psnr_db,ssim,player_bytes,access_frames), compare.md
// (tables, targets, notes) and compare_psnr.svg / compare_ssim.svg.
#include "CompareCommand.h"

#include "CommandSupport.h"
#include "Progress.h"
#include "RuntimeFigures.h"
#include "SvgPlot.h"
#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/Budget.h"
#include "eigenpack/core/Deblock.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/core/Smoothing.h"
#include "eigenpack/io/CodecBaselines.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/VideoBaselines.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/renderer/RayCaster.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

std::string fmt(const char* f, double v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void printPoint(const ComparePoint& p) {
    std::printf(
        "  %-12s %-38s %10s  %7.2f dB  SSIM %.4f  player %s%s\n", p.method.c_str(), p.params.c_str(),
        formatBytes(double(p.bytes)).c_str(), p.psnrDb, p.ssim, formatBytes(double(p.playerBytes)).c_str(),
        p.accessFrames > 1 ? (", access <= " + std::to_string(p.accessFrames) + " frames").c_str() : "");
    std::fflush(stdout);
}

bool isVideo(const std::string& method) {
    for (const char* v : {"av1", "hevc", "vp9"})
        if (method.rfind(v, 0) == 0) return true;
    return false;
}

ComparePoint measurePack(const ImageSet& set, const PackModel& model, std::string method, std::string params,
                         const SeamSmoothing* seams = nullptr, const DeblockSettings* deblock = nullptr) {
    ComparePoint p;
    p.method = std::move(method);
    p.params = std::move(params);
    const std::vector<std::byte> bytes = serializePack(model);
    p.bytes = bytes.size();
    // What the GL / WebGL player holds for it: GPU textures + CPU-side coded scores and tables.
    try {
        const RuntimeEstimate e = runtimeFigures(bytes, "pack", false).estimate;
        p.playerBytes = uint64_t(e.gpuBytes + e.cpuBytes);
    } catch (const Error& e) {
        std::printf("  (no player estimate for %s %s: %s)\n", p.method.c_str(), p.params.c_str(), e.what());
    }
    EvaluateOptions eo;
    eo.seams = seams;
    eo.deblock = deblock;
    eo.ssims = SsimSet::Gaussian11; // the comparison reports Wang's SSIM only
    const SetMetrics m = evaluatePack(model, set, eo);
    p.psnrDb = m.psnrOverall;
    p.ssim = m.ssimMean;
    printPoint(p);
    return p;
}

// The best (highest PSNR) point of `method` with bytes <= limit, or nullptr.
const ComparePoint* bestWithin(const std::vector<ComparePoint>& points, const std::string& method,
                               uint64_t limit) {
    const ComparePoint* best = nullptr;
    for (const auto& p : points)
        if (p.method == method && p.bytes <= limit && (!best || p.psnrDb > best->psnrDb)) best = &p;
    return best;
}

// Bytes `method` needs for `psnr`, interpolated in log(bytes) between its points sorted by bytes
// (its upper envelope); negative when it never reaches it.
double bytesForPsnr(const std::vector<ComparePoint>& points, const std::string& method, double psnr) {
    std::vector<const ComparePoint*> curve;
    for (const auto& p : points)
        if (p.method == method) curve.push_back(&p);
    std::sort(curve.begin(), curve.end(), [](auto* a, auto* b) { return a->bytes < b->bytes; });
    for (size_t i = 0; i < curve.size(); ++i) {
        if (curve[i]->psnrDb < psnr) continue;
        if (i == 0) return double(curve[0]->bytes);
        const auto *a = curve[i - 1], *b = curve[i];
        if (a->psnrDb >= psnr) return double(a->bytes);
        const double t = (psnr - a->psnrDb) / (b->psnrDb - a->psnrDb);
        return std::exp(std::log(double(a->bytes)) +
                        t * (std::log(double(b->bytes)) - std::log(double(a->bytes))));
    }
    return -1;
}

// A zoomed crop (nearest neighbour, `zoom` x) of an image, as 8-bit RGB rows.
std::vector<uint8_t> zoomCrop(const ImageRGBA& img, int x0, int y0, int size, int zoom) {
    std::vector<uint8_t> rgb(size_t(size * zoom) * size_t(size * zoom) * 3);
    for (int y = 0; y < size * zoom; ++y)
        for (int x = 0; x < size * zoom; ++x) {
            const float* p =
                img.pixel(std::min(img.width - 1, x0 + x / zoom), std::min(img.height - 1, y0 + y / zoom));
            for (int c = 0; c < 3; ++c) {
                // sRGB-ish display encoding of the linear value
                const float v = std::clamp(p[c], 0.0f, 1.0f);
                const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
                rgb[(size_t(y) * size_t(size * zoom) + size_t(x)) * 3 + size_t(c)] =
                    uint8_t(std::lround(s * 255.0f));
            }
        }
    return rgb;
}

// One `report --compare` run: the view set, the points and notes the studies add, and what later
// studies take from earlier ones (the rate-distortion source and its planner, the focus pack).
struct CompareRun {
    const CompareOptions& o;
    std::chrono::steady_clock::time_point tStart = std::chrono::steady_clock::now();
    std::string name;
    BakeSettings base;
    ImageSet set;
    const char* joint = "joint RGBA";
    fs::path out;
    std::vector<ComparePoint> points;
    std::string notes;
    PackModel rdFull;                    // the rate-distortion source bake
    PackModel rdRgb;                     // separate alpha: the RGB-only bake rdFull was merged from
    BakeSettings rdBake;                 // its settings (the re-bakes of capped cells use them)
    PackModel grownFloat, grownQ;        // rdFull grown for the largest budget (float, quantised)
    std::unique_ptr<RdPlanner> qPlanner; // quantised-score planner over rdFull (references it)
    RdResult focus;                      // one representative v2 pack
    std::string focusName, rdTable, seamTable, codingNote, novelTable;

    explicit CompareRun(const CompareOptions& options) : o(options) {
        set = imageSetFromInput(o.input, &base, nullptr, &name);
        // --compare-alpha decides (separate is this study's own bake below), not the project's bake.alpha.
        setAlphaMode(base, o.alpha == "drop" ? AlphaMode::Drop : AlphaMode::Keep);
        joint = base.dropAlpha          ? "joint RGB"
                : o.alpha == "separate" ? "RGB + alpha fit (separate)"
                                        : "joint RGBA";
        out = o.out;
        fs::create_directories(out);
        std::printf("compare  %s: %d views of %d x %d\n", name.c_str(), set.size(), set.width(),
                    set.height());
    }
    void codecStudy();
    void videoStudy();
    void thesisStudy();
    void rateDistortionStudy();
    void chooseFocus();
    void seamStudy();
    void scoreCodingStudy();
    void novelViewStudy();
    void writeOutputs();
};

// (c)-(e) the codecs on the same views.
void CompareRun::codecStudy() {
    // (c)-(e) codecs.
    if (o.codecs) {
        auto t0 = std::chrono::steady_clock::now();
        std::vector<ComparePoint> c = codecBaselines(set, {}, [](const std::string& label) {
            std::printf("  codec %s ...\n", label.c_str());
            std::fflush(stdout);
        });
        for (const auto& p : c)
            printPoint(p);
        points.insert(points.end(), c.begin(), c.end());
        notes +=
            "Codec input: 8-bit linear RGB, code 255 = " + fmt("%.3f", c.empty() ? 1.0 : c.front().peak) +
            " (the set's largest RGB value, at least 1); codecs took " + fmt("%.0f", seconds(t0)) + " s.\n";
    }
}

// Video codecs through ffmpeg: each elevation ring one sequence, all-intra and with GOPs.
void CompareRun::videoStudy() {
    if (!o.video) return;
    VideoBaselineSettings vs;
    vs.codecs.clear();
    for (const std::string& n : o.videoCodecs)
        vs.codecs.push_back(videoCodecFromName(n));
    vs.gops = o.videoGops;
    vs.av1Crf = o.av1Crf;
    vs.av1AomCrf = o.av1AomCrf;
    vs.hevcCrf = o.hevcCrf;
    vs.vp9Crf = o.vp9Crf;
    vs.svtPreset = o.svtPreset;
    vs.aomCpuUsed = o.aomCpuUsed;
    vs.x265Preset = o.x265Preset;
    vs.vp9CpuUsed = o.vp9CpuUsed;
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::vector<int>> seqs = videoSequences(set);
    std::string skipped;
    std::vector<ComparePoint> v = videoBaselines(set, vs, [&](const std::string& label) {
        const bool missing = label.find("skipped") != std::string::npos;
        std::printf(missing ? "  video %s\n" : "  video %s ...\n", label.c_str());
        std::fflush(stdout);
        if (missing) skipped += " " + label + ".";
    });
    for (const auto& p : v)
        printPoint(p);
    points.insert(points.end(), v.begin(), v.end());
    std::string gops;
    for (int g : o.videoGops)
        if (g > 1) {
            const RandomAccess ra = videoRandomAccess(seqs, g);
            gops +=
                " GOP " + std::to_string(g) + ": a key frame every " + std::to_string(g) +
                " views, no B-frames (SVT-AV1: its hierarchical mini-GOP inside each closed GOP), worst " +
                std::to_string(ra.worst) + " frames decoded to show one view, mean " + fmt("%.1f", ra.mean) +
                " for IPPP;";
        }
    notes +=
        "Video: " + std::to_string(seqs.size()) + (set.viewSet.isGrid() ? " elevation rings" : " sequences") +
        " of " + std::to_string(seqs.empty() ? 0 : seqs.front().size()) +
        " views each coded as one sequence through ffmpeg (the codecs' 8-bit input as rgb24); all-intra: "
        "1 frame decoded per view;" +
        gops + " bytes = elementary bitstreams; took " + fmt("%.0f", seconds(t0)) + " s." + skipped + "\n";
}

// (a), (b1) the thesis' settings and joint fp16 at the same fixed k.
void CompareRun::thesisStudy() {
    notes +=
        base.dropAlpha
            ? "Packs: RGB only (alpha dropped, `--compare-alpha drop`), the information the codecs store; "
              "thesis packs: one PCA per colour channel R, G, B.\n"
        : o.alpha == "separate"
            ? "Packs: RGBA with alpha modelled apart (`--compare-alpha separate`, AlphaSplit.h, weight 0: "
              "the "
              "RGB-only components, alpha fitted on their scores) in the rate-distortion packs; the thesis "
              "and "
              "joint-fp16 packs store RGBA jointly. The codecs store no alpha.\n"
            : "Packs: RGBA (`--compare-alpha keep`): they also store alpha, which the codecs do not.\n";

    // (a) the thesis' settings: one PCA per colour channel, the same k in every cell, fp32.
    const int thesisMax = *std::max_element(o.thesisK.begin(), o.thesisK.end());
    const std::string tc = std::to_string(o.thesisCell) + "px ";
    {
        BakeSettings b = base;
        b.cellSize = o.thesisCell;
        b.channelMode = ChannelMode::PerChannel;
        b.storage = StorageType::Float32;
        b.budget.mode = BudgetMode::FixedK;
        b.budget.fixedK = thesisMax;
        b.budget.maxK = thesisMax;
        std::printf("bake     thesis settings (%d px, per channel%s, k up to %d, fp32)\n", o.thesisCell,
                    base.dropAlpha ? " RGB" : "", thesisMax);
        std::fflush(stdout);
        PackModel full = bakePack(set, b);
        for (int k : o.thesisK) {
            BudgetSettings bs = b.budget;
            bs.fixedK = k;
            points.push_back(measurePack(set, rebudget(full, bs), "thesis",
                                         tc + "per-channel k=" + std::to_string(k) + " fp32"));
        }
        // (b1) joint RGBA + fp16 at the same fixed k.
        b.channelMode = ChannelMode::JointRgba;
        b.storage = StorageType::Float16;
        std::printf("bake     %s, fp16 (%d px, k up to %d)\n", joint, o.thesisCell, thesisMax);
        std::fflush(stdout);
        full = bakePack(set, b);
        for (int k : o.thesisK) {
            BudgetSettings bs = b.budget;
            bs.fixedK = k;
            points.push_back(measurePack(set, rebudget(full, bs), "joint-fp16",
                                         tc + "joint k=" + std::to_string(k) + " fp16"));
        }
    }
}

// (b2, b3) the global rate-distortion budget, float then quantised scores.
void CompareRun::rateDistortionStudy() {
    // (b2, b3) the global rate-distortion budget on a generous bake, float then quantised scores.
    BakeSettings rb = base;
    rb.cellSize = o.cell;
    rb.channelMode = ChannelMode::JointRgba;
    rb.storage = StorageType::Float16;
    rb.budget.mode = BudgetMode::FixedK;
    rb.budget.fixedK = o.maxK;
    rb.budget.maxK = o.maxK;
    std::printf("bake     rate-distortion source (%d px, %s, k up to %d, fp16)\n", o.cell, joint, o.maxK);
    std::fflush(stdout);
    auto tBake = std::chrono::steady_clock::now();
    rdBake = rb;
    // Separate alpha: the RGB-only components with alpha fitted on their scores; capped cells grow
    // RGB-only with alpha fitted again (alphaSeparateRegrow).
    const bool separateAlpha = o.alpha == "separate";
    if (separateAlpha) {
        rdFull = bakePackAlphaSeparateToGrow(set, rb, rdRgb);
    } else {
        BakeRequest source;
        source.bake = rb;
        rdFull = bakeProject(set, source).pack;
    }
    const PackModel& full = rdFull;
    const KStats ks = kStatistics(full);
    notes += "Rate-distortion source: " + std::to_string(ks.blocks) + " blocks of " + std::to_string(o.cell) +
             " px: " + std::to_string(ks.empty) + " Empty (cost: their block record), " +
             std::to_string(ks.constant) + " Constant (record + mean), " + std::to_string(ks.pca) +
             " Pca; baked in " + fmt("%.0f", seconds(tBake)) + " s.\n";

    std::set<uint64_t> budgets;
    for (const auto& p : points)
        if (p.method != "thesis" && p.method != "joint-fp16") budgets.insert(p.bytes);
    for (double mb : o.extraBudgetsMb)
        budgets.insert(uint64_t(mb * 1e6));

    rdTable = "| scores | budget | step | predicted PSNR | measured PSNR | bytes | mean k "
              "|\n|---|---|---|---|---|---|---|\n";
    // Budgets whose plan keeps every baked component of a cell where the next would still pay are
    // planned over rdFull grown for the largest budget (rdPlanGrowing): its re-baked cells hold the
    // components any smaller budget's capped cells want. Other budgets: rdFull's plan as is.
    const uint64_t topBudget = budgets.empty() ? 0 : *budgets.rbegin();
    int grownBudgets = 0;
    std::string growthNote;
    auto grow = [&](PackModel& grown, const std::vector<float>& steps, const char* label) {
        std::unique_ptr<RdPlanner> planner;
        if (!o.growth || topBudget == 0) return planner;
        grown = full;
        RdOptions top;
        top.bytes = double(topBudget);
        RdGrowth g;
        g.maxK = o.growMaxK;
        const auto t0 = std::chrono::steady_clock::now();
        RdGrownPlan r;
        try {
            if (separateAlpha) { // regrows a copy of its RGB-only bake; alpha weight 0, as planned
                PackModel rgb = rdRgb;
                r = rdPlanGrowing(alphaSeparateRegrow(set, rdBake, rgb), grown, steps, 0, true,
                                  rdTransformBasisDefault(), top, g);
            } else {
                r = rdPlanGrowing(set, rdBake, grown, steps, 0, true, rdTransformBasisDefault(), top, g);
            }
        } catch (const Error&) {
            return planner;
        }
        const KStats gs = kStatistics(grown);
        growthNote += std::string(label) + " scores: " + std::to_string(r.stats.rounds) + " re-bakes of " +
                      std::to_string(r.stats.blocksGrown) + " cells (+" +
                      std::to_string(r.stats.componentsAdded) + " components, k up to " +
                      std::to_string(gs.maxK) + ", " + std::to_string(r.stats.cappedLeft) +
                      " still capped) for " + formatBytes(double(topBudget)) + " in " +
                      fmt("%.0f", seconds(t0)) + " s; ";
        if (r.stats.rounds > 0) planner = std::move(r.planner);
        return planner;
    };
    auto runBudgets = [&](const RdPlanner& planner, const RdPlanner* grown, const std::string& method,
                          const char* label) {
        for (uint64_t budget : budgets) {
            RdOptions options;
            options.bytes = double(budget);
            RdResult r;
            try {
                RdPlan plan = planner.plan(options);
                if (grown && !rdCappedBlocks(planner, plan, o.growMaxK > 0 ? o.growMaxK : INT_MAX).empty()) {
                    r = grown->pack(options);
                    ++grownBudgets;
                } else {
                    r = planner.code(plan, options);
                }
            } catch (const Error&) {
                continue; // below the k = 0 pack
            }
            const std::string params = std::string(label) + " <= " + formatBytes(double(budget)) +
                                       (r.scoreStep > 0 ? " step " + fmt("%.4g", r.scoreStep) : "") +
                                       (r.quantizedBasis ? " coded basis" : "");
            ComparePoint p = measurePack(set, r.pack, method, params);
            rdTable += "| " + std::string(label) + " | " + formatBytes(double(budget)) + " | " +
                       (r.scoreStep > 0 ? fmt("%.4g", r.scoreStep) : "float32") +
                       (r.quantizedBasis ? ", coded basis" : "") + " | " + fmt("%.2f", r.predicted.psnr) +
                       " | " + fmt("%.2f", p.psnrDb) + " | " + formatBytes(double(p.bytes)) + " | " +
                       fmt("%.2f", meanK(r.pack)) + " |\n";
            points.push_back(p);
        }
    };
    {
        std::printf("rd       float32 scores\n");
        const RdPlanner planner(full, {0.0f});
        const std::unique_ptr<RdPlanner> grown = grow(grownFloat, {0.0f}, "float");
        runBudgets(planner, grown.get(), "rd-float", "float");
    }
    std::printf("rd       quantised, rANS-coded scores, coded basis and means (pack v3)\n");
    qPlanner = std::make_unique<RdPlanner>(full);
    {
        const std::unique_ptr<RdPlanner> grown = grow(grownQ, {}, "v2");
        runBudgets(*qPlanner, grown.get(), "rd-v2", "v2");
    }
    grownFloat = PackModel{};
    rdRgb = PackModel{};
    grownQ = PackModel{};
    if (o.growth)
        notes += "Components beyond k_max " + std::to_string(o.maxK) + ": " + growthNote +
                 std::to_string(grownBudgets) +
                 " budgets planned over the grown bake (the others' plans keep no cell whole where more "
                 "would pay).\n";
    else
        notes += "Components capped at k_max " + std::to_string(o.maxK) + " (`--compare-no-growth`).\n";
}

// The pack the seam, score-coding and novel-view studies look at.
void CompareRun::chooseFocus() {
    // One representative v2 pack (at the ASTC 8x8 size when there is one, else 4 MB) for seams,
    // zstd and novel views.
    uint64_t focusBudget = 4000000;
    for (const auto& p : points)
        if (p.method == "astc" && p.params.rfind("8x8", 0) == 0) focusBudget = p.bytes;
    RdOptions fo;
    fo.bytes = double(focusBudget);
    focus = qPlanner->pack(fo);
    focusName = "v2 <= " + formatBytes(double(focusBudget));
}

// Seam smoothing and deblocking on the focus pack and a low-rate one.
void CompareRun::seamStudy() {
    // Seams: on the focus pack and on a low-rate one (2 MB), where cell borders show.
    seamTable = "| pack | seams | PSNR (dB) | SSIM |\n|---|---|---|---|\n";
    RdOptions lo;
    lo.bytes = 2e6;
    const RdResult low = qPlanner->pack(lo);
    for (const RdResult* which : std::array<const RdResult*, 2>{&low, &focus}) {
        const std::string packName = which == &low ? "v2 <= 2.00 MB" : focusName;
        const PackModel& seamPack = which->pack;
        std::printf("seams    on %s\n", packName.c_str());
        SeamSmoothing band;
        band.mode = SeamMode::Band;
        band.kernel = 3;
        band.band = 2;
        SeamSmoothing whole = band;
        whole.mode = SeamMode::Whole;
        DeblockSettings deblock;
        const ComparePoint off = measurePack(set, seamPack, "seams", "off");
        const ComparePoint b = measurePack(set, seamPack, "seams", "median band 3x3 +-2px", &band);
        const ComparePoint wh = measurePack(set, seamPack, "seams", "median whole 3x3", &whole);
        const ComparePoint db = measurePack(set, seamPack, "seams", "deblock", nullptr, &deblock);
        for (const auto* p : {&off, &b, &wh, &db})
            seamTable += "| " + packName + " | " + p->params + " | " + fmt("%.3f", p->psnrDb) + " | " +
                         fmt("%.5f", p->ssim) + " |\n";
        // Zoomed picture: the centre 48 x 48 of view 0 at 6x, four variants side by side + truth.
        const int crop = std::min({48, set.width(), set.height()}), zoom = 6;
        const int x0 = (set.width() - crop) / 2, y0 = (set.height() - crop) / 2;
        const int tile = crop * zoom;
        std::vector<uint8_t> strip(size_t(tile) * size_t(tile) * 5 * 3);
        std::vector<ImageRGBA> variants(5);
        const int view = set.size() / 2;
        variants[0] = set.images[size_t(view)];
        reconstructView(seamPack, view, variants[1]);
        variants[2] = variants[1];
        smoothSeams(variants[2], seamPack.cellSize, band);
        variants[3] = variants[1];
        deblockCells(variants[3], seamPack.cellSize, deblock);
        variants[4] = variants[1];
        smoothSeams(variants[4], seamPack.cellSize, whole);
        for (int i = 0; i < 5; ++i) {
            const std::vector<uint8_t> z = zoomCrop(variants[size_t(i)], x0, y0, crop, zoom);
            for (int y = 0; y < tile; ++y)
                std::copy_n(z.data() + size_t(y) * size_t(tile) * 3, size_t(tile) * 3,
                            strip.data() + (size_t(y) * size_t(tile) * 5 + size_t(i) * size_t(tile)) * 3);
        }
        const std::string png = which == &low ? "seams_zoom_low.png" : "seams_zoom.png";
        writePngRgb8(out / png, tile * 5, tile, strip);
        seamTable += "\n`" + png + "` (" + packName + "): view " + std::to_string(view) + ", centre " +
                     std::to_string(crop) + " px at " + std::to_string(zoom) +
                     "x; left to right: truth, off, median band, deblock, median whole.\n\n";
    }
}

// Our rANS score coding against zstd on the same quantised scores.
void CompareRun::scoreCodingStudy() {
    // zstd against our rANS on the same quantised scores.
    {
        const std::vector<std::byte> bytes = serializePack(focus.pack);
        const PackLayout layout = readPackLayout(bytes);
        const PackSectionEntry& q = *layout.find(kSectionQuantizedScore);
        std::vector<std::byte> ints(focus.pack.scores.size() * 4);
        for (size_t i = 0; i < focus.pack.scores.size(); ++i)
            storeLe32(ints.data() + 4 * i, uint32_t(int32_t(std::llround(double(focus.pack.scores[i]) /
                                                                         double(focus.pack.scoreStep)))));
        std::vector<std::byte> ints16(focus.pack.scores.size() * 2);
        bool fits16 = true;
        for (size_t i = 0; i < focus.pack.scores.size(); ++i) {
            const int64_t v = std::llround(double(focus.pack.scores[i]) / double(focus.pack.scoreStep));
            fits16 = fits16 && v >= -32768 && v <= 32767;
            storeLe16(ints16.data() + 2 * i, uint16_t(int16_t(v)));
        }
        const uint64_t z19 = zstdCompressedSize(fits16 ? ints16 : ints, 19);
        // Per-view zstd (what random access per frame needs).
        uint64_t perView = 0;
        const size_t width = fits16 ? 2 : 4;
        const auto& src = fits16 ? ints16 : ints;
        for (int v = 0; v < focus.pack.viewCount(); ++v)
            perView += zstdCompressedSize(
                std::span<const std::byte>(src).subspan(size_t(v) * focus.pack.scoresPerView * width,
                                                        focus.pack.scoresPerView * width),
                19);
        // Decode cost of one view's scores.
        const CodedScores coded =
            parseCodedScores(std::span<const std::byte>(bytes).subspan(size_t(q.offset), size_t(q.size)),
                             uint32_t(focus.pack.viewCount()), focus.pack.scoresPerView, "pack");
        const ScoreDecoder decoder(coded);
        std::vector<float> scores(focus.pack.scoresPerView);
        auto t0 = std::chrono::steady_clock::now();
        for (int v = 0; v < focus.pack.viewCount(); ++v)
            decoder.decodeView(uint32_t(v), scores);
        const double usPerView = seconds(t0) * 1e6 / focus.pack.viewCount();
        codingNote =
            "Scores of " + focusName + " (" + std::to_string(focus.pack.scoresPerView) + " per view, step " +
            fmt("%.4g", focus.pack.scoreStep) + "): rANS section QSCR " + formatBytes(double(q.size)) +
            " (per-view streams, models and offsets included); zstd -19 of the int" + (fits16 ? "16" : "32") +
            " values: " + formatBytes(double(z19)) + " as one stream, " + formatBytes(double(perView)) +
            " view by view; float32 would be " + formatBytes(4.0 * double(focus.pack.scores.size())) +
            ". Decoding one view's scores: " + fmt("%.0f", usPerView) + " us (one thread, this machine).\n";
        std::printf("%s", codingNote.c_str());
    }
}

// Directions between stored views: blended scores against nearest views and exact renders.
void CompareRun::novelViewStudy() {
    // Novel views: directions half-way between stored ones.
    const fs::path projectPath = !o.project.empty()             ? fs::path(o.project)
                                 : fs::is_regular_file(o.input) ? fs::path(o.input)
                                                                : fs::path();
    if (o.novelViews > 0 && !projectPath.empty() && set.viewSet.isGrid()) {
        std::printf("novel    %d directions between stored views\n", o.novelViews);
        const Project project = loadProject(projectPath);
        const Volume volume = loadProjectVolume(project);
        const ViewSet vs = projectViewSet(project, volume);
        RayCaster caster(volume, project.transferFunction, project.render);
        const auto& s = vs.settings();
        const std::vector<float> els = vs.elevationsDeg();
        double mseInterp = 0, mseNearestTruth = 0, mseNearestPack = 0, mseBlendTruth = 0;
        double ssimInterp = 0, ssimNearestTruth = 0, ssimNearestPack = 0, ssimBlendTruth = 0;
        for (int i = 0; i < o.novelViews; ++i) {
            const float az =
                (float(i * s.azimuthCount / o.novelViews) + 0.5f) * 360.0f / float(s.azimuthCount);
            const size_t row = size_t(i) % std::max<size_t>(1, els.size() - 1);
            const float el = els.size() > 1 ? 0.5f * (els[row] + els[row + 1]) : els[0];
            const ImageRGBA truth =
                caster.render(orbitCamera(az, el, s.boundingRadius, s.projection, s.fovYDeg),
                              project.imageWidth, project.imageHeight);
            const SurroundingViews around = vs.surrounding(az, el);
            ImageRGBA interp;
            reconstructFromScores(focus.pack, interpolateScores(focus.pack, around), interp);
            int nearest = around.index[0];
            float wBest = around.weight[0];
            ImageRGBA blend(truth.width, truth.height);
            for (int j = 0; j < around.count; ++j) {
                if (around.weight[size_t(j)] > wBest) {
                    wBest = around.weight[size_t(j)];
                    nearest = around.index[size_t(j)];
                }
                const ImageRGBA& img = set.images[size_t(around.index[size_t(j)])];
                for (size_t k = 0; k < blend.rgba.size(); ++k)
                    blend.rgba[k] += around.weight[size_t(j)] * img.rgba[k];
            }
            ImageRGBA nearestPack;
            reconstructView(focus.pack, nearest, nearestPack);
            const ImageRGBA& nearestTruth = set.images[size_t(nearest)];
            mseInterp += mse(truth, interp);
            mseNearestTruth += mse(truth, nearestTruth);
            mseNearestPack += mse(truth, nearestPack);
            mseBlendTruth += mse(truth, blend);
            ssimInterp += ssim(truth, interp);
            ssimNearestTruth += ssim(truth, nearestTruth);
            ssimNearestPack += ssim(truth, nearestPack);
            ssimBlendTruth += ssim(truth, blend);
        }
        const double n = o.novelViews;
        auto row = [&](const char* what, double m, double q) {
            return std::string("| ") + what + " | " + fmt("%.2f", 10 * std::log10(n / m)) + " | " +
                   fmt("%.4f", q / n) + " |\n";
        };
        novelTable =
            "| reconstruction of a direction between stored views | PSNR (dB) | SSIM |\n|---|---|---|\n" +
            row("pack: bilinear blend of the 4 surrounding views' scores", mseInterp, ssimInterp) +
            row("pack: nearest stored view", mseNearestPack, ssimNearestPack) +
            row("exact render of the nearest stored view", mseNearestTruth, ssimNearestTruth) +
            row("bilinear blend of the 4 surrounding exact renders", mseBlendTruth, ssimBlendTruth);
        std::printf("%s", novelTable.c_str());
    } else if (o.novelViews > 0 && !projectPath.empty() && set.viewSet.fromSettings() &&
               set.viewSet.layout() != ViewLayout::AzimuthElevation) {
        // The study's directions lie between azimuth x elevation rings; eval measures any layout.
        novelTable = "Not measured here for a " + std::string(viewLayoutName(set.viewSet.layout())) +
                     " view set: `eigenpack eval PACK --novel N --project PROJECT` measures held-out "
                     "directions for any layout.\n";
        std::printf("novel    skipped: %s", novelTable.c_str());
    }
}

// compare.csv, compare.md and the plots.
void CompareRun::writeOutputs() {
    // Outputs.
    writeFileAtomic(out / "compare.csv", compareCsv(points));
    std::string table =
        "| method | params | bytes | PSNR (dB) | SSIM | player bytes | frames decoded per view "
        "|\n|---|---|---|---|---|---|---|\n";
    for (const auto& p : points)
        table += "| " + p.method + " | " + p.params + " | " + formatBytes(double(p.bytes)) + " | " +
                 fmt("%.2f", p.psnrDb) + " | " + fmt("%.4f", p.ssim) + " | " +
                 (p.playerBytes ? formatBytes(double(p.playerBytes)) : std::string("-")) + " | " +
                 (p.accessFrames > 1 ? "<= " + std::to_string(p.accessFrames) : std::string("1")) + " |\n";
    // Targets.
    std::string targets = "| codec point | its bytes | its PSNR | best v2 pack of no more bytes | difference "
                          "|\n|---|---|---|---|---|\n";
    for (const auto& p : points) {
        if (p.method != "astc" && p.method != "bc1" && p.method != "webp" && p.method != "jpg" &&
            !isVideo(p.method))
            continue;
        const ComparePoint* best = bestWithin(points, "rd-v2", p.bytes);
        targets +=
            "| " + p.method + " " + p.params + " | " + formatBytes(double(p.bytes)) + " | " +
            fmt("%.2f", p.psnrDb) + " | " +
            (best ? fmt("%.2f", best->psnrDb) + " dB in " + formatBytes(double(best->bytes)) : "none") +
            " | " + (best ? fmt("%+.2f dB", best->psnrDb - p.psnrDb) : "-") + " |\n";
    }
    targets +=
        "\n| thesis point | its bytes | its PSNR | v2 bytes at that PSNR | ratio |\n|---|---|---|---|---|\n";
    for (const auto& p : points) {
        if (p.method != "thesis") continue;
        const double b = bytesForPsnr(points, "rd-v2", p.psnrDb);
        targets += "| " + p.params + " | " + formatBytes(double(p.bytes)) + " | " + fmt("%.2f", p.psnrDb) +
                   " | " + (b > 0 ? formatBytes(b) : "not reached") + " | " +
                   (b > 0 ? fmt("1/%.1f", double(p.bytes) / b) : "-") + " |\n";
    }
    const std::string md =
        "# Compression comparison: " + name + "\n\n" + std::to_string(set.size()) + " views of " +
        std::to_string(set.width()) + " x " + std::to_string(set.height()) +
        ". PSNR on RGB over all views (10 log10 of 1 / mean MSE), SSIM = mean Gaussian-11 SSIM on "
        "luminance. Pack bytes are whole pack files; codec bytes are their payloads.\n\n" +
        notes + "\n## All points\n\n" + table + "\n## Targets\n\n" + targets +
        (o.packs
             ? "\n## Rate-distortion budgets (predicted vs measured)\n\n" + rdTable +
                   "\n## Score coding\n\n" + codingNote + "\n## Seams (on " + focusName + ")\n\n" + seamTable
             : std::string()) +
        (novelTable.empty() ? "" : "\n## Novel views (" + focusName + ")\n\n" + novelTable) +
        "\nTotal time " + fmt("%.0f", seconds(tStart)) + " s.\n";
    writeFileAtomic(out / "compare.md", md);

    std::map<std::string, PlotSeries> byMethod;
    for (const auto& p : points) {
        if (p.method == "seams") continue;
        PlotSeries& s = byMethod[p.method];
        s.label = p.method;
        s.x.push_back(double(p.bytes));
        s.y.push_back(p.psnrDb);
    }
    std::vector<PlotSeries> series, ssimSeries;
    for (auto& entry : byMethod) {
        PlotSeries& s = entry.second; // not a structured binding: clang 14 cannot capture one
        std::vector<size_t> order(s.x.size());
        for (size_t i = 0; i < order.size(); ++i)
            order[i] = i;
        std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return s.x[a] < s.x[b]; });
        PlotSeries sorted{s.label, {}, {}, {}};
        for (size_t i : order) {
            sorted.x.push_back(s.x[i]);
            sorted.y.push_back(s.y[i]);
        }
        series.push_back(sorted);
    }
    for (const auto& s : series) {
        PlotSeries q{s.label, s.x, {}, {}};
        for (double x : s.x)
            for (const auto& p : points)
                if (p.method == s.label && double(p.bytes) == x) {
                    q.y.push_back(p.ssim);
                    break;
                }
        ssimSeries.push_back(q);
    }
    const std::string where =
        name + ", " + std::to_string(set.size()) + " views of " + std::to_string(set.width()) + "²";
    writeSvgPlot(out / "compare_psnr.svg",
                 {"PSNR (RGB) against total bytes (" + where + ")", "bytes (all views)", "PSNR (dB)", true},
                 series);
    writeSvgPlot(out / "compare_ssim.svg",
                 {"SSIM against total bytes (" + where + ")", "bytes (all views)", "mean SSIM", true},
                 ssimSeries);
    std::printf("\n%s\n%s\nwrote    %s/{compare.csv, compare.md, compare_psnr.svg, compare_ssim.svg%s}\n",
                table.c_str(), targets.c_str(), out.string().c_str(), o.packs ? ", seams_zoom.png" : "");
}

} // namespace

void addCompareOptions(CLI::App& cmd, CompareOptions& o) {
    cmd.add_option("--compare-cell", o.cell, "Cell size of the rate-distortion packs in --compare")
        ->capture_default_str();
    cmd.add_option("--compare-max-k", o.maxK,
                   "Components baked per cell before the budget chooses (--compare)")
        ->capture_default_str();
    cmd.add_flag(
        "!--compare-no-growth", o.growth,
        "Cap the rate-distortion packs at --compare-max-k components per cell (default: a budget "
        "whose plan keeps every component of a cell where the next still pays re-bakes that cell with more)");
    cmd.add_option("--compare-grow-max-k", o.growMaxK,
                   "Components per cell at most when a budget's plan grows the bake (0: the cell's rank)")
        ->capture_default_str();
    cmd.add_option("--thesis-cell", o.thesisCell, "Cell size of the thesis-settings packs (--compare)")
        ->capture_default_str();
    cmd.add_option("--thesis-k", o.thesisK, "Fixed k of the thesis-settings packs (--compare)")
        ->capture_default_str();
    cmd.add_option("--budgets-mb", o.extraBudgetsMb,
                   "Pack byte budgets (MB) besides the codec points' sizes (--compare)")
        ->capture_default_str();
    cmd.add_option("--novel-views", o.novelViews, "Directions between stored views to measure (0: none)")
        ->capture_default_str();
    cmd.add_option("--project", o.project, "Project that rendered an image-folder input (for novel views)");
    cmd.add_flag("!--no-codecs", o.codecs, "Skip the ASTC / BC1 / JPEG / WebP baselines");
    cmd.add_flag(
        "!--no-packs", o.packs,
        "Only the baselines: no bake, no pack points, seams, score coding or novel views (--compare)");
    cmd.add_flag("!--no-video", o.video, "Skip the video baselines (ffmpeg: AV1, HEVC, VP9)");
    cmd.add_option("--video", o.videoCodecs,
                   "Video codecs: av1 (SVT-AV1, 4:2:0), av1-aom (libaom, 4:4:4), hevc, vp9")
        ->capture_default_str();
    cmd.add_option("--video-gop", o.videoGops,
                   "Video modes: 1 = all-intra, g > 1 = a key frame every g views of a ring")
        ->capture_default_str();
    cmd.add_option("--video-av1-crf", o.av1Crf, "SVT-AV1 CRF points (default 20 30 40 50)");
    cmd.add_option("--video-av1-aom-crf", o.av1AomCrf, "libaom AV1 CRF points (default 20 30 40 50)");
    cmd.add_option("--video-hevc-crf", o.hevcCrf, "x265 CRF points (default 12 20 28 36)");
    cmd.add_option("--video-vp9-crf", o.vp9Crf, "libvpx VP9 CRF points (default 20 32 44 56)");
    cmd.add_option("--video-svt-preset", o.svtPreset, "SVT-AV1 preset (0 slowest ... 13)")
        ->capture_default_str();
    cmd.add_option("--video-aom-cpu-used", o.aomCpuUsed, "libaom cpu-used (0 ... 8)")->capture_default_str();
    cmd.add_option("--video-x265-preset", o.x265Preset, "x265 preset")->capture_default_str();
    cmd.add_option("--video-vp9-cpu-used", o.vp9CpuUsed, "libvpx cpu-used (0 ... 8)")->capture_default_str();
    cmd.add_option("--compare-alpha", o.alpha,
                   "drop: every pack stores RGB only, as the codecs do; keep: RGBA packs (alpha costs bytes "
                   "the codecs do not spend); separate: RGBA rate-distortion packs with alpha modelled apart "
                   "(bake --alpha "
                   "separate)")
        ->check(CLI::IsMember({"keep", "drop", "separate"}))
        ->capture_default_str();
}

void runCompare(const CompareOptions& o) {
    CompareRun run(o);
    run.codecStudy();
    run.videoStudy();
    if (o.packs) {
        run.thesisStudy();
        run.rateDistortionStudy();
        run.chooseFocus();
        run.seamStudy();
        run.scoreCodingStudy();
        run.novelViewStudy();
    } else {
        run.notes += "Packs: not measured (`--no-packs`).\n";
    }
    run.writeOutputs();
}

} // namespace eigenpack::cli
