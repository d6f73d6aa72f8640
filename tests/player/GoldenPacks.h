// The committed golden packs (tests/data/golden-vN.epk) and their expectations
// (tests/data/golden-packs.txt), shared by the golden, C API and conformance tests.
//
// golden-packs.txt, one line per pack (written by the update mode, GoldenPack_test.cpp):
//   FILE VERSION EXPECTED VIEW AZIMUTH ELEVATION MODE HASH_0 ... HASH_{views-1} HASH_BLEND
// EXPECTED holds two RGBA8 images (width x height x 4 bytes each, the reference reconstruction
// round(clamp(v, 0, 1) * 255)): stored view VIEW, then the blend of direction (AZIMUTH,
// ELEVATION) degrees with MODE (0 nearest, 1 bilinear). HASH_v: FNV-1a 64 (16 hex digits) of the
// reference RGBA8 of stored view v; HASH_BLEND of the blended direction.
#pragma once

#include "eigenpack/player/PackModel.h"
#include "eigenpack/player/ViewBlend.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace eigenpack::test {

struct GoldenEntry {
    std::string file;     // relative to goldenDataDir()
    uint32_t version = 0; // the pack's format version
    std::string expected; // relative to goldenDataDir()
    int view = 0;
    float azimuthDeg = 0, elevationDeg = 0;
    BlendMode mode = BlendMode::Bilinear;
    // Hashes of the decoded model, bit-exact on every build (decoding is integer work and single
    // IEEE multiplies): one of each stored view's scores, and one of every block's mean and basis.
    std::vector<uint64_t> viewHashes;
    uint64_t blendHash = 0; // the means and basis (the manifest's last column)
};

std::filesystem::path goldenDataDir();
// The manifest's entries; throws Error naming the manifest when it is malformed or missing.
std::vector<GoldenEntry> readGoldenManifest();
void writeGoldenManifest(const std::vector<GoldenEntry>& entries);

std::vector<std::byte> readBytes(const std::filesystem::path& path);
void writeBytes(const std::filesystem::path& path, std::span<const std::byte> bytes);

uint64_t fnv1a64(std::span<const uint8_t> bytes);
// round(clamp(v, 0, 1) * 255) of every value (the backends' RGBA8 definition).
std::vector<uint8_t> toRgba8(std::span<const float> values);

// The reference (Reconstructor) reconstruction of a stored view / of blended scores, RGBA8.
std::vector<uint8_t> referenceViewRgba8(const PackModel& model, int view);
std::vector<uint8_t> referenceScoresRgba8(const PackModel& model, std::span<const float> scores);
// The stored views a direction blends, as PlayerPack::surrounding finds them, from the model.
SurroundingViews surroundingOf(const PackModel& model, float azimuthDeg, float elevationDeg, BlendMode mode);

} // namespace eigenpack::test
