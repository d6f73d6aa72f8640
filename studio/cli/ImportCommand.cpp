// eigenpack import DIR -o SETDIR (--layout FILE | --grid AZxEL [--hemisphere] | --turntable N):
// renders made elsewhere (a folder of .png / .exr) become an image set (manifest.json + images)
// that `eigenpack bake SETDIR -o PACK` bakes. Without a layout file the images are taken in
// natural name order (ImageFolderImport.h).
#include "Commands.h"
#include "Progress.h"
#include "eigenpack/io/ImageFolderImport.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/player/Error.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

struct ImportOptions {
    std::string dir;
    std::string out;
    std::string layout;
    std::string grid; // "AZxEL"
    int turntable = 0;
    bool hemisphere = false;
    float maxElevation = 80;
    float fov = 30;
    bool reverse = false;
};

void runImport(const ImportOptions& o) {
    const int given = int(!o.layout.empty()) + int(!o.grid.empty()) + int(o.turntable != 0);
    if (given != 1) throw Error("import: give exactly one of --layout FILE, --grid AZxEL or --turntable N");
    ImportLayout layout;
    layout.fovYDeg = o.fov;
    layout.reverse = o.reverse;
    if (!o.layout.empty()) {
        layout.kind = ImportLayout::Kind::LayoutFile;
        layout.layoutFile = o.layout;
    } else if (!o.grid.empty()) {
        layout.kind = ImportLayout::Kind::Grid;
        const size_t x = o.grid.find_first_of("xX");
        try {
            size_t used = 0;
            if (x == std::string::npos) throw std::invalid_argument("no x");
            layout.azimuthCount = std::stoi(o.grid.substr(0, x), &used);
            if (used != x) throw std::invalid_argument("junk");
            layout.elevationCount = std::stoi(o.grid.substr(x + 1), &used);
            if (used != o.grid.size() - x - 1) throw std::invalid_argument("junk");
        } catch (const std::exception&) {
            throw Error("import: --grid '" + o.grid + "' must be AZxEL, e.g. 36x5");
        }
        layout.hemisphere = o.hemisphere;
        layout.maxElevationDeg = o.maxElevation;
    } else {
        layout.kind = ImportLayout::Kind::Turntable;
        layout.azimuthCount = o.turntable;
    }
    if (layout.kind != ImportLayout::Kind::LayoutFile &&
        (layout.azimuthCount < 1 || layout.elevationCount < 1))
        throw Error("import: view counts must be at least 1");

    std::unique_ptr<Progress> bar;
    auto step = [&](const char* label) {
        return [&bar, label](int done, int total) {
            if (!bar) bar = std::make_unique<Progress>(label, total);
            bar->update(done);
        };
    };
    ImageSet set = importImages(o.dir, layout, step("read"));
    if (bar) bar->finish();
    bar.reset();
    saveImageSet(o.out, set, {}, step("write"));
    if (bar) bar->finish();
    const ViewSetSettings& s = set.viewSet.settings();
    std::printf("imported %d views of %d x %d from %s\n", set.size(), set.width(), set.height(),
                o.dir.c_str());
    if (set.viewSet.isGrid())
        std::printf("         %d azimuth x %d elevation%s, elevations %s, fov %.0f deg\n", s.azimuthCount,
                    s.elevationCount, s.hemisphere ? " (hemisphere)" : "",
                    s.elevationCount == 1 ? "0"
                                          : (std::to_string(int(s.hemisphere ? 0 : -s.maxElevationDeg)) +
                                             ".." + std::to_string(int(s.maxElevationDeg)) + " deg")
                                                .c_str(),
                    double(s.fovYDeg));
    std::printf("wrote    %s/manifest.json (+ EXR + PNG); next: eigenpack bake %s -o PACK.epk\n",
                o.out.c_str(), o.out.c_str());
}

} // namespace

void addImportCommand(CLI::App& app) {
    auto o = std::make_shared<ImportOptions>();
    CLI::App* cmd =
        app.add_subcommand("import", "Turn a folder of renders (.png / .exr) into an image set to bake");
    cmd->add_option("dir", o->dir, "Folder of images (taken in natural name order unless --layout)")
        ->required()
        ->check(CLI::ExistingDirectory);
    cmd->add_option("-o,--out", o->out, "Image-set folder to write (manifest.json + images)")->required();
    cmd->add_option("--layout", o->layout,
                    "Layout JSON (docs/image-sets.md): a grid with a file pattern, or a view list")
        ->check(CLI::ExistingFile);
    cmd->add_option("--grid", o->grid, "AZxEL: AZ views around at each of EL elevations, lowest row first");
    cmd->add_option("--turntable", o->turntable, "N views around at elevation 0");
    cmd->add_flag("--hemisphere", o->hemisphere,
                  "--grid rows span [0, max-elevation] instead of [-max, +max]");
    cmd->add_option("--max-elevation", o->maxElevation, "--grid: the highest row's elevation (degrees)")
        ->capture_default_str();
    cmd->add_option("--fov", o->fov, "The renders' vertical field of view (degrees)")->capture_default_str();
    cmd->add_flag(
        "--reverse", o->reverse,
        "The files turn the other way round (file k shows azimuth -k * 360/N: object turned, not camera)");
    cmd->callback([o] { runImport(*o); });
}

} // namespace eigenpack::cli
