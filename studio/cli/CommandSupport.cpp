#include "CommandSupport.h"

#include "Progress.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/pipeline/RenderViews.h"
#include "eigenpack/pipeline/SettingNames.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/renderer/RayCaster.h"

#include <cstdio>
#include <fstream>
#include <memory>

namespace eigenpack::cli {
namespace fs = std::filesystem;

LoadedPack loadPackFile(const fs::path& path) {
    LoadedPack p;
    p.bytes = readPackBytes(path); // directories refused, pipes read, sizes named on failure
    p.model = parsePack(p.bytes, path.string());
    return p;
}

void addBakeOverrideOptions(CLI::App& cmd, BakeOverrides& o) {
    cmd.add_option("--cell", o.cellSize, "Cell size in pixels");
    cmd.add_option("--k", o.fixedK, "Fixed number of components per cell (thesis mode)");
    cmd.add_option("--variance", o.explainedVariance, "Per-cell k from this explained-variance fraction");
    cmd.add_option("--max-k", o.maxK, "Upper bound on k per cell");
    cmd.add_option("--channels", o.channelMode, "joint-rgba (default) or per-channel")
        ->check(CLI::IsMember(settingNames(kChannelModeNames)));
    cmd.add_option("--alpha", o.alpha,
                   "keep (the default of a project without bake.alpha), drop (bake RGB only, alpha "
                   "reconstructs as 0) or separate (the RGB-only components with alpha fitted on their "
                   "scores: alpha costs no score bytes; with --alpha-weight > 0 a PCA that weighs alpha)")
        ->check(CLI::IsMember(settingNames(kAlphaNames)));
    cmd.add_option("--storage", o.storage, "fp16 (default) or fp32")
        ->check(CLI::IsMember(settingNames(kStorageNames)));
}

BakeSettings applyOverrides(BakeSettings s, const BakeOverrides& o) {
    if (o.cellSize) s.cellSize = *o.cellSize;
    if (o.fixedK) {
        s.budget.mode = BudgetMode::FixedK;
        s.budget.fixedK = *o.fixedK;
        s.budget.maxK = std::max(s.budget.maxK, *o.fixedK);
    }
    if (o.explainedVariance) {
        s.budget.mode = BudgetMode::ExplainedVariance;
        s.budget.explainedVariance = *o.explainedVariance;
    }
    if (o.maxK) s.budget.maxK = *o.maxK;
    if (!o.channelMode.empty()) s.channelMode = parseSetting(kChannelModeNames, o.channelMode, "--channels");
    if (!o.alpha.empty()) setAlphaMode(s, parseSetting(kAlphaNames, o.alpha, "--alpha"));
    if (!o.storage.empty()) s.storage = parseSetting(kStorageNames, o.storage, "--storage");
    if (s.cellSize < 1) throw Error("--cell must be at least 1");
    if (s.separateAlpha && s.channelMode != ChannelMode::JointRgba)
        throw Error(
            "--alpha separate needs joint-rgba channels (per-channel packs model alpha apart already)");
    if (s.budget.fixedK < 0) throw Error("--k must not be negative");
    if (!(s.budget.explainedVariance > 0 && s.budget.explainedVariance <= 1))
        throw Error("--variance must be in (0, 1]");
    return s;
}

void addSeamOption(CLI::App& cmd, std::string& mode, int& kernel) {
    cmd.add_option("--seams", mode, "Seam smoothing: off, band (median on cell borders) or whole")
        ->check(CLI::IsMember({"off", "band", "whole"}));
    cmd.add_option("--seam-kernel", kernel, "Median kernel for seam smoothing (3 or 5)")
        ->check(CLI::IsMember({3, 5}));
}

SeamSmoothing seamSmoothingFrom(const std::string& mode, int kernel) {
    SeamSmoothing s;
    if (!mode.empty()) s.mode = *seamModeFromName(mode);
    s.kernel = kernel;
    return s;
}

ImageSet imageSetFromInput(const fs::path& input, BakeSettings* projectBake, SeamSmoothing* projectSeams,
                           std::string* name) {
    if (fs::is_directory(input)) {
        // A project's renders live in <name>/views: name the set after the folder above.
        fs::path dir = input.filename().empty() ? input.parent_path() : input;
        if (name)
            *name = dir.filename() == "views" && dir.has_parent_path() ? dir.parent_path().filename().string()
                                                                       : dir.filename().string();
        std::unique_ptr<Progress> progress;
        ImageSet set = loadImageSet(input, [&](int done, int total) {
            if (!progress) progress = std::make_unique<Progress>("load", total);
            progress->update(done);
        });
        if (progress) progress->finish();
        return set;
    }
    Project project = loadProject(input);
    if (projectBake) *projectBake = project.bake;
    if (projectSeams) *projectSeams = project.seams;
    if (name) *name = project.name;
    const Volume volume = loadProjectVolume(project);
    Progress progress("render", projectViewSet(project, volume).size(), "rays/s",
                      double(project.imageWidth) * project.imageHeight);
    RenderViewsControl control;
    control.progress = [&](int done, int) { progress.update(done); };
    ImageSet set = renderViews(project, volume, control);
    progress.finish();
    return set;
}

} // namespace eigenpack::cli
