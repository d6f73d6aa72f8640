#include "eigenpack/pipeline/Project.h"

#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/JsonInt.h"
#include "eigenpack/pipeline/SettingNames.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/Phantom.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <climits>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace eigenpack {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// j[key] by its name in `names` (SettingNames.h); `fallback` when absent.
template <class Value, size_t N>
Value parseName(const json& j, const char* key, const SettingName<Value> (&names)[N], Value fallback) {
    if (!j.contains(key)) return fallback;
    return parseSetting(names, j.at(key).get<std::string>(), key);
}

json renderToJson(const RenderSettings& r) {
    return {{"step_voxels", r.stepVoxels},
            {"empty_space_skipping", r.emptySpaceSkipping},
            {"early_termination", r.earlyTermination},
            {"jitter", r.jitter},
            {"shading", r.shading}};
}

RenderSettings renderFromJson(const json& j) {
    RenderSettings r;
    r.stepVoxels = jsonNumberOr<float>(j, "step_voxels", r.stepVoxels, "render.step_voxels");
    r.emptySpaceSkipping = j.value("empty_space_skipping", r.emptySpaceSkipping);
    r.earlyTermination = j.value("early_termination", r.earlyTermination);
    r.jitter = j.value("jitter", r.jitter);
    r.shading = j.value("shading", r.shading);
    if (!(r.stepVoxels > 0.01f && r.stepVoxels <= 16))
        throw Error("'render.step_voxels' must be in (0.01, 16]");
    return r;
}

json bakeToJson(const BakeSettings& b) {
    return {{"cell_size", b.cellSize},
            {"channel_mode", settingName(kChannelModeNames, b.channelMode)},
            {"storage", settingName(kStorageNames, b.storage)},
            {"alpha", settingName(kAlphaNames, alphaMode(b))},
            {"budget",
             {{"mode", settingName(kBudgetModeNames, b.budget.mode)},
              {"fixed_k", b.budget.fixedK},
              {"explained_variance", b.budget.explainedVariance},
              {"max_k", b.budget.maxK}}}};
}

BakeSettings bakeFromJson(const json& j) {
    BakeSettings b;
    b.cellSize = jsonIntOr<int>(j, "cell_size", b.cellSize, INT_MIN, INT_MAX, "bake.cell_size");
    b.channelMode = parseName(j, "channel_mode", kChannelModeNames, b.channelMode);
    b.storage = parseName(j, "storage", kStorageNames, b.storage);
    setAlphaMode(b, parseName(j, "alpha", kAlphaNames, alphaMode(b)));
    if (j.contains("budget")) {
        const json& bj = j.at("budget");
        b.budget.mode = parseName(bj, "mode", kBudgetModeNames, b.budget.mode);
        b.budget.fixedK =
            jsonIntOr<int>(bj, "fixed_k", b.budget.fixedK, INT_MIN, INT_MAX, "bake.budget.fixed_k");
        b.budget.explainedVariance = bj.value("explained_variance", b.budget.explainedVariance);
        b.budget.maxK = jsonIntOr<int>(bj, "max_k", b.budget.maxK, INT_MIN, INT_MAX, "bake.budget.max_k");
    }
    if (b.cellSize < 1 || b.cellSize > 4096) throw Error("'bake.cell_size' must be 1..4096");
    if (b.separateAlpha && b.channelMode != ChannelMode::JointRgba)
        throw Error(
            "'bake.alpha' separate needs 'bake.channel_mode' joint-rgba (per-channel packs model alpha apart "
            "already)");
    if (b.budget.fixedK < 0 || b.budget.maxK < 1) throw Error("'bake.budget' k values must be positive");
    if (!(b.budget.explainedVariance > 0 && b.budget.explainedVariance <= 1))
        throw Error("'bake.budget.explained_variance' must be in (0, 1]");
    return b;
}

json rdBudgetToJson(const RdBudgetSettings& r) {
    return {{"mode", toString(r.mode)},
            {"bytes", r.bytes},
            {"target_psnr_db", r.targetPsnr},
            {"score_step", r.scoreStep},
            {"max_k", r.maxK},
            {"basis_coding", r.transformBasis ? "transform" : "levels"}};
}

RdBudgetSettings rdBudgetFromJson(const json& j) {
    RdBudgetSettings r;
    if (!j.is_object()) throw Error("'bake.rate_distortion' must be an object");
    if (j.contains("mode")) {
        const std::string m = j.at("mode").get<std::string>();
        const auto mode = rdBudgetModeFromName(m);
        if (!mode)
            throw Error("'bake.rate_distortion.mode' is '" + m + "'; expected off, bytes or target-psnr");
        r.mode = *mode;
    }
    r.bytes = j.value("bytes", r.bytes);
    r.targetPsnr = j.value("target_psnr_db", r.targetPsnr);
    r.scoreStep = j.value("score_step", r.scoreStep);
    r.maxK = jsonIntOr<int>(j, "max_k", r.maxK, INT_MIN, INT_MAX, "bake.rate_distortion.max_k");
    if (j.contains("basis_coding")) {
        const json& c = j.at("basis_coding");
        const std::string name = c.is_string() ? c.get<std::string>() : c.dump();
        if (name != "levels" && name != "transform")
            throw Error("'bake.rate_distortion.basis_coding' is '" + name +
                        "'; expected levels or transform");
        r.transformBasis = name == "transform";
    }
    if (!(r.bytes > 0 && std::isfinite(r.bytes))) throw Error("'bake.rate_distortion.bytes' must be > 0");
    if (!std::isfinite(r.targetPsnr)) throw Error("'bake.rate_distortion.target_psnr_db' must be finite");
    if (!std::isfinite(r.scoreStep)) throw Error("'bake.rate_distortion.score_step' must be finite");
    if (r.maxK < 1 || r.maxK > 4096) throw Error("'bake.rate_distortion.max_k' must be 1..4096");
    return r;
}

json seamsToJson(const SeamSmoothing& s) {
    return {{"mode", toString(s.mode)}, {"kernel", s.kernel}, {"band", s.band}};
}

SeamSmoothing seamsFromJson(const json& j) {
    SeamSmoothing s;
    if (j.contains("mode")) {
        std::string m = j.at("mode").get<std::string>();
        auto mode = seamModeFromName(m);
        if (!mode) throw Error("'seams.mode' is '" + m + "'; expected off, band or whole");
        s.mode = *mode;
    }
    s.kernel = jsonIntOr<int>(j, "kernel", s.kernel, INT_MIN, INT_MAX, "seams.kernel");
    s.band = jsonIntOr<int>(j, "band", s.band, INT_MIN, INT_MAX, "seams.band");
    if (s.kernel != 3 && s.kernel != 5) throw Error("'seams.kernel' must be 3 or 5");
    if (s.band < 1) throw Error("'seams.band' must be at least 1");
    return s;
}

// What the project asks the bake for, bounded before anything is allocated for it: the views,
// the cells of one image, and the pixels of all views together.
void checkProjectSizes(const Project& p) {
    const int64_t views = viewSetViewCount(p.viewSet); // bounded by ViewSet
    const int64_t cs = p.bake.cellSize;
    const int64_t cells = ((p.imageWidth + cs - 1) / cs) * ((p.imageHeight + cs - 1) / cs);
    if (cells > kMaxProjectCells)
        throw Error("'image' " + std::to_string(p.imageWidth) + "x" + std::to_string(p.imageHeight) +
                    " with 'bake.cell_size' " + std::to_string(cs) + " has " + std::to_string(cells) +
                    " cells, more than the limit of " + std::to_string(kMaxProjectCells));
    const int64_t pixels = views * p.imageWidth * p.imageHeight; // < 2^20 * 2^28
    if (pixels > kMaxProjectPixels)
        throw Error(std::to_string(views) + " views of " + std::to_string(p.imageWidth) + "x" +
                    std::to_string(p.imageHeight) + " = " + std::to_string(pixels) +
                    " pixels exceed the limit of " + std::to_string(kMaxProjectPixels) +
                    " (fewer views in 'view_set' or a smaller 'image')");
}

} // namespace

const char* toString(RdBudgetMode mode) {
    return settingName(kRdBudgetModeNames, mode);
}

std::optional<RdBudgetMode> rdBudgetModeFromName(const std::string& name) {
    return settingFromName(kRdBudgetModeNames, name);
}

fs::path Project::resolve(const fs::path& p) const {
    if (p.empty() || p.is_absolute()) return p;
    return file.empty() ? p : file.parent_path() / p;
}

json projectToJson(const Project& p) {
    json volume;
    if (p.volume.isPhantom())
        volume["phantom"] = {{"kind", "shepp-logan"},
                             {"size", p.volume.phantomSize},
                             {"supersample", p.volume.phantomSupersample}};
    else
        volume["path"] = p.volume.path.generic_string();
    if (!p.volume.grid.empty()) volume["grid"] = p.volume.grid;
    if (p.volume.window) volume["window"] = {p.volume.window->low, p.volume.window->high};
    volume["up"] = toString(p.volume.up);
    json bake = bakeToJson(p.bake);
    // Written when on or edited, so a project that never used it stays byte-identical to before.
    const RdBudgetSettings d;
    const RdBudgetSettings& r = p.rdBudget;
    if (r.active() || r.bytes != d.bytes || r.targetPsnr != d.targetPsnr || r.scoreStep != d.scoreStep ||
        r.maxK != d.maxK || r.transformBasis != kRdTransformBasisDefault)
        bake["rate_distortion"] = rdBudgetToJson(r);
    return {{"format", "eigenpack-project"},
            {"version", kProjectVersion},
            {"name", p.name},
            {"volume", volume},
            {"transfer_function", p.transferFunction.toJson()},
            {"view_set", toJson(p.viewSet)},
            {"image", {{"width", p.imageWidth}, {"height", p.imageHeight}, {"zoom", p.zoom}}},
            {"render", renderToJson(p.render)},
            {"bake", bake},
            {"seams", seamsToJson(p.seams)}};
}

Project projectFromJson(const json& j, const fs::path& file) {
    Project p;
    p.file = file;
    try {
        if (!j.is_object()) throw Error("not a JSON object");
        if (j.value("format", std::string()) != "eigenpack-project")
            throw Error("not an Eigenpack project ('format' must be \"eigenpack-project\")");
        if (!j.contains("version")) throw Error("missing 'version'");
        if (!j.at("version").is_number_integer())
            throw Error("'version' must be an integer, got " + j.at("version").dump());
        // Any integer: an unsupported one gets the message below (-5, 7, 2^70 alike).
        const int64_t version =
            j.at("version").is_number_unsigned() &&
                    j.at("version").get_ref<const json::number_unsigned_t&>() > uint64_t(INT64_MAX)
                ? INT64_MAX
                : j.at("version").get<int64_t>();
        if (version < 1 || version > kProjectVersion)
            throw Error("unsupported project version " + std::to_string(version) + " (this build reads 1.." +
                        std::to_string(kProjectVersion) + ")");
        p.name = j.value("name", p.name);

        const json& v = j.at("volume");
        if (v.contains("phantom")) {
            p.volume.phantomSize =
                jsonIntOr<int>(v.at("phantom"), "size", 64, INT_MIN, INT_MAX, "volume.phantom.size");
            p.volume.phantomSupersample = jsonIntOr<int>(v.at("phantom"), "supersample", 1, INT_MIN, INT_MAX,
                                                         "volume.phantom.supersample");
            if (p.volume.phantomSupersample < 1 || p.volume.phantomSupersample > 8)
                throw Error("'volume.phantom.supersample' must be 1..8");
            if (p.volume.phantomSize < 8 || p.volume.phantomSize > 1024)
                throw Error("'volume.phantom.size' must be 8..1024");
        } else if (v.contains("path")) {
            p.volume.path = v.at("path").get<std::string>();
        } else {
            throw Error("'volume' needs a 'path' or a 'phantom'");
        }
        if (v.contains("grid")) {
            if (!v.at("grid").is_string())
                throw Error("'volume.grid' must be a string (a grid or array name)");
            p.volume.grid = v.at("grid").get<std::string>();
        }
        if (v.contains("up")) {
            std::string up = v.at("up").get<std::string>();
            auto axis = upAxisFromName(up);
            if (!axis) throw Error("'volume.up' is '" + up + "'; expected +x, -x, +y, -y, +z or -z");
            p.volume.up = *axis;
        }
        if (v.contains("window")) {
            const json& w = v.at("window");
            if (!w.is_array() || w.size() != 2) throw Error("'volume.window' must be [low, high]");
            p.volume.window = ValueWindow{w.at(0).get<double>(), w.at(1).get<double>()};
            if (!(p.volume.window->high > p.volume.window->low))
                throw Error("'volume.window' high must be greater than low");
        }

        if (j.contains("transfer_function")) {
            const json& tf = j.at("transfer_function");
            if (tf.is_object() && tf.contains("preset")) {
                std::string name = tf.at("preset").get<std::string>();
                auto preset = tfPresetFromName(name);
                if (!preset) throw Error("unknown transfer-function preset '" + name + "'");
                p.transferFunction = TransferFunction::preset(*preset);
            } else {
                p.transferFunction = TransferFunction::fromJson(tf);
            }
        }
        if (j.contains("view_set")) p.viewSet = viewSetSettingsFromJson(j.at("view_set"));
        if (j.contains("image")) {
            p.imageWidth =
                jsonIntOr<int>(j.at("image"), "width", p.imageWidth, INT_MIN, INT_MAX, "image.width");
            p.imageHeight =
                jsonIntOr<int>(j.at("image"), "height", p.imageHeight, INT_MIN, INT_MAX, "image.height");
            p.zoom = jsonNumberOr<float>(j.at("image"), "zoom", p.zoom, "image.zoom");
        }
        if (!(p.zoom >= 0.1f && p.zoom <= 10.0f)) throw Error("'image.zoom' must be in [0.1, 10]");
        if (p.imageWidth < 1 || p.imageHeight < 1 || p.imageWidth > kMaxProjectImageSide ||
            p.imageHeight > kMaxProjectImageSide)
            throw Error("'image' width and height must be 1.." + std::to_string(kMaxProjectImageSide));
        if (j.contains("render")) p.render = renderFromJson(j.at("render"));
        if (j.contains("bake")) {
            p.bake = bakeFromJson(j.at("bake"));
            if (j.at("bake").contains("rate_distortion"))
                p.rdBudget = rdBudgetFromJson(j.at("bake").at("rate_distortion"));
        }
        if (j.contains("seams")) p.seams = seamsFromJson(j.at("seams"));
        checkProjectSizes(p);
    } catch (const json::exception& e) {
        throw Error(file, std::string("malformed project: ") + e.what());
    } catch (const Error& e) {
        if (!e.file().empty()) throw;
        throw Error(file, e.what());
    }
    return p;
}

Project loadProject(const fs::path& file) {
    std::ifstream in(file);
    if (!in) throw Error(file, "cannot open project file");
    json j;
    try {
        j = json::parse(in);
    } catch (const json::exception& e) {
        throw Error(file, std::string("malformed JSON: ") + e.what());
    }
    return projectFromJson(j, file);
}

void saveProject(const fs::path& file, const Project& project) {
    writeFileAtomic(file, projectToJson(project).dump(2) + "\n");
}

Volume loadProjectVolume(const Project& project) {
    VolumeLoadOptions options;
    options.window = project.volume.window;
    options.allowDataOutsideSidecar = allowDataOutsideSidecarFromEnvironment();
    options.grid = project.volume.grid;
    Volume volume = project.volume.isPhantom()
                        ? sheppLoganPhantom(project.volume.phantomSize, project.volume.phantomSupersample)
                        : loadVolume(project.resolve(project.volume.path), options);
    return reorientUp(volume, project.volume.up);
}

ViewSet projectViewSet(const Project& project, const Volume& volume) {
    ViewSetSettings s = project.viewSet;
    s.boundingRadius = volume.boundingRadius() / project.zoom;
    return ViewSet(s);
}

} // namespace eigenpack
