// metrics_tool REF.bin TEST.bin: prints the eigenpack metrics of two raw images as one JSON object
// {"mse", "psnr", "ssim_gaussian", "ssim_uniform7"} for tests/skimage/crosscheck.py.
//
// Raw image format (written by crosscheck.py, little-endian): uint32 width, uint32 height, then
// width * height * 4 float32, premultiplied RGBA, row-major, top row first.
#include "eigenpack/core/Metrics.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Image.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

eigenpack::ImageRGBA readRaw(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw eigenpack::Error(path, "cannot open raw image");
    }
    in.seekg(0, std::ios::end);
    std::vector<char> bytes(size_t(std::max<std::streamoff>(in.tellg(), 0)));
    in.seekg(0);
    if (!in.read(bytes.data(), std::streamsize(bytes.size()))) {
        throw eigenpack::Error(path, "cannot read raw image");
    }
    if (bytes.size() < 8) {
        throw eigenpack::Error(path, "raw image shorter than its 8-byte header");
    }
    std::uint32_t size[2];
    std::memcpy(size, bytes.data(), sizeof(size));
    const std::uint64_t floats = std::uint64_t(size[0]) * size[1] * 4;
    if (size[0] == 0 || size[1] == 0 || size[0] > 65536 || size[1] > 65536 ||
        bytes.size() != 8 + floats * sizeof(float)) {
        throw eigenpack::Error(path, "raw image size does not match its header " + std::to_string(size[0]) +
                                         "x" + std::to_string(size[1]));
    }
    eigenpack::ImageRGBA image{int(size[0]), int(size[1])};
    std::memcpy(image.rgba.data(), bytes.data() + 8, floats * sizeof(float));
    return image;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: metrics_tool REF.bin TEST.bin\n";
        return 2;
    }
    try {
        const eigenpack::ImageRGBA ref = readRaw(argv[1]);
        const eigenpack::ImageRGBA test = readRaw(argv[2]);
        nlohmann::json out;
        out["mse"] = eigenpack::mse(ref, test);
        out["psnr"] = eigenpack::psnr(ref, test); // JSON has no infinity: identical images give null
        out["ssim_gaussian"] = eigenpack::ssim(ref, test, eigenpack::SsimWindow::Gaussian11);
        out["ssim_uniform7"] = eigenpack::ssim(ref, test, eigenpack::SsimWindow::Uniform7);
        std::cout << out.dump() << "\n";
    } catch (const eigenpack::Error& e) {
        std::cerr << "metrics_tool: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
