#include "TestSupport.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"

#include <fstream>
#include <functional>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace eigenpack;
namespace fs = std::filesystem;

namespace {

void writeText(const fs::path& p, const std::string& text) {
    std::ofstream(p) << text;
}

std::string errorOf(const fs::path& p) {
    try {
        loadProject(p);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(Project, SaveLoadRoundTripKeepsEverySetting) {
    fs::path dir = test::tempDir();
    Project p;
    p.name = "roundtrip";
    p.volume.path = "vol/engine.json";
    p.volume.window = ValueWindow{10, 200};
    p.transferFunction = TransferFunction::preset(TfPreset::CtBone);
    p.viewSet.azimuthCount = 36;
    p.viewSet.elevationCount = 5;
    p.viewSet.hemisphere = true;
    p.imageWidth = 320;
    p.imageHeight = 200;
    p.render.stepVoxels = 0.25f;
    p.render.shading = true;
    p.bake.cellSize = 7;
    p.bake.channelMode = ChannelMode::PerChannel;
    p.bake.storage = StorageType::Float32;
    p.bake.dropAlpha = true;
    p.bake.budget.mode = BudgetMode::FixedK;
    p.bake.budget.fixedK = 13;
    p.seams.mode = SeamMode::Band;
    p.seams.kernel = 5;
    saveProject(dir / "p.json", p);
    Project q = loadProject(dir / "p.json");
    EXPECT_EQ(projectToJson(q), projectToJson(p));
    EXPECT_EQ(q.resolve(q.volume.path), dir / "vol/engine.json");
    EXPECT_EQ(q.bake.budget.fixedK, 13);
    EXPECT_TRUE(q.bake.dropAlpha);
    EXPECT_EQ(q.seams.mode, SeamMode::Band);
}

TEST(Project, DefaultProjectLoadsAndUsesThePhantom) {
    Project p = loadProject(test::sourceDir() / "projects/default/project.json");
    EXPECT_TRUE(p.volume.isPhantom());
    ViewSet vs = projectViewSet(p, loadProjectVolume(p));
    EXPECT_EQ(vs.size(), p.viewSet.azimuthCount * p.viewSet.elevationCount);
}

TEST(Project, RenderProjectViewsIsEveryViewOfTheViewSetInOrder) {
    Project p = loadProject(test::sourceDir() / "projects/default/project.json");
    p.volume.phantomSize = 24;
    p.volume.phantomSupersample = 1;
    p.viewSet.azimuthCount = 4;
    p.viewSet.elevationCount = 2;
    p.imageWidth = 12;
    p.imageHeight = 9;
    const Volume volume = loadProjectVolume(p);
    std::vector<std::pair<int, int>> calls;
    RenderViewsControl control;
    control.progress = [&](int done, int total) { calls.push_back({done, total}); };
    const ImageSet set = renderViews(p, volume, control);
    const ViewSet vs = projectViewSet(p, volume);
    ASSERT_EQ(set.size(), vs.size());
    ASSERT_EQ(set.viewSet.size(), vs.size());
    const RayCaster caster(volume, p.transferFunction, p.render);
    for (int i = 0; i < vs.size(); ++i) {
        EXPECT_EQ(set.viewSet[i].azimuthDeg, vs[i].azimuthDeg);
        EXPECT_EQ(set.viewSet[i].elevationDeg, vs[i].elevationDeg);
        EXPECT_EQ(set.images[size_t(i)].rgba, caster.render(vs[i].camera, 12, 9).rgba) << "view " << i;
        ASSERT_LT(size_t(i), calls.size());
        EXPECT_EQ(calls[size_t(i)], std::make_pair(i + 1, vs.size()));
    }
    EXPECT_EQ(calls.size(), size_t(vs.size()));
}

TEST(Project, BadFilesNameTheFileAndTheProblem) {
    fs::path dir = test::tempDir();
    writeText(dir / "broken.json", "{ \"format\": ");
    EXPECT_NE(errorOf(dir / "broken.json").find("broken.json"), std::string::npos);
    EXPECT_NE(errorOf(dir / "broken.json").find("malformed JSON"), std::string::npos);

    writeText(dir / "other.json", R"({"format": "something-else", "version": 1})");
    EXPECT_NE(errorOf(dir / "other.json").find("not an Eigenpack project"), std::string::npos);

    writeText(dir / "future.json",
              R"({"format": "eigenpack-project", "version": 7, "volume": {"phantom": {}}})");
    EXPECT_NE(errorOf(dir / "future.json").find("unsupported project version 7"), std::string::npos);

    writeText(dir / "novolume.json", R"({"format": "eigenpack-project", "version": 1})");
    EXPECT_NE(errorOf(dir / "novolume.json").find("volume"), std::string::npos);

    writeText(
        dir / "window.json",
        R"({"format": "eigenpack-project", "version": 1, "volume": {"phantom": {}, "window": [5, 1]}})");
    EXPECT_NE(errorOf(dir / "window.json").find("window"), std::string::npos);

    writeText(
        dir / "cell.json",
        R"({"format": "eigenpack-project", "version": 1, "volume": {"phantom": {}}, "bake": {"cell_size": -3}})");
    EXPECT_NE(errorOf(dir / "cell.json").find("cell_size"), std::string::npos);

    writeText(dir / "mode.json", R"({"format": "eigenpack-project", "version": 1, "volume": {"phantom": {}},
              "bake": {"channel_mode": "cmyk"}})");
    EXPECT_NE(errorOf(dir / "mode.json").find("cmyk"), std::string::npos);

    writeText(dir / "alpha.json", R"({"format": "eigenpack-project", "version": 1, "volume": {"phantom": {}},
              "bake": {"alpha": "premultiplied"}})");
    EXPECT_NE(errorOf(dir / "alpha.json").find("'alpha' is 'premultiplied'; expected one of: keep, drop"),
              std::string::npos);

    writeText(
        dir / "type.json",
        R"({"format": "eigenpack-project", "version": 1, "volume": {"phantom": {}}, "image": {"width": "wide"}})");
    EXPECT_NE(errorOf(dir / "type.json").find("type.json"), std::string::npos);

    EXPECT_NE(errorOf(dir / "absent.json").find("absent.json"), std::string::npos);
}

// Regressions (../shared/repro/json): floats where integers are expected, and view grids far past
// any bake, each give a one-line error naming the project file (before: undefined behaviour in the
// float -> int conversion, "unsupported project version -2147483648", or std::bad_alloc).
TEST(Project, ReproFilesWithBadIntegersAndHugeGridsNameTheProjectFile) {
    const std::pair<const char*, const char*> cases[] = {
        {"project_version_1e300.project.json", "'version' must be an integer, got 1e+300"},
        {"project_image_width_1e20.project.json", "'image.width' must be an integer, got 1e+20"},
        {"project_cell_size_-1e20.project.json", "'bake.cell_size' must be an integer, got -1e+20"},
        {"project_phantom_size_2e89.project.json", "'volume.phantom.size' must be an integer, got 2.2e+89"},
        {"project_azimuth_count_1e20.project.json", "'azimuth_count' must be an integer, got 1e+20"},
        {"project_views_1e10.project.json", "100000 x 100000 = 10000000000 views exceed the limit"},
    };
    int checked = 0;
    for (auto [name, expected] : cases) {
        const auto path = test::reproFile(std::string("json/") + name);
        if (path.empty()) continue;
        ++checked;
        const std::string e = test::underMemoryLimit(size_t(2) << 30, [&] { loadProject(path); });
        EXPECT_NE(e.find(path.string() + ": "), std::string::npos) << name << ": " << e;
        EXPECT_NE(e.find(expected), std::string::npos) << name << ": " << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    }
    EXPECT_EQ(checked, 6) << "../shared/repro is absent";
}

// The same checks on a project made here: integers only where integers belong, and the sizes a
// project may ask for bounded (views, cells, pixels of all views).
TEST(Project, IntegersAreTypeAndRangeCheckedAndSizesBounded) {
    const nlohmann::json base = projectToJson(Project{});
    auto errorOf = [&](const std::function<void(nlohmann::json&)>& edit) {
        nlohmann::json j = base;
        edit(j);
        try {
            projectFromJson(j, "p.project.json");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_EQ(errorOf([](nlohmann::json&) {}), "");
    EXPECT_NE(errorOf([](nlohmann::json& j) {
                  j["image"]["width"] = 256.5;
              }).find("'image.width' must be an integer"),
              std::string::npos);
    EXPECT_NE(errorOf([](nlohmann::json& j) {
                  j["image"]["width"] = "256";
              }).find("'image.width' must be an integer"),
              std::string::npos);
    EXPECT_NE(errorOf([](nlohmann::json& j) { j["version"] = 7; }).find("unsupported project version 7"),
              std::string::npos);
    EXPECT_NE(errorOf([](nlohmann::json& j) {
                  j["version"] = 18446744073709551615ull;
              }).find("unsupported project version 9223372036854775807"),
              std::string::npos);
    EXPECT_NE(errorOf([](nlohmann::json& j) {
                  j["render"]["step_voxels"] = 1e300;
              }).find("'render.step_voxels' must be a finite number"),
              std::string::npos);
    EXPECT_NE(errorOf([](nlohmann::json& j) {
                  j["image"]["width"] = j["image"]["height"] = 16384;
                  j["bake"]["cell_size"] = 4;
              }).find("cells, more than the limit of 1048576"),
              std::string::npos);
    const std::string pixels = errorOf([](nlohmann::json& j) {
        j["image"]["width"] = j["image"]["height"] = 16384;
        j["bake"]["cell_size"] = 256;
        j["view_set"]["azimuth_count"] = 1000;
        j["view_set"]["elevation_count"] = 100;
    });
    EXPECT_NE(pixels.find("p.project.json: 100000 views of 16384x16384"), std::string::npos) << pixels;
}

TEST(Project, AlphaModesRoundTripAndSeparateNeedsJointChannels) {
    const fs::path dir = test::tempDir();
    for (AlphaMode mode : {AlphaMode::Keep, AlphaMode::Drop, AlphaMode::Separate}) {
        Project p;
        setAlphaMode(p.bake, mode);
        saveProject(dir / "alpha.json", p);
        const Project q = loadProject(dir / "alpha.json");
        EXPECT_EQ(alphaMode(q.bake), mode);
        EXPECT_EQ(projectToJson(q), projectToJson(p));
    }
    nlohmann::json j = projectToJson(Project{});
    EXPECT_EQ(j["bake"]["alpha"], "keep");
    j["bake"]["alpha"] = "separate";
    j["bake"]["channel_mode"] = "per-channel";
    writeText(dir / "per-channel.json", j.dump());
    const std::string e = errorOf(dir / "per-channel.json");
    EXPECT_NE(e.find("per-channel.json"), std::string::npos) << e;
    EXPECT_NE(e.find("'bake.alpha' separate needs 'bake.channel_mode' joint-rgba"), std::string::npos) << e;
    j["bake"]["channel_mode"] = "joint-rgba";
    j["bake"]["alpha"] = "apart";
    writeText(dir / "bad-name.json", j.dump());
    EXPECT_NE(errorOf(dir / "bad-name.json").find("apart"), std::string::npos);
}

TEST(Project, BasisCodingRoundTripsAndABadNameIsAnError) {
    const fs::path dir = test::tempDir();
    for (bool transform : {false, true}) {
        Project p;
        p.rdBudget.mode = RdBudgetMode::Bytes;
        p.rdBudget.transformBasis = transform;
        saveProject(dir / "coding.json", p);
        EXPECT_EQ(loadProject(dir / "coding.json").rdBudget.transformBasis, transform);
    }
    nlohmann::json j = projectToJson(Project{});
    j["bake"]["rate_distortion"] = {{"mode", "bytes"}, {"basis_coding", "wavelet"}};
    writeText(dir / "bad-coding.json", j.dump());
    const std::string e = errorOf(dir / "bad-coding.json");
    EXPECT_NE(e.find("bad-coding.json"), std::string::npos) << e;
    EXPECT_NE(e.find("'bake.rate_distortion.basis_coding' is 'wavelet'"), std::string::npos) << e;
}
