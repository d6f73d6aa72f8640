#include "eigenpack/renderer/VolumeIo.h"

#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <zlib.h>

namespace eigenpack {
namespace fs = std::filesystem;

namespace volumeio {

size_t voxelSize(VoxelType type) {
    switch (type) {
    case VoxelType::UInt8:
        return 1;
    case VoxelType::UInt16:
    case VoxelType::Int16:
        return 2;
    case VoxelType::Float32:
        return 4;
    }
    return 0;
}

std::vector<std::byte> readFileBytes(const fs::path& path, const std::string& what) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, what + " does not exist");
    if (fs::is_directory(path, ec)) throw Error(path, what + " is a directory, not a file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path, "cannot open " + what);
    in.seekg(0, std::ios::end);
    std::streamoff size = in.tellg();
    if (size < 0) throw Error(path, "cannot read the size of " + what);
    in.seekg(0, std::ios::beg);
    std::vector<std::byte> bytes;
    bytes.resize(size_t(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
        throw Error(path, "cannot read " + what);
    return bytes;
}

fs::path resolveDataFile(const fs::path& sidecar, const std::string& name, const VolumeLoadOptions& options,
                         const std::string& key) {
    const fs::path p(name);
    const fs::path folder = sidecar.parent_path();
    if (options.allowDataOutsideSidecar) return p.is_absolute() ? p : folder / p;
    const std::string rule = " (data files must lie beside or below their sidecar; "
                             "EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR=1 lifts this)";
    if (p.is_absolute() || p.has_root_name() || p.has_root_directory())
        throw Error(sidecar, key + " '" + name + "' is an absolute path" + rule);
    const fs::path normal = p.lexically_normal();
    if (normal.empty() || *normal.begin() == ".." || normal == ".")
        throw Error(sidecar, key + " '" + name + "' leaves the sidecar's folder" + rule);
    const fs::path resolved = folder / normal;
    // Symlinks: the real path must stay inside the real folder too (checked when the file exists;
    // a missing file gets readFileBytes' "does not exist").
    std::error_code ec;
    if (fs::exists(resolved, ec)) {
        const fs::path realFolder = fs::weakly_canonical(folder.empty() ? fs::path(".") : folder, ec);
        const fs::path realFile = fs::weakly_canonical(resolved, ec);
        if (!ec) {
            const fs::path rel = realFile.lexically_relative(realFolder);
            if (rel.empty() || *rel.begin() == "..")
                throw Error(sidecar, key + " '" + name + "' resolves (through a symlink) to " +
                                         realFile.string() + ", outside the sidecar's folder" + rule);
        }
    }
    return resolved;
}

std::array<int, 3> checkDims(const std::array<long long, 3>& dims, const fs::path& file) {
    std::string text = std::to_string(dims[0]);
    text.append("x").append(std::to_string(dims[1])).append("x").append(std::to_string(dims[2]));
    for (long long d : dims)
        if (d <= 0) throw Error(file, "dims must be positive, got " + text);
    for (long long d : dims)
        if (d > kMaxVolumeDim)
            throw Error(file,
                        "dims " + text + " are absurd: each dim must be <= " + std::to_string(kMaxVolumeDim));
    // Each factor <= 2^16, so the product fits in 64 bits.
    long long voxels = dims[0] * dims[1] * dims[2];
    if (voxels > kMaxVolumeVoxels)
        throw Error(file, "dims " + text + " are absurd: " + std::to_string(voxels) +
                              " voxels exceed the limit of " + std::to_string(kMaxVolumeVoxels));
    return {int(dims[0]), int(dims[1]), int(dims[2])};
}

void checkWindow(const VolumeLoadOptions& options, const fs::path& file) {
    if (!options.window) return;
    const ValueWindow& w = *options.window;
    if (!std::isfinite(w.low) || !std::isfinite(w.high) || !(w.high > w.low))
        throw Error(file, "value window must have finite high > low, got low " + std::to_string(w.low) +
                              ", high " + std::to_string(w.high));
}

std::vector<std::byte> inflateExactly(std::span<const std::byte> compressed, size_t expected, int windowBits,
                                      const fs::path& file, const std::string& describe) {
    z_stream zs{};
    if (inflateInit2(&zs, windowBits) != Z_OK) throw Error(file, "cannot initialise zlib");
    // The output grows as data arrives (never past `expected`): a header that claims 4 GiB over a
    // 16-byte stream costs what the stream really inflates to, not what the header says.
    std::vector<std::byte> out;
    auto grow = [&](size_t atLeast) {
        size_t target = std::max(atLeast, std::max(out.size() * 2, kInflateFirstChunk));
        target = std::min(target, expected);
        try {
            out.resize(target);
        } catch (const std::bad_alloc&) {
            inflateEnd(&zs);
            throw Error(file, "out of memory inflating the " + describe + " data: " + std::to_string(target) +
                                  " bytes asked for (" + std::to_string(expected) + " expected in all)");
        }
    };
    // zlib counts in uInt: feed and drain in chunks so > 4 GiB streams work too.
    const size_t kChunk = size_t(1) << 30;
    size_t inPos = 0, outPos = 0;
    int rc = Z_OK;
    std::byte overflow[64];
    bool tooLarge = false;
    while (rc != Z_STREAM_END) {
        if (zs.avail_in == 0 && inPos < compressed.size()) {
            size_t n = std::min(kChunk, compressed.size() - inPos);
            zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data() + inPos));
            zs.avail_in = uInt(n);
            inPos += n;
        }
        bool inOverflow = false;
        if (outPos < expected) {
            if (outPos == out.size()) grow(outPos + 1);
            size_t n = std::min(kChunk, out.size() - outPos);
            zs.next_out = reinterpret_cast<Bytef*>(out.data() + outPos);
            zs.avail_out = uInt(n);
        } else {
            // Output full but the stream goes on: inflate into scratch to tell "ends now" from "too long".
            zs.next_out = reinterpret_cast<Bytef*>(overflow);
            zs.avail_out = uInt(sizeof(overflow));
            inOverflow = true;
        }
        uInt before = zs.avail_out;
        rc = inflate(&zs, Z_NO_FLUSH);
        size_t produced = before - zs.avail_out;
        if (inOverflow && produced > 0) {
            tooLarge = true;
            break;
        }
        if (!inOverflow) outPos += produced;
        if (rc == Z_STREAM_END) break;
        if (rc == Z_NEED_DICT || rc == Z_DATA_ERROR || rc == Z_MEM_ERROR || rc == Z_STREAM_ERROR) {
            std::string msg = zs.msg ? zs.msg : "error " + std::to_string(rc);
            inflateEnd(&zs);
            throw Error(file, "bad " + describe + " stream: " + msg);
        }
        if (rc == Z_BUF_ERROR && zs.avail_in == 0 && inPos >= compressed.size()) {
            inflateEnd(&zs);
            throw Error(file, "truncated " + describe + " stream: it ends after " + std::to_string(outPos) +
                                  " of the expected " + std::to_string(expected) + " bytes");
        }
    }
    inflateEnd(&zs);
    if (tooLarge)
        throw Error(file, "bad " + describe + " stream: it inflates to more than the expected " +
                              std::to_string(expected) + " bytes");
    if (outPos != expected)
        throw Error(file, describe + " data inflates to " + std::to_string(outPos) + " bytes, but " +
                              std::to_string(expected) + " bytes are expected");
    return out;
}

namespace {

template <class T, class Bits> void decodeTyped(const std::byte* src, size_t n, bool swap, float* dst) {
    static_assert(sizeof(T) == sizeof(Bits));
    for (size_t i = 0; i < n; ++i) {
        Bits bits;
        std::memcpy(&bits, src + i * sizeof(T), sizeof(T));
        if constexpr (sizeof(Bits) == 2) {
            if (swap) bits = Bits(__builtin_bswap16(bits));
        } else if constexpr (sizeof(Bits) == 4) {
            if (swap) bits = __builtin_bswap32(bits);
        }
        T v;
        std::memcpy(&v, &bits, sizeof(T));
        dst[i] = float(v);
    }
}

std::string voxelText(size_t index, const std::array<int, 3>& dims) {
    size_t nx = size_t(dims[0]), ny = size_t(dims[1]);
    std::string s = std::to_string(index);
    s.append(" = (").append(std::to_string(index % nx)).append(",").append(std::to_string((index / nx) % ny));
    s.append(",").append(std::to_string(index / (nx * ny))).append(")");
    return s;
}

// Throws `makeError(message)` when values holds NaN / Inf.
template <class MakeError>
void checkFinite(std::span<const float> values, const std::array<int, 3>& dims, MakeError makeError) {
    size_t bad = 0, first = 0;
    for (size_t i = 0; i < values.size(); ++i) {
        if (!std::isfinite(values[i])) {
            if (bad == 0) first = i;
            ++bad;
        }
    }
    if (bad > 0)
        makeError(std::to_string(bad) + " NaN/Inf value" + (bad == 1 ? "" : "s") +
                  " in float data (first at voxel " + voxelText(first, dims) + ")");
}

} // namespace

std::vector<float> decodeValues(std::span<const std::byte> bytes, VoxelType type, bool bigEndian,
                                const std::array<int, 3>& dims, const fs::path& file) {
    size_t n = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);
    if (bytes.size() != n * voxelSize(type))
        throw Error(file, "has " + std::to_string(bytes.size()) + " bytes of voxel data, but " +
                              expectedBytesText(dims, type) + " are needed");
    bool swap = bigEndian != (std::endian::native == std::endian::big);
    std::vector<float> values(n);
    switch (type) {
    case VoxelType::UInt8:
        decodeTyped<uint8_t, uint8_t>(bytes.data(), n, false, values.data());
        break;
    case VoxelType::UInt16:
        decodeTyped<uint16_t, uint16_t>(bytes.data(), n, swap, values.data());
        break;
    case VoxelType::Int16:
        decodeTyped<int16_t, uint16_t>(bytes.data(), n, swap, values.data());
        break;
    case VoxelType::Float32:
        decodeTyped<float, uint32_t>(bytes.data(), n, swap, values.data());
        checkFinite(values, dims, [&](const std::string& msg) { throw Error(file, msg); });
        break;
    }
    return values;
}

std::string dimsText(const std::array<int, 3>& dims) {
    std::string s = std::to_string(dims[0]);
    s.append("x").append(std::to_string(dims[1])).append("x").append(std::to_string(dims[2]));
    return s;
}

std::string expectedBytesText(const std::array<int, 3>& dims, VoxelType type) {
    size_t n = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]) * voxelSize(type);
    std::string s = dimsText(dims);
    s.append(" ").append(toString(type)).append(" = ").append(std::to_string(n)).append(" bytes");
    return s;
}

Volume volumeFromOwnedValues(std::vector<float>&& values, std::array<int, 3> dims,
                             std::array<float, 3> spacing, VoxelType sourceType,
                             const VolumeLoadOptions& options, std::string name) {
    auto fail = [&](const std::string& msg) { throw Error("volume '" + name + "': " + msg); };
    for (int d : dims)
        if (d <= 0) fail("dims must be positive, got " + dimsText(dims));
    size_t n = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);
    if (values.size() != n) fail(std::to_string(values.size()) + " values given for dims " + dimsText(dims));
    for (float s : spacing)
        if (!(s > 0) || !std::isfinite(s)) fail("spacing must be positive and finite");
    checkFinite(values, dims, fail);

    float lo = values[0], hi = values[0];
    for (float v : values) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    ValueWindow window;
    if (options.window) {
        window = *options.window;
        if (!std::isfinite(window.low) || !std::isfinite(window.high) || !(window.high > window.low))
            fail("value window must have finite high > low, got low " + std::to_string(window.low) +
                 ", high " + std::to_string(window.high));
    } else {
        // A constant volume gets a unit-wide window; at magnitudes where lo + 1 == lo (float values
        // beyond 2^53) the width grows with |lo| so that the scale below stays finite.
        window = {double(lo),
                  hi > lo ? double(hi) : double(lo) + std::max(1.0, std::abs(double(lo)) * 0x1p-20)};
    }

    Volume vol;
    vol.dims = dims;
    vol.spacing = spacing;
    vol.sourceType = sourceType;
    vol.sourceRange = {double(lo), double(hi)};
    vol.window = window;
    vol.name = std::move(name);
    vol.histogram.assign(256, 0);
    const double low = window.low, scale = 1.0 / (window.high - window.low);
    uint64_t* hist = vol.histogram.data();
    for (float& v : values) {
        // NaN-safe: a window narrower than a double can resolve makes the scale infinite, and
        // 0 * inf at the window's low end is NaN (the campaign's fuzz_volume_nrrd and
        // fuzz_volume_metaimage finding: int(NaN) below is undefined); such values map to 0.
        double t = (double(v) - low) * scale;
        t = t > 0 ? std::min(t, 1.0) : 0.0;
        hist[std::min(int(t * 256.0), 255)]++;
        v = float(t);
    }
    vol.data = std::move(values);
    return vol;
}

std::string_view trim(std::string_view s) {
    size_t b = 0, e = s.size();
    while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '\n'))
        ++b;
    while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '\n'))
        --e;
    return s.substr(b, e - b);
}

std::string lower(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return r;
}

std::vector<std::string_view> splitWords(std::string_view s) {
    std::vector<std::string_view> words;
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r'))
            ++i;
        size_t b = i;
        while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
            ++i;
        if (i > b) words.push_back(s.substr(b, i - b));
    }
    return words;
}

bool parseInt(std::string_view s, long long& out) {
    if (!s.empty() && s[0] == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    if (ec == std::errc::result_out_of_range) {
        out = s[0] == '-' ? std::numeric_limits<long long>::min() : std::numeric_limits<long long>::max();
        return p == s.data() + s.size();
    }
    return ec == std::errc() && p == s.data() + s.size();
}

bool parseDouble(std::string_view s, double& out) {
    if (!s.empty() && s[0] == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && p == s.data() + s.size();
}

} // namespace volumeio

using namespace volumeio;

bool allowDataOutsideSidecarFromEnvironment() {
    const char* v = std::getenv("EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR");
    return v && std::string_view(v) == "1";
}

Volume volumeFromValues(std::span<const float> values, std::array<int, 3> dims, std::array<float, 3> spacing,
                        VoxelType sourceType, const VolumeLoadOptions& options, std::string name) {
    return volumeFromOwnedValues(std::vector<float>(values.begin(), values.end()), dims, spacing, sourceType,
                                 options, std::move(name));
}

Volume loadVolume(const fs::path& path, const VolumeLoadOptions& options) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) return loadDicomSeries(path, options);
    std::string ext = lower(path.extension().string());
    if (ext == ".json") return loadRawJson(path, options);
    if (ext == ".nrrd" || ext == ".nhdr") return loadNrrd(path, options);
    if (ext == ".mhd" || ext == ".mha") return loadMetaImage(path, options);
    if (ext == ".vdb") return loadOpenVdb(path, options);
    if (ext == ".nii" || (ext == ".gz" && lower(path.stem().extension().string()) == ".nii"))
        return loadNifti(path, options);
    if (ext == ".vti") return loadVti(path, options);
    if (ext == ".dcm" || ext == ".ima") return loadDicomSeries(path, options);
    // DICOM slices often have no extension (IM0001): the "DICM" marker after the 128-byte preamble.
    if (std::ifstream in(path, std::ios::binary); in) {
        char head[132] = {};
        if (in.read(head, sizeof(head)) && std::memcmp(head + 128, "DICM", 4) == 0)
            return loadDicomSeries(path, options);
    }
    throw Error(path, "unknown volume file extension '" + path.extension().string() +
                          "' (expected .json, .nrrd, .nhdr, .mhd, .mha, .vdb, .nii, .nii.gz, .vti, .dcm "
                          "or a DICOM folder)");
}

namespace {

using nlohmann::json;

VoxelType parseJsonType(const std::string& t, const fs::path& file) {
    if (t == "uint8") return VoxelType::UInt8;
    if (t == "uint16") return VoxelType::UInt16;
    if (t == "int16") return VoxelType::Int16;
    if (t == "float32") return VoxelType::Float32;
    throw Error(file, "unknown voxel type '" + t + "' (expected uint8, uint16, int16 or float32)");
}

const json& requireKey(const json& doc, const char* key, const fs::path& file) {
    auto it = doc.find(key);
    if (it == doc.end())
        throw Error(file, std::string("malformed JSON sidecar: missing key \"") + key + "\"");
    return *it;
}

[[noreturn]] void wrongType(const char* key, const char* expected, const fs::path& file) {
    throw Error(file, std::string("malformed JSON sidecar: \"") + key + "\" must be " + expected);
}

} // namespace

Volume loadRawJson(const fs::path& jsonPath, const VolumeLoadOptions& options) {
    checkWindow(options, jsonPath);
    std::vector<std::byte> text = readFileBytes(jsonPath, "volume JSON sidecar");
    json doc;
    try {
        doc = json::parse(reinterpret_cast<const char*>(text.data()),
                          reinterpret_cast<const char*>(text.data()) + text.size());
    } catch (const json::exception& e) {
        throw Error(jsonPath, std::string("malformed JSON: ") + e.what());
    }
    if (!doc.is_object()) throw Error(jsonPath, "malformed JSON sidecar: the top level must be an object");

    const json& jd = requireKey(doc, "dims", jsonPath);
    if (!jd.is_array() || jd.size() != 3) wrongType("dims", "an array of 3 integers", jsonPath);
    std::array<long long, 3> rawDims{};
    for (int i = 0; i < 3; ++i) {
        if (!jd[size_t(i)].is_number_integer()) wrongType("dims", "an array of 3 integers", jsonPath);
        if (jd[size_t(i)].is_number_unsigned() && jd[size_t(i)].get<uint64_t>() > uint64_t(LLONG_MAX))
            rawDims[size_t(i)] = LLONG_MAX;
        else
            rawDims[size_t(i)] = jd[size_t(i)].get<long long>();
    }
    std::array<int, 3> dims = checkDims(rawDims, jsonPath);

    const json& jt = requireKey(doc, "type", jsonPath);
    if (!jt.is_string()) wrongType("type", "a string (uint8, uint16, int16 or float32)", jsonPath);
    VoxelType type = parseJsonType(jt.get<std::string>(), jsonPath);

    bool bigEndian = false;
    if (auto it = doc.find("endian"); it != doc.end()) {
        if (!it->is_string()) wrongType("endian", "\"little\" or \"big\"", jsonPath);
        std::string e = it->get<std::string>();
        if (e == "big")
            bigEndian = true;
        else if (e != "little")
            wrongType("endian", "\"little\" or \"big\"", jsonPath);
    }

    std::array<float, 3> spacing{1, 1, 1};
    if (auto it = doc.find("spacing"); it != doc.end()) {
        if (!it->is_array() || it->size() != 3)
            wrongType("spacing", "an array of 3 positive numbers", jsonPath);
        for (int i = 0; i < 3; ++i) {
            const json& s = (*it)[size_t(i)];
            if (!s.is_number() || !(s.get<double>() > 0) || !(s.get<double>() <= 3.0e38))
                wrongType("spacing", "an array of 3 positive numbers", jsonPath);
            spacing[size_t(i)] = float(s.get<double>());
        }
    }

    const json& jr = requireKey(doc, "raw_file", jsonPath);
    if (!jr.is_string() || jr.get<std::string>().empty())
        wrongType("raw_file", "a non-empty string", jsonPath);
    fs::path rawPath = resolveDataFile(jsonPath, jr.get<std::string>(), options, "raw_file");

    std::vector<std::byte> bytes =
        readFileBytes(rawPath, "raw file named by " + jsonPath.filename().string());
    size_t need = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]) * voxelSize(type);
    if (bytes.size() != need)
        throw Error(rawPath, "file size " + std::to_string(bytes.size()) + " bytes does not match " +
                                 jsonPath.filename().string() + ": " + expectedBytesText(dims, type));
    std::vector<float> values = decodeValues(bytes, type, bigEndian, dims, rawPath);
    bytes = {};
    return volumeFromOwnedValues(std::move(values), dims, spacing, type, options, jsonPath.stem().string());
}

} // namespace eigenpack
