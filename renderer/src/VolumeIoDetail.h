// Pieces shared by the volume file loaders (VolumeIo.cpp, NrrdIo.cpp, MetaImageIo.cpp).
// Private to eigenpack_renderer.
#pragma once

#include "eigenpack/renderer/VolumeIo.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace eigenpack::volumeio {

size_t voxelSize(VoxelType type);

// Whole file as bytes; Error(path) when it is missing or unreadable. `what` names the file's
// role in the message ("volume file", "raw file named by x.json").
std::vector<std::byte> readFileBytes(const std::filesystem::path& path, const std::string& what);

// The data file `name` written in `sidecar`, resolved against the sidecar's folder; Error(sidecar)
// unless it lies beside or below that folder (VolumeLoadOptions::allowDataOutsideSidecar).
// `key` names the field in the message ("raw_file", "'data file'", "ElementDataFile").
std::filesystem::path resolveDataFile(const std::filesystem::path& sidecar, const std::string& name,
                                      const VolumeLoadOptions& options, const std::string& key);

// Dims as read (64-bit so an overflowing header still reports sensibly): each in
// [1, kMaxVolumeDim], product <= kMaxVolumeVoxels. Returns them as ints.
std::array<int, 3> checkDims(const std::array<long long, 3>& dims, const std::filesystem::path& file);

// Throws Error(file) unless high > low, both finite.
void checkWindow(const VolumeLoadOptions& options, const std::filesystem::path& file);

// Inflates a gzip (windowBits 16 + MAX_WBITS) or zlib (MAX_WBITS) or either (32 + MAX_WBITS)
// stream into exactly `expected` bytes; Error(file) on a bad or truncated stream or a size
// other than `expected`. The output buffer starts at kInflateFirstChunk bytes and doubles as the
// stream produces data, so memory follows the stream, not the header's claim.
inline constexpr size_t kInflateFirstChunk = size_t(1) << 16;
std::vector<std::byte> inflateExactly(std::span<const std::byte> compressed, size_t expected, int windowBits,
                                      const std::filesystem::path& file, const std::string& describe);

// Decodes `bytes` (exactly voxelCount * voxelSize(type)) to floats; Error(file) on NaN / Inf.
std::vector<float> decodeValues(std::span<const std::byte> bytes, VoxelType type, bool bigEndian,
                                const std::array<int, 3>& dims, const std::filesystem::path& file);

// "64x64x93"
std::string dimsText(const std::array<int, 3>& dims);
// "64x64x93 uint16 = 761856 bytes"
std::string expectedBytesText(const std::array<int, 3>& dims, VoxelType type);

// volumeFromValues without the copy: normalises `values` in place and moves it into the Volume.
Volume volumeFromOwnedValues(std::vector<float>&& values, std::array<int, 3> dims,
                             std::array<float, 3> spacing, VoxelType sourceType,
                             const VolumeLoadOptions& options, std::string name);

// Text helpers for the header parsers.
std::string_view trim(std::string_view s);
std::string lower(std::string_view s);
std::vector<std::string_view> splitWords(std::string_view s);
// Whole-token numbers; false on junk, overflow or an empty token.
bool parseInt(std::string_view s, long long& out);
bool parseDouble(std::string_view s, double& out);

} // namespace eigenpack::volumeio
