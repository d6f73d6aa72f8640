// web_reference PACK OUTDIR CASE...: the native CPU reference images the browser test compares the
// web player against. Each CASE is "view:N" (a stored view) or "dir:AZ:EL:bilinear|nearest" (a
// camera direction between stored views). Reconstructed by the player library's float reference
// (reconstructView / reconstructFromScores over the fp32 PackModel) with the blend weights of
// ViewBlend, the same functions PlayerPack uses; written as raw RGBA8 (round(clamp(v, 0, 1) *
// 255), top row first) to OUTDIR/case-I.rgba, and OUTDIR/spec.json lists them for the page.
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/player/ViewBlend.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace eigenpack;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> parts;
    std::stringstream in(s);
    for (std::string p; std::getline(in, p, sep);)
        parts.push_back(p);
    return parts;
}

void writeRgba8(const fs::path& path, const ImageRGBA& image) {
    std::vector<unsigned char> bytes(image.rgba.size());
    for (size_t i = 0; i < bytes.size(); ++i)
        bytes[i] = static_cast<unsigned char>(int(std::clamp(image.rgba[i], 0.0f, 1.0f) * 255.0f + 0.5f));
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    if (!out) throw Error(path, "write failed");
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: web_reference PACK OUTDIR view:N|dir:AZ:EL:bilinear|nearest ...\n");
        return 2;
    }
    try {
        const PackModel model = readPack(argv[1]);
        const fs::path outDir = argv[2];
        fs::create_directories(outDir);
        const auto grid = detectViewGrid(model.viewAzEl);
        std::ostringstream spec;
        spec << "{\"tolerance\": 2, \"cases\": [";
        for (int i = 3; i < argc; ++i) {
            const std::vector<std::string> p = split(argv[i], ':');
            ImageRGBA image;
            const std::string file = "case-" + std::to_string(i - 3) + ".rgba";
            spec << (i > 3 ? ", " : "") << "{\"name\": \"" << argv[i] << "\", \"reference\": \"" << file
                 << "\"";
            if (p.size() == 2 && p[0] == "view") {
                const int view = std::stoi(p[1]);
                reconstructView(model, view, image);
                spec << ", \"view\": " << view;
            } else if (p.size() == 4 && p[0] == "dir" && (p[3] == "bilinear" || p[3] == "nearest")) {
                const float az = std::stof(p[1]), el = std::stof(p[2]);
                const SurroundingViews around = p[3] == "nearest" ? nearestView(model.viewAzEl, az, el)
                                                : grid            ? surroundingOnGrid(*grid, az, el)
                                                       : surroundingScattered(model.viewAzEl, az, el);
                reconstructFromScores(model, interpolateScores(model, around), image);
                spec << ", \"azimuth\": " << az << ", \"elevation\": " << el << ", \"blend\": \"" << p[3]
                     << "\"";
            } else {
                throw Error(std::string("bad case '") + argv[i] + "' (view:N or dir:AZ:EL:bilinear|nearest)");
            }
            spec << "}";
            writeRgba8(outDir / file, image);
        }
        spec << "]}\n";
        std::ofstream(outDir / "spec.json") << spec.str();
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "web_reference: error: %s\n", e.what());
        return 1;
    }
}
