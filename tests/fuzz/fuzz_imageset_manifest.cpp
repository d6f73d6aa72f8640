// Image-set manifests (loadImageSet): the input is manifest.json in a folder holding a.png and
// view_0000.png .. view_0003.png (4 x 4 RGBA), so valid manifests get as far as reading images.
#include "FuzzSupport.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"

#include <cstdio>

namespace {
const std::filesystem::path& setDir() {
    static const std::filesystem::path dir = [] {
        std::filesystem::path d = eigenpack::fuzz::scratchDir() / "set";
        std::filesystem::create_directories(d);
        eigenpack::ImageRGBA im(4, 4);
        for (size_t i = 0; i < im.rgba.size(); ++i)
            im.rgba[i] = float(i % 5) / 4.0f;
        eigenpack::writePng(d / "a.png", im);
        for (int v = 0; v < 4; ++v) {
            char name[32];
            std::snprintf(name, sizeof(name), "view_%04d.png", v);
            eigenpack::writePng(d / name, im);
        }
        return d;
    }();
    return dir;
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    const std::filesystem::path& dir = setDir();
    writeFile(dir / "manifest.json", data, size);
    expectErrorsOnly([&] { (void)eigenpack::loadImageSet(dir); });
    return 0;
}
