// Human- and machine-readable summaries of a pack (the CLI's `info`, the studio's pack panel).
// Not part of the vendorable reader (uses nlohmann_json).
#pragma once

#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

struct SectionBytes {
    std::string id; // "header", "section table", a section's four-character code, or "padding"
    uint64_t bytes = 0;
};

// Bytes per part of a pack, in file order: header, section table, each section (its payload
// size), and last "padding" (alignment padding, all of it). The parts add up to the pack size.
// Checks the layout (readPackLayout) and throws Error("pack: ...") if it is broken.
std::vector<SectionBytes> bytesBySection(std::span<const std::byte> packBytes);

// THE mean k of every figure (docs/metrics.md): components stored / blocks, over ALL blocks
// (Empty and Constant blocks count with k = 0), so it is the pack's score count per view divided
// by its block count. 0 for a pack without blocks.
double meanK(const PackModel& model);

// Statistics of the kept component counts k over ALL blocks (Empty and Constant blocks count
// with k = 0), and block counts by kind.
struct PackKStats {
    int minK = 0, maxK = 0;
    double meanK = 0, medianK = 0; // meanK(model); median of an even count: mean of the two middle values
    uint64_t totalK = 0;           // sum of k (= components stored)
    int emptyBlocks = 0, constantBlocks = 0, pcaBlocks = 0;
    // 1 - sum(discardedEnergy) / sum(totalEnergy) over all blocks; 1 when the total is 0.
    double retainedEnergy = 1;
};
PackKStats packKStats(const PackModel& model);

// A multi-line summary: header fields, bytes by section, k statistics.
std::string packInfoText(const PackModel& model, std::span<const std::byte> packBytes);
// One JSON object: header fields, "bytes_by_section" {id: bytes}, "pack_bytes", "k" {min, mean,
// median, max, total}, "blocks" {empty, constant, pca}, "retained_energy".
std::string packInfoJson(const PackModel& model, std::span<const std::byte> packBytes);

} // namespace eigenpack
