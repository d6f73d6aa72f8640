// End-to-end tests of eigenpack-studio, driven headlessly by --script under xvfb-run. They check
// what the studio reports against what core computes independently here, the picture it draws,
// the unsaved-changes prompt and crash recovery from the autosave. Skipped when the build has no
// studio or no xvfb-run (see tests/CMakeLists.txt).
#include "TestSupport.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/renderer/RayCaster.h"

#include <cstdlib>
#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace eigenpack;
using nlohmann::json;

namespace {

#if defined(EIGENPACK_STUDIO_EXE) && defined(EIGENPACK_XVFB_RUN)
constexpr bool kHaveStudio = true;
const char* const kStudio = EIGENPACK_STUDIO_EXE;
const char* const kXvfbRun = EIGENPACK_XVFB_RUN;
#else
constexpr bool kHaveStudio = false;
const char* const kStudio = "";
const char* const kXvfbRun = "";
#endif

std::string logOf(const fs::path& dir) {
    std::ifstream in(dir / "studio.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Runs the studio on `project` with `script` (lines), config in dir/config; returns the exit status.
// ctest runs these tests in parallel, and `xvfb-run -a` picks its display by looking for a free
// lock file, so two runs starting together can pick the same one and one fails ("Xvfb failed to
// start", exit 1). Each process starts its search at its own number (from its pid; the GL ctest
// entries use 200 and 300), and a run whose Xvfb did not start is retried. The X authority file
// is the test's own (-f): by default xvfb-run keeps it in a temporary folder that it removes
// after the command, and a failure there replaces the studio's exit status with 5 ("problem
// while cleaning up temporary directory"; BadScriptCommandFailsNamingIt failed so in a fresh
// clone, ninth session).
int runStudio(const fs::path& dir, const fs::path& project, const std::string& script) {
    const fs::path scriptFile = dir / "script.txt";
    std::ofstream(scriptFile) << script;
    const int display = 1000 + int(getpid() % 20000);
    std::string cmd = "XDG_CONFIG_HOME='" + (dir / "config").string() + "' '" + kXvfbRun + "' -a -n " +
                      std::to_string(display) + " -f '" + (dir / "Xauthority").string() +
                      "' -s '-screen 0 1280x800x24' '" + kStudio + "' --project '" + project.string() +
                      "' --script '" + scriptFile.string() + "' > '" + (dir / "studio.log").string() +
                      "' 2>&1";
    for (int attempt = 0;; ++attempt) {
        const int status = std::system(cmd.c_str());
        const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        if (rc == 1 && attempt < 3 && logOf(dir).find("Xvfb failed to start") != std::string::npos) continue;
        return rc;
    }
}

json readJson(const fs::path& file) {
    std::ifstream in(file);
    EXPECT_TRUE(in) << "missing " << file;
    if (!in) return json::object();
    return json::parse(in);
}

fs::path copyDefaultProject(const fs::path& dir) {
    const fs::path p = dir / "project.json";
    fs::copy_file(test::sourceDir() / "projects/default/project.json", p,
                  fs::copy_options::overwrite_existing);
    return p;
}

// The pack size the pipeline gives for a project: render every view, bake with the project's settings.
uint64_t corePackBytes(const Project& project) {
    return packFileSize(
        bakeProject(renderViews(project, loadProjectVolume(project)), bakeRequest(project)).pack);
}

} // namespace

TEST(StudioHeadless, CellSizeChangeGivesTheEstimateCoreComputesAndAPicture) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = copyDefaultProject(dir);
    // The whole default project is analysed twice (every view: the figures are compared with
    // core's full bake), which takes minutes on a loaded 2-core machine: wait up to 15 minutes.
    const std::string script = "wait-idle 900\n"
                               "dump-state " +
                               (dir / "before.json").string() +
                               "\n"
                               "set cell_size 20\n"
                               "wait-idle 900\n"
                               "panel estimates\n"
                               "wait-frames 3\n"
                               "dump-state " +
                               (dir / "after.json").string() +
                               "\n"
                               "screenshot " +
                               (dir / "shot.png").string() +
                               "\n"
                               "quit\n";
    ASSERT_EQ(runStudio(dir, project, script), 0) << logOf(dir);

    const json before = readJson(dir / "before.json");
    const json after = readJson(dir / "after.json");
    ASSERT_TRUE(after["estimate"]["up_to_date"].get<bool>()) << after.dump(2);
    EXPECT_EQ(before["project"]["bake"]["cell_size"], 10);
    EXPECT_EQ(after["project"]["bake"]["cell_size"], 20);
    EXPECT_TRUE(after["dirty"].get<bool>());
    EXPECT_EQ(after["estimate"]["analysed_views"], 900);

    // The settings the studio used, recomputed by core from scratch.
    const Project used = projectFromJson(after["project"], project);
    const uint64_t expected = corePackBytes(used);
    EXPECT_EQ(after["estimate"]["pack_bytes"].get<uint64_t>(), expected);
    EXPECT_NE(before["estimate"]["pack_bytes"].get<uint64_t>(), expected);
    uint64_t sections = 0;
    for (const auto& [id, bytes] : after["estimate"]["sections"].items())
        sections += bytes.get<uint64_t>();
    EXPECT_EQ(sections, expected);

    // Predicted (RGBA, all views) and measured (RGBA, sample) PSNR agree to within a dB or so.
    EXPECT_NEAR(after["estimate"]["predicted_psnr_rgba"].get<double>(),
                after["estimate"]["measured_psnr_rgba"].get<double>(), 2.0);

    // The screenshot: the window's size, and not blank.
    const ImageRGBA shot = readImage(dir / "shot.png");
    EXPECT_EQ(shot.width, 1280);
    EXPECT_EQ(shot.height, 800);
    double sum = 0, sum2 = 0;
    for (size_t i = 0; i < shot.pixelCount(); ++i) {
        const float* p = shot.rgba.data() + 4 * i;
        const double y = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        sum += y;
        sum2 += y * y;
    }
    const double mean = sum / double(shot.pixelCount());
    EXPECT_GT(sum2 / double(shot.pixelCount()) - mean * mean, 1e-3) << "screenshot looks blank";
}

TEST(StudioHeadless, ClosingWithUnsavedChangesAsks) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = copyDefaultProject(dir);
    const std::string script = "dump-state " + (dir / "clean.json").string() +
                               "\n"
                               "set cell_size 12\n"
                               "close\n"
                               "wait-frames 2\n"
                               "dump-state " +
                               (dir / "asked.json").string() +
                               "\n"
                               "answer cancel\n"
                               "wait-frames 2\n"
                               "dump-state " +
                               (dir / "cancelled.json").string() +
                               "\n"
                               "close\n"
                               "answer save\n"; // saves, then closes: the script ends with the app
    ASSERT_EQ(runStudio(dir, project, script), 0) << logOf(dir);
    const json clean = readJson(dir / "clean.json");
    EXPECT_FALSE(clean["dirty"].get<bool>());
    EXPECT_EQ(clean["modal"], "");
    const json asked = readJson(dir / "asked.json");
    EXPECT_EQ(asked["modal"], "unsaved-changes");
    EXPECT_TRUE(asked["dirty"].get<bool>());
    const json cancelled = readJson(dir / "cancelled.json");
    EXPECT_EQ(cancelled["modal"], "");
    EXPECT_TRUE(cancelled["dirty"].get<bool>());
    // "Save" wrote the change to the project and the clean close left no autosave behind.
    EXPECT_EQ(loadProject(project).bake.cellSize, 12);
    EXPECT_FALSE(fs::exists(dir / "project.json.autosave"));
}

TEST(StudioHeadless, KilledStudioOffersItsAutosaveOnTheNextOpen) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = copyDefaultProject(dir);
    const std::string first = "set autosave_seconds 0.5\n"
                              "set cell_size 14\n"
                              "set budget.explained_variance 0.99\n"
                              "wait-autosave 30\n"
                              "kill-self\n"; // SIGKILL: nothing is saved or cleaned up
    EXPECT_NE(runStudio(dir, project, first), 0) << "the studio should have died of SIGKILL";
    ASSERT_TRUE(fs::exists(dir / "project.json.autosave")) << logOf(dir);
    EXPECT_EQ(loadProject(project).bake.cellSize, 10) << "the project file itself must be untouched";

    const std::string second = "wait-frames 2\n"
                               "dump-state " +
                               (dir / "offered.json").string() +
                               "\n"
                               "recover-autosave\n"
                               "wait-frames 2\n"
                               "dump-state " +
                               (dir / "recovered.json").string() +
                               "\n"
                               "quit\n";
    ASSERT_EQ(runStudio(dir, project, second), 0) << logOf(dir);
    const json offered = readJson(dir / "offered.json");
    EXPECT_EQ(offered["modal"], "recover-autosave");
    EXPECT_EQ(offered["project"]["bake"]["cell_size"], 10);
    const json recovered = readJson(dir / "recovered.json");
    EXPECT_EQ(recovered["modal"], "");
    EXPECT_EQ(recovered["project"]["bake"]["cell_size"], 14);
    EXPECT_DOUBLE_EQ(recovered["project"]["bake"]["budget"]["explained_variance"].get<double>(), 0.99);
    EXPECT_TRUE(recovered["dirty"].get<bool>());
    EXPECT_EQ(recovered["project_file"], project.string());
}

// Nothing lost (docs/reliability.md), for kills *during* an autosave: the studio is SIGKILLed
// inside its second autosave -- with half the new text in the temporary file, and with all of it
// there but not yet renamed. Both times the first autosave survives whole and is offered on the
// next open; the temporary left behind is removed by the next autosave.
TEST(StudioHeadless, StudioKilledDuringAnAutosaveKeepsThePreviousOne) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    for (const std::string stage : {"mid-write", "before-rename"}) {
        SCOPED_TRACE(stage);
        const fs::path dir = test::tempDir();
        const fs::path project = copyDefaultProject(dir);
        const fs::path autosave = dir / "project.json.autosave";
        auto temporaries = [&] {
            int n = 0;
            for (const auto& e : fs::directory_iterator(dir))
                n += e.path().filename().string().starts_with(".project.json.autosave.tmp");
            return n;
        };
        const std::string first = "set autosave_seconds 0.5\n"
                                  "set cell_size 14\n"
                                  "wait-autosave 30\n" // autosave 1: cell size 14, complete
                                  "kill-during-autosave " +
                                  stage +
                                  "\n"
                                  "set cell_size 16\n"
                                  "wait-autosave 30\n"; // autosave 2 kills the studio
        EXPECT_NE(runStudio(dir, project, first), 0) << "the studio should have died of SIGKILL";
        ASSERT_TRUE(fs::exists(autosave)) << logOf(dir);
        EXPECT_EQ(readJson(autosave)["bake"]["cell_size"], 14) << "the first autosave, whole";
        EXPECT_EQ(temporaries(), 1) << "the killed save left its temporary file";
        EXPECT_EQ(loadProject(project).bake.cellSize, 10) << "the project file itself must be untouched";

        const std::string second = "wait-frames 2\n"
                                   "dump-state " +
                                   (dir / "offered.json").string() +
                                   "\n"
                                   "set autosave_seconds 0.5\n"
                                   "recover-autosave\n"
                                   "set cell_size 18\n"
                                   "wait-autosave 30\n"
                                   "dump-state " +
                                   (dir / "recovered.json").string() +
                                   "\n"
                                   "quit\n";
        ASSERT_EQ(runStudio(dir, project, second), 0) << logOf(dir);
        EXPECT_EQ(readJson(dir / "offered.json")["modal"], "recover-autosave");
        EXPECT_EQ(readJson(dir / "recovered.json")["project"]["bake"]["cell_size"], 18);
        EXPECT_EQ(readJson(autosave)["bake"]["cell_size"], 18);
        EXPECT_EQ(temporaries(), 0) << "the next autosave removes what the killed one left";
    }
}

TEST(StudioHeadless, BadScriptCommandFailsNamingIt) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = copyDefaultProject(dir);
    EXPECT_EQ(runStudio(dir, project, "set no_such_setting 3\nquit\n"), 2);
    EXPECT_NE(logOf(dir).find("unknown setting 'no_such_setting'"), std::string::npos) << logOf(dir);
}

TEST(StudioHeadless, BakeCanBeCancelled) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = copyDefaultProject(dir);
    const std::string script = "panel bake\n"
                               "bake\n"
                               "wait-frames 5\n"
                               "dump-state " +
                               (dir / "running.json").string() +
                               "\n"
                               "cancel-bake\n"
                               "wait-bake 120\n"
                               "dump-state " +
                               (dir / "cancelled.json").string() +
                               "\n"
                               "quit\n";
    ASSERT_EQ(runStudio(dir, project, script), 0) << logOf(dir);
    EXPECT_EQ(readJson(dir / "running.json")["bake"]["state"], "running");
    const json cancelled = readJson(dir / "cancelled.json");
    EXPECT_EQ(cancelled["bake"]["state"], "cancelled");
    EXPECT_NE(cancelled["bake"]["error"].get<std::string>().find("cancelled"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "default.pack")) << "a cancelled bake writes no pack";
}

// The global rate-distortion budget in the studio: a byte budget gives a v2 pack within it, the
// live estimate is the written file to the byte, the chart shows the codecs (bytes scaled to the
// whole set) and the current setting at the pack's bytes, a target PSNR is reached, and the
// choice is saved in the project for `eigenpack bake` to read.
TEST(StudioHeadless, RateDistortionBudgetBakesWithinItChartsItAndSavesIt) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = dir / "project.json";
    {
        json j = readJson(test::sourceDir() / "projects/default/project.json");
        j["view_set"]["azimuth_count"] = 20;
        j["view_set"]["elevation_count"] = 3;
        j["image"]["width"] = 64;
        j["image"]["height"] = 64;
        j["bake"]["cell_size"] = 8;
        j["volume"]["phantom"]["size"] = 48;
        j["volume"]["phantom"]["supersample"] = 1;
        std::ofstream(project) << j.dump(2);
    }
    const double budget = 150000;
    const fs::path csv = dir / "compare.csv";
    std::ofstream(csv) << "method,params,bytes,psnr_db,ssim\nrd-v2,x,123456,41.5,0.99\n";
    const std::string script = "set budget.mode bytes\n"
                               "set budget.bytes " +
                               std::to_string(budget) +
                               "\n"
                               "set chart.codec_views 12\n"
                               "panel compare\n"
                               "load-compare-csv " +
                               csv.string() +
                               "\n"
                               "wait-idle\n"
                               "wait-frames 3\n"
                               "dump-state " +
                               (dir / "bytes.json").string() +
                               "\n"
                               "screenshot " +
                               (dir / "compare.png").string() +
                               "\n"
                               "bake\n"
                               "wait-bake\n"
                               "dump-state " +
                               (dir / "baked.json").string() +
                               "\n"
                               "save\n"
                               "set budget.mode target-psnr\n"
                               "set budget.target_psnr 33\n"
                               "wait-idle\n"
                               "dump-state " +
                               (dir / "psnr.json").string() +
                               "\n"
                               "quit\n";
    ASSERT_EQ(runStudio(dir, project, script), 0) << logOf(dir);

    const json b = readJson(dir / "bytes.json");
    ASSERT_TRUE(b["estimate"]["up_to_date"].get<bool>()) << b.dump(2);
    ASSERT_TRUE(b["estimate"]["rd"].get<bool>());
    const uint64_t estimated = b["estimate"]["pack_bytes"].get<uint64_t>();
    EXPECT_LE(double(estimated), budget);
    EXPECT_GT(double(estimated), 0.7 * budget);
    EXPECT_GT(b["estimate"]["rd_score_step"].get<double>(), 0.0);
    uint64_t sections = 0;
    for (const auto& [id, bytes] : b["estimate"]["sections"].items())
        sections += bytes.get<uint64_t>();
    EXPECT_EQ(sections, estimated);
    EXPECT_TRUE(b["estimate"]["sections"].contains("QSCR")) << b["estimate"]["sections"].dump();

    // The chart: 14 codec points (ASTC x4, BC1, JPEG x4, WebP x4, 8-bit) scaled 60 / 12 views,
    // the sweep, the csv point as it is, and the current setting at the pack's bytes.
    const json& chart = b["chart"];
    EXPECT_EQ(chart["codec_views"], 12);
    EXPECT_DOUBLE_EQ(chart["codec_scale"].get<double>(), 5.0);
    EXPECT_NE(chart["note"].get<std::string>().find("12 of 60"), std::string::npos) << chart["note"];
    int codecs = 0, sweep = 0, csvPoints = 0;
    for (const json& p : chart["points"]) {
        codecs += p["series"] == "codec";
        sweep += p["series"] == "sweep-measured";
        if (p["series"] == "csv") {
            ++csvPoints;
            EXPECT_DOUBLE_EQ(p["bytes"].get<double>(), 123456);
        }
        if (p["label"] == "astc 8x8 medium") {
            EXPECT_DOUBLE_EQ(p["bytes"].get<double>(), 60.0 * 64 * 16);
        }
    }
    EXPECT_EQ(codecs, 14);
    EXPECT_GE(sweep, 10);
    EXPECT_EQ(csvPoints, 1);
    ASSERT_TRUE(chart["have_current"].get<bool>());
    EXPECT_DOUBLE_EQ(chart["current"]["bytes"].get<double>(), double(estimated));

    // The bake wrote exactly what the estimate said, within the budget, as a v2 pack.
    const json baked = readJson(dir / "baked.json");
    EXPECT_EQ(baked["bake"]["state"], "done") << baked["bake"].dump(2);
    EXPECT_TRUE(baked["bake"]["rd"].get<bool>());
    const fs::path pack = baked["bake"]["pack"].get<std::string>();
    EXPECT_EQ(fs::file_size(pack), estimated);
    EXPECT_EQ(baked["bake"]["pack_bytes"].get<uint64_t>(), estimated);
    EXPECT_NEAR(baked["bake"]["measured_psnr_rgb"].get<double>(),
                baked["bake"]["rd_predicted_psnr_rgb"].get<double>(), 0.5);

    // Saved: the project file holds the budget, and reads back.
    const Project saved = loadProject(project);
    EXPECT_EQ(saved.rdBudget.mode, RdBudgetMode::Bytes);
    EXPECT_DOUBLE_EQ(saved.rdBudget.bytes, budget);

    // `eigenpack bake PROJECT` reads the same fields and writes the same pack, byte for byte
    // (the CLI sits beside the studio in the build tree; skipped when it was not built).
    const fs::path cli = fs::path(kStudio).parent_path().parent_path() / "cli" / "eigenpack";
    if (fs::exists(cli)) {
        const fs::path cliPack = dir / "cli.pack";
        const std::string cmd = "'" + cli.string() + "' bake '" + project.string() + "' -o '" +
                                cliPack.string() + "' > '" + (dir / "cli.log").string() + "' 2>&1";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
        auto bytesOf = [](const fs::path& f) {
            std::ifstream in(f, std::ios::binary);
            return std::string(std::istreambuf_iterator<char>(in), {});
        };
        EXPECT_EQ(bytesOf(cliPack), bytesOf(pack)) << "the CLI's pack differs from the studio's";
    }

    const json t = readJson(dir / "psnr.json");
    ASSERT_TRUE(t["estimate"]["up_to_date"].get<bool>());
    EXPECT_GE(t["estimate"]["rd_predicted_psnr_rgb"].get<double>(), 33.0);
    EXPECT_GE(t["chart"]["current"]["psnr"].get<double>(), 32.5) << "measured on the sample";
    EXPECT_EQ(t["project"]["bake"]["rate_distortion"]["mode"], "target-psnr");
}

// The estimate panel's runtime figures (dump-state estimate.runtime): what the GL / WebGL player
// holds and reads for the analysed pack, the modelled frame time per device class, and the GL
// player's reconstruction measured on the studio's own context (llvmpipe under xvfb), which is
// the panel's FPS figure.
TEST(StudioHeadless, EstimatePanelShowsThePlayersRuntimeFiguresAndMeasuredGlFps) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = dir / "project.json";
    {
        json j = readJson(test::sourceDir() / "projects/default/project.json");
        j["view_set"]["azimuth_count"] = 20;
        j["view_set"]["elevation_count"] = 3;
        j["image"]["width"] = 64;
        j["image"]["height"] = 64;
        j["bake"]["cell_size"] = 8;
        j["volume"]["phantom"]["size"] = 48;
        j["volume"]["phantom"]["supersample"] = 1;
        std::ofstream(project) << j.dump(2);
    }
    // A rate-distortion pack: coded scores, so the measurement decodes a view as the player does.
    const std::string script = "set budget.mode bytes\n"
                               "set budget.bytes 150000\n"
                               "panel estimates\n"
                               "wait-idle\n"
                               "wait-frames 3\n"
                               "dump-state " +
                               (dir / "runtime.json").string() +
                               "\n"
                               "quit\n";
    ASSERT_EQ(runStudio(dir, project, script), 0) << logOf(dir);

    const json e = readJson(dir / "runtime.json")["estimate"];
    ASSERT_TRUE(e["up_to_date"].get<bool>()) << e.dump(2);
    ASSERT_TRUE(e.contains("runtime")) << e.dump(2);
    const json& rt = e["runtime"];
    ASSERT_TRUE(rt["valid"].get<bool>()) << rt.dump(2);
    const std::string format = rt["gpu_format"].get<std::string>();
    GpuBasisFormat parsed{};
    EXPECT_TRUE(parseGpuBasisFormat(format, parsed)) << format;
    const double file = rt["file_bytes"].get<double>(), gpu = rt["gpu_bytes"].get<double>(),
                 cpu = rt["cpu_bytes"].get<double>();
    EXPECT_EQ(rt["file_bytes"].get<uint64_t>(), e["pack_bytes"].get<uint64_t>())
        << "the analysed pack, as written";
    EXPECT_GT(gpu, 0.0);
    EXPECT_GT(cpu, 0.0);
    EXPECT_DOUBLE_EQ(rt["memory_to_file"].get<double>(), (gpu + cpu) / file);
    EXPECT_GT(rt["bytes_per_frame"].get<double>(), 0.0);

    // Modelled: one entry per device class, slower from the desktop class to the phone classes.
    const json& modelled = rt["modelled"];
    ASSERT_GE(modelled.size(), 3u) << modelled.dump(2);
    EXPECT_NE(modelled.front()["device"].get<std::string>().find("desktop"), std::string::npos);
    EXPECT_NE(modelled.back()["device"].get<std::string>().find("phone"), std::string::npos);
    for (size_t i = 1; i < modelled.size(); ++i)
        EXPECT_GT(modelled[i]["ms"].get<double>(), modelled[i - 1]["ms"].get<double>()) << modelled.dump(2);
    for (const json& m : modelled) {
        if (m["device"].get<std::string>().find("phone") != std::string::npos) {
            EXPECT_GT(m["ms"].get<double>(), modelled.front()["ms"].get<double>());
        }
    }

    // Measured on the studio's GL context: the reconstructor allocated what the estimate says,
    // and its time is the panel's FPS figure (the CPU reference is reported beside it).
    ASSERT_TRUE(rt["measured"].is_object()) << rt["measure_error"];
    const json& m = rt["measured"];
    EXPECT_GT(m["gl_ms"].get<double>(), 0.0);
    EXPECT_GE(m["frames"].get<int>(), 3);
    EXPECT_EQ(m["gl_gpu_bytes"].get<uint64_t>(), rt["gpu_bytes"].get<uint64_t>());
    EXPECT_EQ(m["width"], 64);
    EXPECT_EQ(m["height"], 64);
    EXPECT_EQ(e["fps_source"], "gl-player");
    EXPECT_DOUBLE_EQ(e["fps"].get<double>(), 1000.0 / m["gl_ms"].get<double>());
    EXPECT_GT(e["reference_fps"].get<double>(), 0.0);
}

TEST(StudioHeadless, ImageFolderWithoutManifestAsksForTheLayoutThenImports) {
    if (!kHaveStudio) GTEST_SKIP() << "no eigenpack-studio or xvfb-run in this build";
    const fs::path dir = test::tempDir();
    const fs::path project = copyDefaultProject(dir);
    const fs::path shots = dir / "shots";
    fs::create_directories(shots);
    for (int k = 0; k < 12; ++k) {
        ImageRGBA img(16, 16);
        for (float& v : img.rgba)
            v = float(k + 1) / 16.0f;
        std::string name = "turn ";
        name += std::to_string(k + 1);
        name += ".png";
        writePng(shots / name, img);
    }
    const std::string script = "open-images " + shots.string() + "\ndump-state " +
                               (dir / "asking.json").string() + "\nimport-images turntable 12 " +
                               shots.string() + "\ndump-state " + (dir / "imported.json").string() +
                               "\nquit\n";
    ASSERT_EQ(runStudio(dir, project, script), 0) << logOf(dir);
    const json asking = readJson(dir / "asking.json");
    EXPECT_EQ(asking["image_folder"]["asking_layout"], shots.string());
    EXPECT_EQ(asking["image_folder"]["views"], 0);
    EXPECT_NE(asking["message"].get<std::string>().find("no manifest.json"), std::string::npos);
    const json imported = readJson(dir / "imported.json");
    EXPECT_EQ(imported["image_folder"]["path"], shots.string());
    EXPECT_EQ(imported["image_folder"]["views"], 12);
    EXPECT_EQ(imported["image_folder"]["asking_layout"], "");
}
