// Import layout files (importImageFolder): the input is the layout JSON; the folder holds
// img_0000.png .. img_0003.png (4 x 4 RGBA), so valid grids and lists get as far as reading images.
#include "FuzzSupport.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"

#include <cstdio>

namespace {
const std::filesystem::path& imageDir() {
    static const std::filesystem::path dir = [] {
        std::filesystem::path d = eigenpack::fuzz::scratchDir() / "images";
        std::filesystem::create_directories(d);
        eigenpack::ImageRGBA im(4, 4);
        for (size_t i = 0; i < im.rgba.size(); ++i)
            im.rgba[i] = float(i % 3) / 2.0f;
        for (int v = 0; v < 4; ++v) {
            char name[32];
            std::snprintf(name, sizeof(name), "img_%04d.png", v);
            eigenpack::writePng(d / name, im);
        }
        return d;
    }();
    return dir;
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    const std::filesystem::path& dir = imageDir();
    const std::filesystem::path layout = scratchDir() / "layout.json";
    writeFile(layout, data, size);
    expectErrorsOnly([&] { (void)eigenpack::importImageFolder(dir, layout); });
    return 0;
}
