// eigenpack render PROJECT [-o DIR]: ray-casts the project's view set and writes an image set.
#include "Commands.h"
#include "Progress.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/RayCaster.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

struct RenderOptions {
    std::string project;
    std::string out;
    bool noPng = false;
    bool noExr = false;
    int sheetViews = 36;
    std::string
        volume; // replaces the project's volume (a file or DICOM folder, relative to the working folder)
    std::string grid; // replaces volume.grid
    std::string up;   // replaces volume.up
};

void runRender(const RenderOptions& o) {
    Project project = loadProject(o.project);
    if (!o.volume.empty()) {
        project.volume.path = fs::absolute(o.volume);
        project.volume.phantomSize = 0;
        project.volume.window.reset(); // the project's window belongs to its own volume
    }
    if (!o.grid.empty()) project.volume.grid = o.grid;
    if (!o.up.empty()) {
        auto axis = upAxisFromName(o.up);
        if (!axis) throw Error("--up '" + o.up + "': expected +x, -x, +y, -y, +z or -z");
        project.volume.up = *axis;
    }
    Volume volume = loadProjectVolume(project);
    ViewSet viewSet = projectViewSet(project, volume);
    fs::path out = o.out.empty() ? fs::path("out") / project.name / "views" : fs::path(o.out);

    std::printf("project  %s (%s)\n", project.name.c_str(), o.project.c_str());
    std::printf("volume   %s  %d x %d x %d  %s\n", volume.name.c_str(), volume.dims[0], volume.dims[1],
                volume.dims[2], toString(volume.sourceType));
    std::printf("views    %d (%s) at %d x %d\n", viewSet.size(), describeViewSet(project.viewSet).c_str(),
                project.imageWidth, project.imageHeight);
    std::fflush(stdout);

    double rays = double(project.imageWidth) * project.imageHeight;
    Progress progress("render", viewSet.size(), "rays/s", rays);
    RenderStats total;
    RenderViewsControl control;
    control.progress = [&](int done, int) { progress.update(done); };
    control.stats = &total;
    const ImageSet set = renderViews(project, volume, viewSet, control);
    progress.finish();
    double renderSeconds = progress.seconds();

    fs::create_directories(out);
    ImageSetWriteOptions write;
    write.png = !o.noPng;
    write.exr = !o.noExr;
    Progress saving("write", viewSet.size());
    saveImageSet(out, set, write, [&](int done, int) { saving.update(done); });
    saving.finish();

    if (o.sheetViews > 0) {
        std::vector<int> picks;
        int n = std::min(o.sheetViews, set.size());
        for (int i = 0; i < n; ++i)
            picks.push_back(int(int64_t(i) * set.size() / n));
        int columns = int(std::ceil(std::sqrt(double(n))));
        writeImage(out / "contact_sheet.png",
                   contactSheet(set, picks, columns, std::min(160, project.imageWidth)));
    }

    double primary = rays * set.size();
    std::printf("\nrendered %d views of %d x %d in %.2f s: %s rays/s, %s samples/s\n"
                "         %.0f%% of the rays hit the volume, %.1f samples per hitting ray (after skipping)\n",
                set.size(), project.imageWidth, project.imageHeight, renderSeconds,
                formatCount(primary / renderSeconds).c_str(),
                formatCount(double(total.samples) / renderSeconds).c_str(),
                100.0 * double(total.rays) / primary,
                total.rays ? double(total.samples) / double(total.rays) : 0.0);
    std::printf("wrote    %s/manifest.json%s%s%s\n", out.string().c_str(), write.exr ? " + EXR" : "",
                write.png ? " + PNG" : "", o.sheetViews > 0 ? " + contact_sheet.png" : "");
}

} // namespace

void addRenderCommand(CLI::App& app) {
    auto options = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand("render", "Ray-cast a project's view set into an image set");
    cmd->add_option("project", options->project, "Project file (.json)")
        ->required()
        ->check(CLI::ExistingFile);
    cmd->add_option("-o,--out", options->out, "Output folder (default out/<project name>/views)");
    cmd->add_flag("--no-png", options->noPng, "Skip the 8-bit PNG copies");
    cmd->add_flag("--no-exr", options->noExr, "Skip the half-float EXR images (then PNG is the image set)");
    cmd->add_option("--sheet", options->sheetViews, "Views on the contact sheet (0: none)")
        ->capture_default_str();
    cmd->add_option(
        "--volume", options->volume,
        "Render this volume instead of the project's (any format loadVolume reads, or a DICOM folder)");
    cmd->add_option("--grid", options->grid,
                    "OpenVDB grid / .vti array to read (default: density / active scalars)");
    cmd->add_option("--up", options->up,
                    "Volume axis that points up (+y, -z, ...; default: the project's volume.up)");
    cmd->callback([options] { runRender(*options); });
}

} // namespace eigenpack::cli
