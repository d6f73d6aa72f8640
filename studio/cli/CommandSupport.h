// Pieces several commands share: reading a pack with its bytes, baking settings from flags.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/Smoothing.h"
#include "eigenpack/player/PackModel.h"

#include <CLI/CLI.hpp>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace eigenpack::cli {

struct LoadedPack {
    std::vector<std::byte> bytes;
    PackModel model;
};
LoadedPack loadPackFile(const std::filesystem::path& path); // throws Error naming the file

// Bake flags that override a project's settings (or the defaults for an image folder).
struct BakeOverrides {
    std::optional<int> cellSize;
    std::optional<int> fixedK;
    std::optional<double> explainedVariance;
    std::optional<int> maxK;
    std::string channelMode; // joint-rgba | per-channel
    std::string alpha;       // keep | drop | separate (BakeCommand: AlphaSplit.h; applyOverrides keeps alpha)
    std::string storage;     // fp16 | fp32
};
void addBakeOverrideOptions(CLI::App& cmd, BakeOverrides& o);
BakeSettings applyOverrides(BakeSettings settings, const BakeOverrides& o);

void addSeamOption(CLI::App& cmd, std::string& mode, int& kernel);
SeamSmoothing seamSmoothingFrom(const std::string& mode, int kernel);

// An image set from a folder with manifest.json, or rendered from a project file.
// `seams` receives the project's seam settings when the input is a project.
ImageSet imageSetFromInput(const std::filesystem::path& input, BakeSettings* projectBake = nullptr,
                           SeamSmoothing* projectSeams = nullptr, std::string* name = nullptr);

} // namespace eigenpack::cli
