// The studio's rate-distortion budget mode (RdBudget.h, the project's bake.rate_distortion) and
// the quality chart's data (QualityChart.h, CodecBaselineJob.h), tested without a window.
#include "TestSupport.h"

#ifdef EIGENPACK_STUDIO_PARTS
#include "CodecBaselineJob.h"
#include "QualityChart.h"
#include "RdBudget.h"
#include "eigenpack/core/Estimate.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/renderer/RayCaster.h"

#include <chrono>
#include <cmath>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <thread>

namespace fs = std::filesystem;
using namespace eigenpack;
using namespace eigenpack::studio;
using nlohmann::json;

namespace {

// The default project shrunk to a few views of 48 x 48 (fast), rendered.
Project smallProject() {
    Project p = loadProject(test::sourceDir() / "projects/default/project.json");
    p.viewSet.azimuthCount = 16;
    p.viewSet.elevationCount = 3;
    p.imageWidth = p.imageHeight = 48;
    p.bake.cellSize = 8;
    p.volume.phantomSize = 48;
    p.volume.phantomSupersample = 1;
    return p;
}

ImageSet render(const Project& p) {
    return renderViews(p, loadProjectVolume(p));
}

// RGB PSNR over every view, 10 log10(1 / mean MSE) (the comparison's measure).
double measuredPsnr(const ImageSet& set, const PackModel& model) {
    double sum = 0;
    for (int v = 0; v < set.size(); ++v)
        sum += mse(set.images[size_t(v)], reconstructView(model, v));
    return psnrFromMse(sum / set.size());
}

} // namespace

TEST(StudioRdBudgetProject, OldProjectsReadAsOffAndTheBudgetRoundTrips) {
    // The default project bakes with the rate-distortion budget (what ./run shows): 2 MB.
    const Project defaults = loadProject(test::sourceDir() / "projects/default/project.json");
    EXPECT_EQ(defaults.rdBudget.mode, RdBudgetMode::Bytes);
    EXPECT_EQ(defaults.rdBudget.bytes, 2e6);
    EXPECT_TRUE(projectToJson(defaults)["bake"].contains("rate_distortion"));
    // A project without the section reads as off and is written as before (no new section).
    json oldJson = projectToJson(defaults);
    oldJson["bake"].erase("rate_distortion");
    const Project old = projectFromJson(oldJson, "old.json");
    EXPECT_EQ(old.rdBudget.mode, RdBudgetMode::Off);
    EXPECT_FALSE(projectToJson(old)["bake"].contains("rate_distortion"));

    for (RdBudgetMode mode : {RdBudgetMode::Bytes, RdBudgetMode::TargetPsnr}) {
        Project p = old;
        p.rdBudget.mode = mode;
        p.rdBudget.bytes = 1234567;
        p.rdBudget.targetPsnr = 37.5;
        p.rdBudget.scoreStep = 0.125;
        p.rdBudget.maxK = 20;
        const json j = projectToJson(p);
        ASSERT_TRUE(j["bake"].contains("rate_distortion"));
        EXPECT_EQ(j["bake"]["rate_distortion"]["mode"], toString(mode));
        const Project back = projectFromJson(json::parse(j.dump()), "back.json");
        EXPECT_EQ(back.rdBudget.mode, mode);
        EXPECT_EQ(back.rdBudget.bytes, 1234567);
        EXPECT_EQ(back.rdBudget.targetPsnr, 37.5);
        EXPECT_EQ(back.rdBudget.scoreStep, 0.125);
        EXPECT_EQ(back.rdBudget.maxK, 20);
        // The fallback budget is kept beside it.
        EXPECT_EQ(back.bake.budget.mode, old.bake.budget.mode);
        EXPECT_EQ(back.bake.budget.explainedVariance, old.bake.budget.explainedVariance);
    }
    // Edited values survive switching it off again.
    Project off = old;
    off.rdBudget.bytes = 5e5;
    EXPECT_EQ(projectFromJson(projectToJson(off), "x.json").rdBudget.bytes, 5e5);
}

TEST(StudioRdBudgetProject, BadFieldsNameTheKeyAndTheFile) {
    json j = projectToJson(loadProject(test::sourceDir() / "projects/default/project.json"));
    auto message = [&](const json& rd) {
        json k = j;
        k["bake"]["rate_distortion"] = rd;
        try {
            projectFromJson(k, "bad.json");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    std::string m = message({{"mode", "megabytes"}});
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find("bake.rate_distortion.mode"), std::string::npos) << m;
    EXPECT_NE(m.find("megabytes"), std::string::npos) << m;
    m = message({{"mode", "bytes"}, {"bytes", -5}});
    EXPECT_NE(m.find("bake.rate_distortion.bytes"), std::string::npos) << m;
    m = message({{"mode", "bytes"}, {"max_k", 0}});
    EXPECT_NE(m.find("bake.rate_distortion.max_k"), std::string::npos) << m;
    m = message(json::array());
    EXPECT_NE(m.find("must be an object"), std::string::npos) << m;
}

TEST(StudioRdBudget, ByteBudgetIsMetAndTargetPsnrReachedAsTheCliBakes) {
    Project p = smallProject();
    const ImageSet set = render(p);
    RdBudgetSettings& rd = p.rdBudget;
    rd.maxK = 48;                  // every component of 48 views: the prediction has no tail to guess
    rd.mode = RdBudgetMode::Bytes; // on, so that the full bake is the budget's (maxK components)
    // bakeProject(views, bakeRequest(project)) is what `eigenpack bake PROJECT`, the Bake button
    // and (split at the planner) the live analysis run.
    auto bake = [&] { return bakeProject(set, bakeRequest(p)); };

    // The range a budget can take, from the planner the studio builds over the full bake.
    const PackModel full = bakePack(set, fullBakeSettings(bakeRequest(p)));
    const RdPlanner planner(full, rdPlannerSteps(rd));
    const std::vector<double> ladder = rdSweepBudgets(planner, 5);
    ASSERT_EQ(ladder.size(), 5u);
    for (size_t i = 1; i < ladder.size(); ++i)
        EXPECT_GT(ladder[i], ladder[i - 1]);

    double lastPsnr = -1;
    for (double budget : {ladder[1], ladder[2], ladder[3]}) {
        rd.bytes = budget;
        const BakedPack r = bake();
        ASSERT_TRUE(r.rd);
        const uint64_t bytes = serializePack(r.pack).size();
        EXPECT_EQ(bytes, r.bytes);
        EXPECT_LE(double(bytes), budget);
        EXPECT_GT(double(bytes), 0.7 * budget) << "the budget should be mostly used";
        EXPECT_GT(r.pack.scoreStep, 0) << "searched step: a v2 pack";
        // The analysis' cached planner gives the pack the bake writes, to the byte.
        EXPECT_EQ(serializePack(planBudget(planner, rd).pack), serializePack(r.pack));
        const double psnr = measuredPsnr(set, r.pack);
        EXPECT_GT(psnr, lastPsnr) << "more bytes, better quality";
        lastPsnr = psnr;
    }

    rd.mode = RdBudgetMode::TargetPsnr;
    for (double target : {30.0, 38.0}) {
        rd.targetPsnr = target;
        const BakedPack r = bake();
        EXPECT_GE(r.predicted.psnr, target - 1e-9);
        EXPECT_NEAR(measuredPsnr(set, r.pack), r.predicted.psnr, 0.5) << "the prediction holds at " << target;
        EXPECT_GE(measuredPsnr(set, r.pack), target - 0.5);
    }

    // Float scores when the step is 0: a v1 pack.
    rd.scoreStep = 0;
    EXPECT_EQ(bake().pack.scoreStep, 0.0f);
    EXPECT_THROW(rdOptions(RdBudgetSettings{}), Error);
}

TEST(StudioQualityChart, ScalesCodecBytesToTheWholeSetAndMarksTheCurrentSetting) {
    QualityChartInput in;
    in.codecs = {{"astc", "8x8 medium", 1000, 38.0, 0.9},
                 {"jpg", "q92", 2000, 45.0, 0.95},
                 {"rgb8", "uncompressed", 90000, INFINITY, 1.0}};
    in.codecViews = 90;
    in.projectViews = 900;
    in.analysedViews = 900;
    in.sweep = {{5e4, 30, 30.5, "a"}, {2e5, 40, 40.2, "b"}};
    in.current = {1e5, 35, 35.4, "current"};
    in.csv = {{"rd-v2", "x", 3000000, 50, 0.99}};
    const QualityChart c = buildQualityChart(in);
    EXPECT_DOUBLE_EQ(c.codecScale, 10.0);
    EXPECT_DOUBLE_EQ(c.packScale, 1.0);
    EXPECT_NE(c.note.find("90 of 900"), std::string::npos) << c.note;
    int codecs = 0, predicted = 0, measured = 0, csv = 0, current = 0;
    for (const ChartPoint& p : c.points) {
        codecs += p.series == ChartSeries::Codec;
        predicted += p.series == ChartSeries::SweepPredicted;
        measured += p.series == ChartSeries::SweepMeasured;
        csv += p.series == ChartSeries::Csv;
        current += p.series == ChartSeries::Current;
        if (p.label == "astc 8x8 medium") {
            EXPECT_DOUBLE_EQ(p.bytes, 10000);
        }
        if (p.label == "jpg q92") {
            EXPECT_DOUBLE_EQ(p.bytes, 20000);
        }
        if (p.series == ChartSeries::Csv) {
            EXPECT_DOUBLE_EQ(p.bytes, 3e6) << "compare.csv is for its whole set";
        }
        // Every point on the plot.
        EXPECT_GE(chartFractionX(c, p.bytes), 0.0);
        EXPECT_LE(chartFractionX(c, p.bytes), 1.0);
        EXPECT_GE(chartFractionY(c, p.psnr), 0.0);
        EXPECT_LE(chartFractionY(c, p.psnr), 1.0);
    }
    EXPECT_EQ(codecs, 3);
    EXPECT_EQ(predicted, 2);
    EXPECT_EQ(measured, 2);
    EXPECT_EQ(csv, 1);
    EXPECT_EQ(current, 1);
    ASSERT_TRUE(c.haveCurrent);
    EXPECT_DOUBLE_EQ(c.current.bytes, 1e5);
    EXPECT_DOUBLE_EQ(c.current.psnr, 35.4) << "the marker is the measured quality";
    EXPECT_DOUBLE_EQ(chartFractionY(c, INFINITY), 1.0) << "lossless at the top";
    // log x: equal ratios, equal distances; more bytes further right.
    EXPECT_NEAR(chartFractionX(c, 2e4) - chartFractionX(c, 1e4),
                chartFractionX(c, 2e5) - chartFractionX(c, 1e5), 1e-12);
    EXPECT_LT(chartFractionX(c, 1e4), chartFractionX(c, 1e5));
    EXPECT_EQ(std::fmod(c.psnrMin, 5.0), 0.0);

    // A reduced analysis: the pack's bytes are scaled too, and the note says so.
    in.analysedViews = 300;
    const QualityChart r = buildQualityChart(in);
    EXPECT_DOUBLE_EQ(r.packScale, 3.0);
    EXPECT_DOUBLE_EQ(r.current.bytes, 3e5);
    EXPECT_NE(r.note.find("300 of 900"), std::string::npos) << r.note;
    // Nothing measured yet: no current marker, no note.
    const QualityChart empty = buildQualityChart(QualityChartInput{});
    EXPECT_FALSE(empty.haveCurrent);
    EXPECT_TRUE(empty.note.empty());
}

TEST(StudioQualityChart, ReadsCompareCsvAndNamesABadLine) {
    const std::vector<ComparePoint> points = {
        {"astc", "8x8 medium", 14745600, 37.9991, 0.991186, 0, 14745600},
        {"rd-v2", "<= 2 MB step 0.36", 2000000, 30.5, 0.9089, 0, 3100000},
        {"av1-gop10", "crf 30", 900000, 38.2, 0.97, 0, 1162144, 10}};
    const std::vector<ComparePoint> back = parseCompareCsv(compareCsv(points), "compare.csv");
    ASSERT_EQ(back.size(), points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        EXPECT_EQ(back[i].method, points[i].method);
        EXPECT_EQ(back[i].params, points[i].params);
        EXPECT_EQ(back[i].bytes, points[i].bytes);
        EXPECT_NEAR(back[i].psnrDb, points[i].psnrDb, 1e-4);
        EXPECT_NEAR(back[i].ssim, points[i].ssim, 1e-6);
        EXPECT_EQ(back[i].playerBytes, points[i].playerBytes);
        EXPECT_EQ(back[i].accessFrames, points[i].accessFrames);
    }
    // The report's own file parses.
    EXPECT_GT(loadCompareCsv(test::sourceDir() / "docs/compression/engine_compare.csv").size(), 10u);

    auto message = [](const std::string& text) {
        try {
            parseCompareCsv(text, "my.csv");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    std::string m = message("a,b,c\n");
    EXPECT_NE(m.find("my.csv"), std::string::npos) << m;
    EXPECT_NE(m.find("line 1"), std::string::npos) << m;
    m = message("method,params,bytes,psnr_db,ssim\nastc,4x4,10,40,0.9\nastc,6x6,lots,40,0.9\n");
    EXPECT_NE(m.find("line 3"), std::string::npos) << m;
    EXPECT_NE(m.find("bad number"), std::string::npos) << m;
    m = message("method,params,bytes,psnr_db,ssim\nastc,4x4,10\n");
    EXPECT_NE(m.find("5 comma-separated"), std::string::npos) << m;
    m = message("method,params,bytes,psnr_db,ssim,player_bytes,access_frames\nastc,4x4,10,40,0.9,10,1\n"
                "av1-gop10,crf 30,10,40,0.9,1000\n");
    EXPECT_NE(m.find("line 3"), std::string::npos) << m;
    EXPECT_NE(m.find("7 comma-separated"), std::string::npos) << m;
    m = message("");
    EXPECT_NE(m.find("empty"), std::string::npos) << m;
    try {
        loadCompareCsv("/no/such/compare.csv");
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("/no/such/compare.csv"), std::string::npos) << e.what();
    }
}

TEST(StudioQualityChart, SpreadViewsIsEvenAndDistinct) {
    const std::vector<int> v = spreadViews(900, 90);
    ASSERT_EQ(v.size(), 90u);
    for (size_t i = 0; i < v.size(); ++i)
        EXPECT_EQ(v[i], int(i) * 10);
    EXPECT_EQ(spreadViews(5, 100), (std::vector<int>{0, 1, 2, 3, 4}));
    EXPECT_TRUE(spreadViews(0, 3).empty());
}

TEST(StudioCodecBaselineJob, RunsInTheBackgroundOnASubsetAsCoreDoes) {
    const Project p = smallProject();
    auto set = std::make_shared<const ImageSet>(render(p));
    CodecBaselineSettings settings;
    settings.astcBlocks = {8};
    settings.jpegQualities = {75};
    settings.webpQualities = {75};
    CodecBaselineJob job;
    job.request(set, 6, settings);
    for (int i = 0; i < 60000 && !job.isFor(set.get(), 6); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_TRUE(job.isFor(set.get(), 6));
    const CodecBaselineJob::Snapshot s = job.snapshot();
    EXPECT_TRUE(s.error.empty()) << s.error;
    EXPECT_EQ(s.views, 6);
    EXPECT_EQ(s.source, set);

    ImageSet subset;
    std::vector<std::array<float, 2>> azEl;
    for (int v : spreadViews(set->size(), 6)) {
        subset.images.push_back(set->images[size_t(v)]);
        azEl.push_back({set->viewSet[v].azimuthDeg, set->viewSet[v].elevationDeg});
    }
    subset.viewSet = ViewSet(set->viewSet.settings(), azEl);
    const std::vector<ComparePoint> expected = codecBaselines(subset, settings);
    ASSERT_EQ(s.points.size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i) {
        EXPECT_EQ(s.points[i].method, expected[i].method);
        EXPECT_EQ(s.points[i].bytes, expected[i].bytes);
        EXPECT_DOUBLE_EQ(s.points[i].psnrDb, expected[i].psnrDb);
    }
    // ASTC 8x8 is 16 bytes per 8 x 8 block: 36 blocks per 48 x 48 view, over the 6 views.
    EXPECT_EQ(s.points[0].method, "astc");
    EXPECT_EQ(s.points[0].bytes, 6u * 36u * 16u);
    // The same request again starts nothing; another subset size is another run.
    job.request(set, 6, settings);
    EXPECT_FALSE(job.busy());
    EXPECT_FALSE(job.isFor(set.get(), 4));
}

#endif
