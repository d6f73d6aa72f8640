// Volume files: raw + JSON sidecar, NRRD (.nrrd / .nhdr) and MetaImage (.mhd / .mha).
// Every loader returns a Volume normalised to [0, 1] through a value window:
//   data = clamp((v - window.low) / (window.high - window.low), 0, 1)
// sourceRange is the raw min / max; histogram has 256 bins of raw values over the window
// (values outside the window count in the first / last bin, so it always sums to voxelCount()).
// Every bad input throws eigenpack::Error naming the file and the problem.
#pragma once

#include "eigenpack/renderer/Volume.h"

#include <array>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

namespace eigenpack {

struct VolumeLoadOptions {
    // Raw value window; default: the source's full value range [min, max]
    // (a constant volume gets [v, v + 1]). An explicit window needs high > low.
    std::optional<ValueWindow> window;
    // Where a sidecar's data file may live (raw_file, NRRD 'data file', MetaImage ElementDataFile):
    // by default only beside or below the sidecar's folder -- a relative name without "..", whose
    // real path (symlinks resolved) stays inside that folder -- so a shared project cannot make
    // the tool read (and report the size of) any file on the machine. true lifts the rule
    // (absolute names and ".." allowed); the CLI sets it from EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR=1.
    bool allowDataOutsideSidecar = false;
};

// EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR=1 in the environment (the CLI's and the studio's switch).
bool allowDataOutsideSidecarFromEnvironment();

// Largest accepted volume: each dim <= kMaxVolumeDim, all together <= kMaxVolumeVoxels.
constexpr long long kMaxVolumeDim = 65536;
constexpr long long kMaxVolumeVoxels = 1LL << 31;

// Picks the loader by extension: .json (raw + JSON sidecar), .nrrd / .nhdr, .mhd / .mha.
Volume loadVolume(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// Sidecar keys: dims [x, y, z] (required), type uint8|uint16|int16|float32 (required),
// raw_file (required, relative to the JSON's folder), endian little|big (default little),
// spacing [x, y, z] (default [1, 1, 1]). Other keys are ignored.
Volume loadRawJson(const std::filesystem::path& jsonPath, const VolumeLoadOptions& options = {});

// NRRD 3D: encodings raw / gzip, attached data or detached `data file:`, types uchar / ushort /
// short / float (with their aliases), `sizes`, `spacings` or `space directions`, `endian`,
// `byte skip`, `line skip`.
Volume loadNrrd(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// MetaImage 3D: .mhd (ElementDataFile names a detached file) or .mha (ElementDataFile = LOCAL),
// MET_UCHAR / MET_USHORT / MET_SHORT / MET_FLOAT, DimSize, ElementSpacing, the byte-order
// flags, CompressedData (zlib), HeaderSize.
Volume loadMetaImage(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// Builds a Volume from raw typed values already in memory (x fastest, then y, then z), used
// by the loaders and the phantom. Checks dims against values.size(), finiteness and the window.
Volume volumeFromValues(std::span<const float> values, std::array<int, 3> dims, std::array<float, 3> spacing,
                        VoxelType sourceType, const VolumeLoadOptions& options, std::string name);

} // namespace eigenpack
