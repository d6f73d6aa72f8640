// Importing a folder of images without a layout file: natural name order, grid / turntable view
// sets, --reverse, and the errors.
#include "TestSupport.h"
#include "eigenpack/io/ImageFolderImport.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <fstream>
#include <gtest/gtest.h>

using namespace eigenpack;
namespace fs = std::filesystem;
using eigenpack::test::expectErrorContaining;

namespace {

// Image k: 4 x 3 with red = k / 255 everywhere, so the view an image went to is readable.
ImageRGBA tagged(int k, int w = 4, int h = 3) {
    ImageRGBA img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 4; ++c)
                img.pixel(x, y)[c] = c == 0 ? float(k + 1) / 16.0f : c == 3 ? 1.0f : 0.25f;
    return img;
}

// Which of the tagged images `img` is (PNG rounds the values; the tags are far apart).
int tagOf(const ImageRGBA& img) {
    const float* p = img.pixel(1, 1);
    const float alpha = p[3] > 0 ? p[3] : 1.0f;
    float best = 1e9f;
    int k = -1;
    for (int t = 0; t < 16; ++t) {
        ImageRGBA ref = tagged(t);
        float d = std::abs(ref.pixel(1, 1)[0] - p[0] / alpha);
        if (d < best) best = d, k = t;
    }
    return k;
}

std::string numbered(int n) {
    std::string s = "shot ";
    s += std::to_string(n);
    s += ".png";
    return s;
}

// Writes n images named "shot <k + 1>.png" (so name order and natural order differ past 9).
fs::path shots(const fs::path& dir, int n) {
    fs::create_directories(dir);
    for (int k = 0; k < n; ++k)
        writePng(dir / numbered(k + 1), tagged(k));
    return dir;
}

} // namespace

TEST(ImageFolderImport, NaturalOrderAndOtherFilesSkipped) {
    fs::path dir = shots(test::tempDir() / "in", 12);
    std::ofstream(dir / "notes.txt") << "not an image";
    std::vector<fs::path> files = listImageFiles(dir);
    ASSERT_EQ(files.size(), 12u);
    for (int k = 0; k < 12; ++k)
        EXPECT_EQ(files[size_t(k)].filename(), numbered(k + 1));
}

TEST(ImageFolderImport, TurntableAndGridFillViewsInViewOrder) {
    fs::path dir = shots(test::tempDir() / "in", 12);
    ImportLayout t;
    t.kind = ImportLayout::Kind::Turntable;
    t.azimuthCount = 12;
    ImageSet set = importImages(dir, t);
    ASSERT_EQ(set.size(), 12);
    EXPECT_TRUE(set.viewSet.isGrid());
    for (int i = 0; i < 12; ++i) {
        EXPECT_EQ(tagOf(set.images[size_t(i)]), i);
        EXPECT_NEAR(set.viewSet[i].azimuthDeg, 30.0f * float(i), 1e-4);
        EXPECT_NEAR(set.viewSet[i].elevationDeg, 0.0f, 1e-4);
    }

    ImportLayout g;
    g.kind = ImportLayout::Kind::Grid;
    g.azimuthCount = 4;
    g.elevationCount = 3;
    g.hemisphere = true;
    g.maxElevationDeg = 60;
    set = importImages(dir, g);
    for (int i = 0; i < 12; ++i) {
        EXPECT_EQ(tagOf(set.images[size_t(i)]), i);
        EXPECT_NEAR(set.viewSet[i].azimuthDeg, 90.0f * float(i % 4), 1e-4);
        EXPECT_NEAR(set.viewSet[i].elevationDeg, 30.0f * float(i / 4), 1e-4); // rows 0, 30, 60
    }

    // Reverse: file k shows azimuth -k * step, so view a holds file (n - a) % n of its row.
    g.reverse = true;
    set = importImages(dir, g);
    for (int i = 0; i < 12; ++i) {
        int row = i / 4, a = i % 4;
        EXPECT_EQ(tagOf(set.images[size_t(i)]), row * 4 + (4 - a) % 4) << "view " << i;
    }
}

TEST(ImageFolderImportErrors, CountSizeEmptyAndMissing) {
    fs::path root = test::tempDir();
    fs::path dir = shots(root / "in", 12);
    ImportLayout t;
    t.azimuthCount = 10;
    expectErrorContaining([&] { importImages(dir, t); },
                          {dir.string(), "has 12 images", "10 x 1 = 10 views"});
    t.azimuthCount = 0;
    expectErrorContaining([&] { importImages(dir, t); }, {dir.string(), "at least 1"});

    fs::create_directories(root / "empty");
    t.azimuthCount = 4;
    expectErrorContaining([&] { importImages(root / "empty", t); }, {"empty", "no .png or .exr images"});
    expectErrorContaining([&] { importImages(root / "nowhere", t); }, {"nowhere", "image folder not found"});

    fs::path mixed = shots(root / "mixed", 3);
    writePng(mixed / "shot 4.png", tagged(3, 5, 3));
    expectErrorContaining([&] { importImages(mixed, t); }, {"shot 4.png", "5 x 3", "shot 1.png is 4 x 3"});
    std::ofstream(mixed / "shot 4.png") << "broken";
    expectErrorContaining([&] { importImages(mixed, t); }, {"shot 4.png"});
}
