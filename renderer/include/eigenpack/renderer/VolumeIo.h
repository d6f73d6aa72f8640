// Volume files: raw + JSON sidecar, NRRD (.nrrd / .nhdr), MetaImage (.mhd / .mha), OpenVDB (.vdb),
// NIfTI-1 / NIfTI-2 (.nii / .nii.gz), VTK XML ImageData (.vti) and DICOM series (a folder, or one
// of its .dcm files). docs/volumes.md lists what each reader accepts.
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
    // The field to read where a file holds several: the OpenVDB grid's name (empty: "density",
    // else the file's only float grid) or the .vti data array's name (empty: the active scalars).
    // Project key volume.grid, CLI --grid NAME.
    std::string grid;
    // OpenVDB: the active voxels' bounding box is densified to float32; a box needing more bytes
    // than this is refused (default 1 GiB = 268,435,456 voxels) before anything is allocated.
    size_t maxDenseBytes = size_t(1) << 30;
};

// EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR=1 in the environment (the CLI's and the studio's switch).
bool allowDataOutsideSidecarFromEnvironment();

// Largest accepted volume: each dim <= kMaxVolumeDim, all together <= kMaxVolumeVoxels.
constexpr long long kMaxVolumeDim = 65536;
constexpr long long kMaxVolumeVoxels = 1LL << 31;

// Picks the loader by extension: .json (raw + JSON sidecar), .nrrd / .nhdr, .mhd / .mha, .vdb,
// .nii / .nii.gz, .vti, .dcm; a folder is read as a DICOM series.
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

// OpenVDB (.vdb): one float grid (options.grid), its active bounding box densified (the
// background value fills inactive voxels; bounded by options.maxDenseBytes); spacing from the
// grid's linear transform (voxel size). Index axes x, y, z stay the volume's axes.
// Needs a build with OpenVDB (EIGENPACK_WITH_OPENVDB); otherwise throws.
Volume loadOpenVdb(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// NIfTI-1 / NIfTI-2 single files (.nii, .nii.gz; either byte order): data types uint8, int8,
// int16, uint16, int32, uint32, int64, uint64, float32, float64; scl_slope / scl_inter applied;
// 3D (or 4D with one volume). The sform (else the qform, else the identity) orients the voxels:
// the volume comes out in the anatomical frame x = patient left, y = superior, z = anterior, so
// a head stands upright in the views with the default volume.up "+y" and faces azimuth 0.
Volume loadNifti(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// VTK XML ImageData (.vti): one-component point (else cell) data, the array options.grid or the
// active scalars or the first; formats ascii, binary (base64) and appended (raw or base64);
// vtkZLibDataCompressor; header_type UInt32 / UInt64; byte_order LittleEndian / BigEndian;
// types Int8..UInt64, Float32, Float64. An axis-aligned Direction is applied (axes permuted /
// flipped to world x, y, z).
Volume loadVti(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// DICOM series (GDCM): `path` is a folder of slices (one series; other files are skipped) or one
// slice, whose series is then read from its folder. Slices sorted by position along the slice
// normal; spacing from PixelSpacing and the slice positions; rescale slope / intercept applied
// per slice; oriented like NIfTI (x = left, y = superior, z = anterior). Errors: several series,
// missing or duplicate slices, slices that differ in size or orientation, pixel data GDCM cannot
// decode. Needs a build with GDCM (EIGENPACK_WITH_GDCM); otherwise throws.
Volume loadDicomSeries(const std::filesystem::path& path, const VolumeLoadOptions& options = {});

// Builds a Volume from raw typed values already in memory (x fastest, then y, then z), used
// by the loaders and the phantom. Checks dims against values.size(), finiteness and the window.
Volume volumeFromValues(std::span<const float> values, std::array<int, 3> dims, std::array<float, 3> spacing,
                        VoxelType sourceType, const VolumeLoadOptions& options, std::string name);

} // namespace eigenpack
