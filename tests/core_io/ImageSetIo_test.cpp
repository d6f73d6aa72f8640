#include "TestSupport.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>

using namespace eigenpack;
namespace fs = std::filesystem;
using nlohmann::json;

using eigenpack::test::expectErrorContaining;

namespace {

ViewSetSettings smallGrid() {
    ViewSetSettings s;
    s.azimuthCount = 6;
    s.elevationCount = 3;
    s.maxElevationDeg = 60;
    return s;
}

ImageSet randomSet(const ViewSet& vs, int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    ImageSet set;
    set.viewSet = vs;
    for (int v = 0; v < vs.size(); ++v) {
        ImageRGBA im(w, h);
        for (size_t p = 0; p < im.pixelCount(); ++p) {
            float a = u(rng);
            for (int c = 0; c < 3; ++c)
                im.rgba[p * 4 + size_t(c)] = u(rng) * a;
            im.rgba[p * 4 + 3] = a;
        }
        set.images.push_back(std::move(im));
    }
    return set;
}

ImageRGBA solid(int w, int h, float r, float g, float b, float a = 1.0f) {
    ImageRGBA im(w, h);
    for (size_t p = 0; p < im.pixelCount(); ++p) {
        im.rgba[p * 4 + 0] = r;
        im.rgba[p * 4 + 1] = g;
        im.rgba[p * 4 + 2] = b;
        im.rgba[p * 4 + 3] = a;
    }
    return im;
}

// A colour per view that survives 8-bit sRGB: codes k/255 decoded.
std::array<float, 3> viewColour(int v) {
    auto dec = [](int code) {
        float s = float(code) / 255.0f;
        return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
    };
    return {dec(20 + 37 * v % 230), dec(200 - 11 * v % 190), dec(v * 13 % 256)};
}

void writeText(const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary);
    out << text;
}

json readJson(const fs::path& p) {
    std::ifstream in(p);
    return json::parse(in);
}

void expectSameViews(const ViewSet& a, const ViewSet& b) {
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.isGrid(), b.isGrid());
    EXPECT_EQ(a.settings().azimuthCount, b.settings().azimuthCount);
    EXPECT_EQ(a.settings().elevationCount, b.settings().elevationCount);
    for (int i = 0; i < a.size(); ++i) {
        EXPECT_NEAR(a[i].azimuthDeg, b[i].azimuthDeg, 1e-4f);
        EXPECT_NEAR(a[i].elevationDeg, b[i].elevationDeg, 1e-4f);
    }
}

// A small saved set to break in the error tests.
fs::path savedSet(const fs::path& dir, ImageSetWriteOptions options = {}) {
    saveImageSet(dir, randomSet(ViewSet(smallGrid()), 16, 12, 9), options);
    return dir;
}

void editManifest(const fs::path& dir, const std::function<void(json&)>& edit) {
    json m = readJson(dir / "manifest.json");
    edit(m);
    writeText(dir / "manifest.json", m.dump());
}

} // namespace

TEST(ImageSetIo, SaveLoadRoundTripKeepsViewsAndHalfPrecision) {
    fs::path dir = test::tempDir() / "set";
    ImageSet in = randomSet(ViewSet(smallGrid()), 16, 12, 1);
    std::vector<std::pair<int, int>> calls;
    saveImageSet(dir, in, {}, [&](int done, int total) { calls.emplace_back(done, total); });
    ASSERT_FALSE(calls.empty());
    EXPECT_EQ(calls.back(), std::make_pair(18, 18));
    for (size_t i = 1; i < calls.size(); ++i)
        EXPECT_GE(calls[i].first, calls[i - 1].first);

    calls.clear();
    ImageSet out = loadImageSet(dir, [&](int done, int total) { calls.emplace_back(done, total); });
    EXPECT_EQ(calls.back(), std::make_pair(18, 18));
    expectSameViews(in.viewSet, out.viewSet);
    EXPECT_EQ(out.viewSet.settings().maxElevationDeg, 60.0f);
    ASSERT_EQ(out.size(), 18);
    EXPECT_EQ(out.width(), 16);
    EXPECT_EQ(out.height(), 12);
    for (int v = 0; v < 18; ++v)
        for (size_t i = 0; i < in.images[size_t(v)].rgba.size(); ++i) {
            float a = in.images[size_t(v)].rgba[i], b = out.images[size_t(v)].rgba[i];
            ASSERT_NEAR(b, a, 1e-3f * a + 1e-7f)
                << "view " << v << " value " << i; // from the EXR, not the PNG
        }
}

TEST(ImageSetIo, ManifestIsCompleteAndNoTemporaryFilesRemain) {
    fs::path dir = test::tempDir() / "set";
    ImageSet in = randomSet(ViewSet(smallGrid()), 16, 12, 2);
    saveImageSet(dir, in);
    saveImageSet(dir, in); // over an existing set, too
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        names.insert(e.path().filename().string());
    EXPECT_EQ(names.size(), size_t(2 * 18 + 1));
    for (int v = 0; v < 18; ++v) {
        char base[32];
        std::snprintf(base, sizeof base, "view_%04d", v);
        EXPECT_TRUE(names.count(std::string(base) + ".exr")) << base;
        EXPECT_TRUE(names.count(std::string(base) + ".png")) << base;
    }
    ASSERT_TRUE(names.count("manifest.json"));
    json m = readJson(dir / "manifest.json");
    EXPECT_EQ(m["format"], "eigenpack-imageset");
    EXPECT_EQ(m["version"], 1);
    EXPECT_EQ(m["width"], 16);
    EXPECT_EQ(m["height"], 12);
    EXPECT_EQ(m["view_set"], in.viewSet.toJson());
    ASSERT_EQ(m["views"].size(), 18u);
    EXPECT_EQ(m["views"][7]["index"], 7);
    EXPECT_EQ(m["views"][7]["exr"], "view_0007.exr");
    EXPECT_EQ(m["views"][7]["png"], "view_0007.png");
    EXPECT_NEAR(m["views"][7]["azimuth_deg"].get<float>(), in.viewSet[7].azimuthDeg, 1e-5f);
    EXPECT_NEAR(m["views"][7]["elevation_deg"].get<float>(), in.viewSet[7].elevationDeg, 1e-5f);
    EXPECT_TRUE(m.contains("created_by"));
}

// A save that fails (or is killed: tests/cli/kill_mid_write.sh) leaves the previous set complete:
// the new one is staged beside the folder and swapped in only once whole.
TEST(ImageSetIo, AFailedSaveLeavesThePreviousSetIntact) {
    fs::path dir = test::tempDir() / "set";
    ImageSet in = randomSet(ViewSet(smallGrid()), 16, 12, 3);
    saveImageSet(dir, in);
    writeFileAtomic(dir / "notes.txt", std::string_view("kept"));
    const ImageSet before = loadImageSet(dir);
    ImageSet other = randomSet(ViewSet(smallGrid()), 16, 12, 4);
    other.images[11].rgba[5] = std::nanf("");
    EXPECT_THROW(saveImageSet(dir, other), Error);
    const ImageSet after = loadImageSet(dir);
    ASSERT_EQ(after.size(), before.size());
    for (int i = 0; i < after.size(); ++i)
        EXPECT_EQ(after.images[size_t(i)].rgba, before.images[size_t(i)].rgba) << "view " << i;
    for (const auto& e : fs::directory_iterator(dir.parent_path()))
        EXPECT_EQ(e.path().filename().string().find(".saving"), std::string::npos) << e.path();
    // A save that succeeds replaces the set and keeps the folder's other files.
    other.images[11].rgba[5] = 0.5f;
    saveImageSet(dir, other);
    EXPECT_NE(loadImageSet(dir).images[0].rgba, before.images[0].rgba);
    EXPECT_TRUE(fs::exists(dir / "notes.txt"));
    for (const auto& e : fs::directory_iterator(dir.parent_path()))
        EXPECT_EQ(e.path().filename().string().find(".saving"), std::string::npos) << e.path();

    // Cancelling from the progress callback: same outcome, and the work stops early.
    in.images[11].rgba[5] = 0.5f;
    fs::path cancelled = test::tempDir() / "cancelled";
    struct Cancel {};
    EXPECT_THROW(saveImageSet(cancelled, in, {},
                              [](int done, int) {
                                  if (done >= 3) throw Cancel{};
                              }),
                 Cancel);
    EXPECT_FALSE(fs::exists(cancelled / "manifest.json"));
    EXPECT_FALSE(fs::exists(cancelled / "view_0017.exr"));
}

TEST(ImageSetIo, PngOnlySetsLoadFromPngAndMissingExrFallsBackToPng) {
    fs::path dir = test::tempDir();
    ImageSet in = randomSet(ViewSet(smallGrid()), 16, 12, 4);
    saveImageSet(dir / "png", in, {.exr = false, .png = true});
    EXPECT_FALSE(fs::exists(dir / "png" / "view_0000.exr"));
    EXPECT_FALSE(readJson(dir / "png" / "manifest.json")["views"][0].contains("exr"));
    ImageSet out = loadImageSet(dir / "png");
    ASSERT_EQ(out.size(), 18);
    for (size_t i = 0; i < in.images[3].rgba.size(); i += 4)
        EXPECT_NEAR(out.images[3].rgba[i + 3], in.images[3].rgba[i + 3], 0.5f / 255.0f + 1e-6f);

    saveImageSet(dir / "both", in);
    fs::remove(dir / "both" / "view_0005.exr");
    out = loadImageSet(dir / "both");
    float maxErr5 = 0, maxErr6 = 0;
    for (size_t i = 0; i < in.images[5].rgba.size(); ++i) {
        maxErr5 = std::max(maxErr5, std::fabs(out.images[5].rgba[i] - in.images[5].rgba[i]));
        maxErr6 = std::max(maxErr6, std::fabs(out.images[6].rgba[i] - in.images[6].rgba[i]));
    }
    EXPECT_GT(maxErr5, 1e-3f); // view 5 came from its 8-bit PNG
    EXPECT_LT(maxErr5, 0.02f);
    EXPECT_LT(maxErr6, 1e-3f); // view 6 from its EXR
}

TEST(ImageSetIo, ScatteredViewSetsRoundTrip) {
    fs::path dir = test::tempDir();
    ViewSet vs(ViewSetSettings{}, {{10, 5}, {200, -30}, {359, 89}});
    ImageSet in = randomSet(vs, 5, 7, 5);
    saveImageSet(dir, in, {.exr = true, .png = false});
    ImageSet out = loadImageSet(dir);
    expectSameViews(vs, out.viewSet);
    EXPECT_FALSE(out.viewSet.isGrid());
    EXPECT_EQ(out.width(), 5);
    EXPECT_EQ(out.height(), 7);
}

TEST(ImageSetIo, SavingABadSetThrows) {
    fs::path dir = test::tempDir();
    ImageSet in = randomSet(ViewSet(smallGrid()), 16, 12, 6);
    expectErrorContaining([&] { saveImageSet(dir / "a", in, {.exr = false, .png = false}); }, "a",
                          "switched off");
    ImageSet sizes = in;
    sizes.images[4] = ImageRGBA(16, 13);
    expectErrorContaining([&] { saveImageSet(dir / "b", sizes); }, "image 4 is 16x13", "image 0 is 16x12");
    ImageSet fewer = in;
    fewer.images.pop_back();
    expectErrorContaining([&] { saveImageSet(dir / "c", fewer); }, "17 images", "18 views");
    expectErrorContaining([&] { saveImageSet(dir / "d", ImageSet{}); }, "d", "no images");
}

TEST(ImageSetIo, ManifestErrorsNameTheManifestAndTheProblem) {
    fs::path root = test::tempDir();
    fs::create_directories(root / "empty");
    expectErrorContaining([&] { loadImageSet(root / "empty"); }, "manifest.json",
                          "missing image-set manifest");

    fs::path dir = savedSet(root / "set");
    writeText(dir / "manifest.json", "{\"format\": \"eigenpack-imageset\", ");
    expectErrorContaining([&] { loadImageSet(dir); }, "manifest.json", "malformed JSON");

    savedSet(dir);
    editManifest(dir, [](json& m) { m["format"] = "something-else"; });
    expectErrorContaining([&] { loadImageSet(dir); }, "manifest.json", "not an image-set manifest");

    savedSet(dir);
    editManifest(dir, [](json& m) { m["version"] = 2; });
    expectErrorContaining([&] { loadImageSet(dir); }, "manifest.json", "unsupported image-set version 2");

    savedSet(dir);
    editManifest(dir, [](json& m) { m["views"].erase(3); });
    expectErrorContaining([&] { loadImageSet(dir); }, "lists 17 images", "18 views");

    savedSet(dir);
    editManifest(dir, [](json& m) { m["view_set"]["azimuth_count"] = -2; });
    expectErrorContaining([&] { loadImageSet(dir); }, "manifest.json", "view_set");

    savedSet(dir);
    editManifest(dir, [](json& m) { m["views"][2]["exr"] = "../elsewhere.exr"; });
    expectErrorContaining([&] { loadImageSet(dir); }, "manifest.json", "plain file name");
}

TEST(ImageSetIo, ImageErrorsNameTheImage) {
    fs::path dir = test::tempDir() / "set";
    savedSet(dir);
    fs::remove(dir / "view_0004.exr");
    fs::remove(dir / "view_0004.png");
    expectErrorContaining([&] { loadImageSet(dir); }, "view_0004.exr", "missing");

    savedSet(dir);
    writeExr(dir / "view_0009.exr", ImageRGBA(16, 11));
    expectErrorContaining([&] { loadImageSet(dir); }, "view_0009.exr",
                          "16x11 but the manifest's size is 16x12");

    savedSet(dir);
    editManifest(dir, [](json& m) { m["width"] = 15; });
    expectErrorContaining([&] { loadImageSet(dir); }, "view_0000.exr",
                          "16x12 but the manifest's size is 15x12");

    savedSet(dir);
    writeText(dir / "view_0013.exr", "not an exr at all");
    expectErrorContaining([&] { loadImageSet(dir); }, "view_0013.exr", "not an OpenEXR file");

    savedSet(dir, {.exr = false, .png = true});
    std::ifstream in(dir / "view_0002.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    writeText(dir / "view_0002.png", bytes.substr(0, bytes.size() / 2));
    expectErrorContaining([&] { loadImageSet(dir); }, "view_0002.png", "corrupt");
}

TEST(ImageSetIo, ImportsAGridFolderByPattern) {
    fs::path dir = test::tempDir();
    ViewSetSettings s = smallGrid();
    s.azimuthCount = 3;
    s.elevationCount = 2;
    s.hemisphere = true;
    for (int v = 0; v < 6; ++v) {
        auto c = viewColour(v);
        char name[32];
        std::snprintf(name, sizeof name, "img_%04d.png", v + 1);
        writePng(dir / name, solid(8, 6, c[0], c[1], c[2]));
    }
    writeText(dir / "other.png", ""); // not matching the pattern: ignored
    json layout = {
        {"grid",
         {{"azimuth_count", 3}, {"elevation_count", 2}, {"hemisphere", true}, {"max_elevation_deg", 60}}},
        {"pattern", "img_%04d.png"},
        {"first_index", 1}};
    writeText(dir / "layout.json", layout.dump());
    ImageSet set = importImageFolder(dir, dir / "layout.json");
    expectSameViews(ViewSet(s), set.viewSet);
    EXPECT_TRUE(set.viewSet.isGrid());
    EXPECT_EQ(set.viewSet.settings().hemisphere, true);
    ASSERT_EQ(set.size(), 6);
    for (int v = 0; v < 6; ++v) {
        auto c = viewColour(v);
        const float* p = set.images[size_t(v)].pixel(3, 2);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(p[k], c[size_t(k)], 1e-6f) << v;
        EXPECT_EQ(p[3], 1.0f);
    }
}

TEST(ImageSetIo, ImportsScatteredViewsFromAList) {
    fs::path dir = test::tempDir();
    writePng(dir / "front.png", solid(4, 4, 1, 0, 0));
    writeExr(dir / "top.exr", solid(4, 4, 0, 0.5f, 0, 0.5f));
    json layout = {{"views",
                    {{{"file", "front.png"}, {"azimuth_deg", 0}, {"elevation_deg", 0}},
                     {{"file", "top.exr"}, {"azimuth_deg", 90}, {"elevation_deg", 75}}}},
                   {"settings", {{"fov_y_deg", 40}}}};
    writeText(dir / "layout.json", layout.dump());
    ImageSet set = importImageFolder(dir, dir / "layout.json");
    ASSERT_EQ(set.size(), 2);
    EXPECT_FALSE(set.viewSet.isGrid());
    EXPECT_FLOAT_EQ(set.viewSet[1].azimuthDeg, 90.0f);
    EXPECT_FLOAT_EQ(set.viewSet[1].elevationDeg, 75.0f);
    EXPECT_FLOAT_EQ(set.viewSet.settings().fovYDeg, 40.0f);
    EXPECT_EQ(set.images[0].pixel(1, 1)[0], 1.0f);
    EXPECT_EQ(set.images[1].pixel(1, 1)[1], 0.5f);
    EXPECT_EQ(set.images[1].pixel(1, 1)[3], 0.5f);
}

TEST(ImageSetIo, LayoutErrorsNameTheFileAndTheProblem) {
    fs::path dir = test::tempDir();
    for (int v = 0; v < 4; ++v)
        writePng(dir / std::string("r").append(std::to_string(v)).append(".png"),
                 solid(4, 3, 0.2f, 0.2f, 0.2f));
    auto layoutWith = [&](const std::string& text) {
        writeText(dir / "layout.json", text);
        return dir / "layout.json";
    };
    auto grid = [](int az, int el, const std::string& pattern) {
        return json{{"grid", {{"azimuth_count", az}, {"elevation_count", el}}}, {"pattern", pattern}}.dump();
    };

    expectErrorContaining([&] { importImageFolder(dir, dir / "none.json"); }, "none.json",
                          "missing layout file");
    expectErrorContaining([&] { importImageFolder(dir, layoutWith("{\"grid\": ")); }, "layout.json",
                          "malformed JSON");
    expectErrorContaining([&] { importImageFolder(dir, layoutWith("{}")); }, "layout.json", "either");
    expectErrorContaining([&] { importImageFolder(dir / "nope", layoutWith(grid(2, 2, "r%d.png"))); }, "nope",
                          "folder not found");
    // Fewer files than views: the first missing one is named.
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(5, 1, "r%d.png"))); }, "r4.png",
                          "image for view 4 not found");
    // More matching files than views.
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(3, 1, "r%d.png"))); },
                          "has 4 images matching the pattern", "grid has 3 views");
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(2, 2, "r%s.png"))); }, "layout.json",
                          "bad file pattern");
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(2, 2, "r.png"))); }, "layout.json",
                          "no %d conversion");
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(0, 2, "r%d.png"))); }, "layout.json",
                          "azimuth count");
    expectErrorContaining(
        [&] {
            importImageFolder(dir, layoutWith(R"({"grid": {"azimuth_count": 2, "elevation_count": 2}})"));
        },
        "layout.json", "missing 'pattern'");
    expectErrorContaining(
        [&] { importImageFolder(dir, layoutWith(R"({"views": [{"file": "r0.png", "azimuth_deg": 1}]})")); },
        "layout.json", "views[0]: missing 'elevation_deg'");
    expectErrorContaining(
        [&] {
            importImageFolder(
                dir, layoutWith(R"({"views": [{"file": "r9.png", "azimuth_deg": 1, "elevation_deg": 0}]})"));
        },
        "r9.png", "not found");

    // Images of different sizes.
    writePng(dir / "r2.png", solid(5, 3, 0.2f, 0.2f, 0.2f));
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(2, 2, "r%d.png"))); }, "r2.png",
                          "5x3 but the first image (r0.png) is 4x3");
    // A corrupt one.
    writeText(dir / "r3.png", "\x89PNG\r\n\x1a\n garbage");
    writePng(dir / "r2.png", solid(4, 3, 0.2f, 0.2f, 0.2f));
    expectErrorContaining([&] { importImageFolder(dir, layoutWith(grid(2, 2, "r%d.png"))); }, "r3.png",
                          "corrupt");
}

TEST(ImageSetIo, ContactSheetPutsEachViewInItsTile) {
    ViewSetSettings s = smallGrid();
    s.azimuthCount = 7;
    s.elevationCount = 1;
    ImageSet set;
    set.viewSet = ViewSet(s);
    for (int v = 0; v < 7; ++v) {
        auto c = viewColour(v);
        // View 6 is half transparent: it must show over the tile background.
        float a = v == 6 ? 0.5f : 1.0f;
        set.images.push_back(solid(16, 12, c[0] * a, c[1] * a, c[2] * a, a));
    }
    const std::vector<int> chosen{6, 1, 4, 0, 2};
    const int cols = 3, tw = 8, th = 6, gap = kContactSheetGap;
    ImageRGBA sheet = contactSheet(set, chosen, cols, tw);
    ASSERT_EQ(sheet.width, gap + cols * (tw + gap));
    ASSERT_EQ(sheet.height, gap + 2 * (th + gap));

    std::vector<int> owner(sheet.pixelCount(), -1);
    for (size_t k = 0; k < chosen.size(); ++k) {
        int x0 = gap + int(k % cols) * (tw + gap), y0 = gap + int(k / cols) * (th + gap);
        int v = chosen[k];
        auto c = viewColour(v);
        float a = v == 6 ? 0.5f : 1.0f;
        for (int y = y0; y < y0 + th; ++y)
            for (int x = x0; x < x0 + tw; ++x) {
                owner[size_t(y) * size_t(sheet.width) + size_t(x)] = v;
                const float* p = sheet.pixel(x, y);
                for (int ch = 0; ch < 3; ++ch)
                    ASSERT_NEAR(p[ch], c[size_t(ch)] * a + (1 - a) * kContactSheetTile, 1e-5f)
                        << "tile " << k << " at " << x << "," << y;
                ASSERT_EQ(p[3], 1.0f);
            }
    }
    // Everything else (gaps, border, the unused sixth tile) is background.
    for (size_t i = 0; i < owner.size(); ++i)
        if (owner[i] < 0) {
            for (int ch = 0; ch < 3; ++ch)
                ASSERT_EQ(sheet.rgba[i * 4 + size_t(ch)], kContactSheetBackground) << i;
            ASSERT_EQ(sheet.rgba[i * 4 + 3], 1.0f);
        }

    // No indices: all views; fewer views than columns: one row only as wide as needed.
    ImageRGBA all = contactSheet(set, {}, 10, 4);
    EXPECT_EQ(all.width, gap + 7 * (4 + gap));
    EXPECT_EQ(all.height, gap + 3 + gap);
}

TEST(ImageSetIo, ContactSheetRejectsBadArguments) {
    ImageSet set = randomSet(ViewSet(smallGrid()), 4, 4, 7);
    expectErrorContaining([&] { contactSheet(set, {0, 18}, 3, 8); }, "view 18", "out of range");
    expectErrorContaining([&] { contactSheet(set, {0}, 0, 8); }, "contact sheet", "columns");
    expectErrorContaining([&] { contactSheet(set, {0}, 2, 0); }, "contact sheet", "thumbnail width");
    expectErrorContaining([&] { contactSheet(ImageSet{}, {}, 2, 8); }, "contact sheet", "empty");
}

// Regressions (../shared/repro/json): image-set manifests and layout files with floats where
// integers are expected, or view grids of 10^10 views, fail naming the file (before: undefined
// behaviour in get<int> / get<long>, or a 600 GB reservation and std::bad_alloc).
TEST(ImageSetIo, ReproManifestsAndLayoutsWithBadIntegersNameTheFile) {
    const fs::path dir = test::tempDir();
    int checked = 0;
    for (auto [name, expected] :
         {std::pair{"manifest_width_1e20.manifest.json", "'width' must be an integer, got 1e+20"},
          std::pair{"manifest_views_1e10.manifest.json", "views exceed the limit"}}) {
        const fs::path repro = test::reproFile(std::string("json/") + name);
        if (repro.empty()) continue;
        ++checked;
        const fs::path set = dir / name;
        fs::create_directories(set);
        fs::copy_file(repro, set / "manifest.json");
        const std::string e = test::underMemoryLimit(size_t(2) << 30, [&] { loadImageSet(set); });
        EXPECT_NE(e.find((set / "manifest.json").string() + ": "), std::string::npos) << name << ": " << e;
        EXPECT_NE(e.find(expected), std::string::npos) << name << ": " << e;
    }
    for (auto [name, expected] :
         {std::pair{"layout_first_index_1e30.layout.json", "'first_index' must be an integer, got 1e+30"},
          std::pair{"layout_grid_views_1e10.layout.json", "views exceed the limit"}}) {
        const fs::path layout = test::reproFile(std::string("json/") + name);
        if (layout.empty()) continue;
        ++checked;
        const std::string e =
            test::underMemoryLimit(size_t(2) << 30, [&] { importImageFolder(dir, layout); });
        EXPECT_NE(e.find(layout.string() + ": "), std::string::npos) << name << ": " << e;
        EXPECT_NE(e.find(expected), std::string::npos) << name << ": " << e;
    }
    EXPECT_EQ(checked, 4) << "../shared/repro is absent";
}
