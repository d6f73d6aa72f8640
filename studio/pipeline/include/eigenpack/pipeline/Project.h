// A project: everything needed to turn a volume into a pack, in one versioned JSON file.
// Paths inside a project are relative to the project file's folder.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/core/Smoothing.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/renderer/Orientation.h"
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/renderer/TransferFunction.h"
#include "eigenpack/renderer/Volume.h"

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

namespace eigenpack {

// Bump when a project file written by this version cannot be read by the previous one.
constexpr int kProjectVersion = 1;

// Bounds on what a project may ask for (checked by projectFromJson, errors name the project file):
// image sides, cells of one image (bake.cell_size over the image) and the pixels of all views
// (view_set azimuths x elevations <= kMaxViewCount, ViewSet.h).
constexpr int kMaxProjectImageSide = 16384;
constexpr long long kMaxProjectCells = 1LL << 20;
constexpr long long kMaxProjectPixels = 1LL << 34;

struct VolumeSource {
    std::filesystem::path path; // a volume file (loadVolume: .json sidecar, .nrrd, .mhd/.mha, .vdb, .nii,
                                // .vti, DICOM folder); empty when phantom
    std::string grid;           // JSON volume.grid: the OpenVDB grid / .vti array to read (empty: default)
    int phantomSize = 0;        // > 0: the built-in Shepp-Logan phantom at this size
    int phantomSupersample = 1; // samples per voxel side (anti-aliased edges)
    std::optional<ValueWindow> window;
    UpAxis up = UpAxis::PlusY; // the volume axis that points up in the views

    bool isPhantom() const { return phantomSize > 0; }
};

// A global rate-distortion budget (RateDistortion.h) in place of bake.budget: the pack is baked
// with maxK components per block, then rateDistortionPack chooses k per block for the whole pack
// and writes format v2 (quantised, entropy-coded scores) unless scoreStep is 0. `eigenpack bake
// PROJECT` and the studio read the same fields (JSON "bake.rate_distortion"; absent = Off, so
// older projects read as before and older readers ignore it and use bake.budget).
enum class RdBudgetMode { Off, Bytes, TargetPsnr };

struct RdBudgetSettings {
    RdBudgetMode mode = RdBudgetMode::Off;
    double bytes = 4e6;     // Bytes: total pack file bytes, never exceeded by the written file
    double targetPsnr = 40; // TargetPsnr: predicted PSNR (RGB, dB, peak 1) to reach with fewest bytes
    double scoreStep = -1;  // < 0: searched (rdStepCandidates); 0: float32 scores (v1); > 0: this step
    int maxK = 48;          // components baked per block before the budget picks k
    // The coded basis rows: false pixel levels (basisStorage 4/5/7: the least GPU memory), true
    // their 2-D DCT (basisStorage 6: the smallest file at the same quality, about twice the GPU
    // memory, docs/spatial-coding.md). JSON "basis_coding": "levels" | "transform"; the default is
    // rdTransformBasisDefault() (EIGENPACK_BASIS_TRANSFORM, for measurements).
    bool transformBasis = rdTransformBasisDefault();

    bool active() const { return mode != RdBudgetMode::Off; }
};

const char* toString(RdBudgetMode mode); // "off", "bytes", "target-psnr"
std::optional<RdBudgetMode> rdBudgetModeFromName(const std::string& name);

struct Project {
    std::string name = "untitled";
    VolumeSource volume;
    TransferFunction transferFunction;
    ViewSetSettings viewSet;
    int imageWidth = 256;
    int imageHeight = 256;
    float zoom = 1; // 1 frames the volume box's bounding sphere; > 1 moves the cameras closer
    RenderSettings render;
    BakeSettings bake;
    RdBudgetSettings rdBudget; // JSON bake.rate_distortion
    SeamSmoothing seams;
    std::filesystem::path file; // where it was loaded from / saved to (not serialised)

    // Resolves a path written in the project relative to the project file's folder.
    std::filesystem::path resolve(const std::filesystem::path& p) const;
};

Project loadProject(const std::filesystem::path& file); // throws Error naming the file and the key
void saveProject(const std::filesystem::path& file, const Project& project); // atomic
nlohmann::json projectToJson(const Project& project);
Project projectFromJson(const nlohmann::json& j, const std::filesystem::path& file);

// Loads the project's volume (or generates its phantom).
Volume loadProjectVolume(const Project& project);
// The project's view set, framed on the volume's bounding sphere.
ViewSet projectViewSet(const Project& project, const Volume& volume);
// Rendering the views: RenderViews.h.

} // namespace eigenpack
