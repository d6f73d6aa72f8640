// NRRD reader for 3D scalar volumes, after the NRRD0005 format definition
// (teem.sourceforge.net/nrrd/format.html): a "NRRD000x" magic line, "field: value" lines,
// "key:=value" pairs (ignored) and "#" comments, ended by a blank line; the data follow
// (attached) or sit in the file named by "data file" (detached, e.g. .nhdr).
#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <cmath>
#include <cstring>
#include <map>
#include <zlib.h>

namespace eigenpack {
namespace fs = std::filesystem;
using namespace volumeio;

namespace {

struct NrrdHeader {
    std::map<std::string, std::string> fields; // lower-case identifier -> value
    size_t dataOffset = 0;                     // where attached data start in the file
};

[[noreturn]] void malformed(const fs::path& file, const std::string& what) {
    throw Error(file, "malformed NRRD header: " + what);
}

NrrdHeader parseHeader(std::span<const std::byte> bytes, const fs::path& file) {
    const char* text = reinterpret_cast<const char*>(bytes.data());
    std::string_view all(text, bytes.size());
    NrrdHeader h;
    size_t pos = 0;
    int lineNo = 0;
    bool ended = false;
    while (pos < all.size()) {
        size_t eol = all.find('\n', pos);
        size_t next = eol == std::string_view::npos ? all.size() : eol + 1;
        std::string_view line = all.substr(pos, next - pos);
        if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos = next;
        ++lineNo;
        if (lineNo == 1) {
            if (line.size() != 8 || line.substr(0, 7) != "NRRD000" || line[7] < '1' || line[7] > '9')
                throw Error(file, "not a NRRD file: the first line must be the magic NRRD000x");
            continue;
        }
        if (line.empty()) {
            ended = true;
            break;
        }
        if (line[0] == '#') continue;
        size_t colon = line.find(": ");
        size_t pair = line.find(":=");
        if (pair != std::string_view::npos && (colon == std::string_view::npos || pair < colon)) continue;
        if (colon == std::string_view::npos)
            malformed(file, "line " + std::to_string(lineNo) + " '" + std::string(line) +
                                "' is not 'field: value'");
        std::string key = lower(trim(line.substr(0, colon)));
        if (h.fields.count(key)) malformed(file, "field '" + key + "' appears twice");
        h.fields[key] = std::string(trim(line.substr(colon + 2)));
    }
    if (lineNo == 0) throw Error(file, "not a NRRD file: it is empty");
    h.dataOffset = pos;
    if (!ended && !h.fields.count("data file") && !h.fields.count("datafile"))
        malformed(file, "no blank line ends the header and no 'data file' is given");
    return h;
}

const std::string* field(const NrrdHeader& h, std::initializer_list<const char*> names) {
    for (const char* n : names)
        if (auto it = h.fields.find(n); it != h.fields.end()) return &it->second;
    return nullptr;
}

const std::string& requireField(const NrrdHeader& h, const char* name, const fs::path& file) {
    const std::string* v = field(h, {name});
    if (!v) malformed(file, std::string("missing required field '") + name + "'");
    return *v;
}

VoxelType parseType(const std::string& value, const fs::path& file) {
    std::string t = lower(value);
    for (const char* s : {"uchar", "unsigned char", "uint8", "uint8_t"})
        if (t == s) return VoxelType::UInt8;
    for (const char* s : {"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"})
        if (t == s) return VoxelType::UInt16;
    for (const char* s : {"short", "short int", "signed short", "signed short int", "int16", "int16_t"})
        if (t == s) return VoxelType::Int16;
    if (t == "float") return VoxelType::Float32;
    throw Error(file,
                "unsupported NRRD type '" + value + "' (supported: uchar, ushort, short, float and aliases)");
}

// "(1,0,0) (0,1.5,0) (0,0,2)" -> the vector lengths; "none" entries are skipped (non-spatial axes).
std::array<float, 3> parseSpaceDirections(const std::string& value, const fs::path& file) {
    std::vector<float> lengths;
    std::string_view s(value);
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t'))
            ++i;
        if (i >= s.size()) break;
        if (s.substr(i, 4) == "none") {
            i += 4;
            continue;
        }
        if (s[i] != '(')
            malformed(file, "'space directions' must be vectors like (1,0,0), got '" + value + "'");
        size_t close = s.find(')', i);
        if (close == std::string_view::npos) malformed(file, "'space directions' has an unclosed '('");
        std::string_view inner = s.substr(i + 1, close - i - 1);
        double sum = 0;
        size_t b = 0;
        while (b <= inner.size()) {
            size_t comma = inner.find(',', b);
            if (comma == std::string_view::npos) comma = inner.size();
            double c;
            if (!parseDouble(trim(inner.substr(b, comma - b)), c) || !std::isfinite(c))
                malformed(file, "'space directions' has a bad component in '(" + std::string(inner) + ")'");
            sum += c * c;
            b = comma + 1;
        }
        lengths.push_back(float(std::sqrt(sum)));
        i = close + 1;
    }
    if (lengths.size() != 3) malformed(file, "'space directions' must give 3 vectors, got '" + value + "'");
    for (float l : lengths)
        if (!(l > 0)) malformed(file, "'space directions' has a zero-length vector");
    return std::array<float, 3>{lengths[0], lengths[1], lengths[2]};
}

std::array<float, 3> parseSpacings(const std::string& value, const fs::path& file) {
    auto words = splitWords(value);
    if (words.size() != 3) malformed(file, "'spacings' must give 3 numbers, got '" + value + "'");
    std::array<float, 3> out{};
    for (int i = 0; i < 3; ++i) {
        std::string w = lower(words[size_t(i)]);
        double d;
        if (w == "nan") {
            d = 1; // NRRD's "no spacing" for an axis
        } else if (!parseDouble(w, d) || !std::isfinite(d) || d == 0) {
            malformed(file, "'spacings' must be non-zero numbers, got '" + value + "'");
        }
        out[size_t(i)] = float(std::fabs(d));
    }
    return out;
}

} // namespace

Volume loadNrrd(const fs::path& path, const VolumeLoadOptions& options) {
    checkWindow(options, path);
    std::vector<std::byte> fileBytes = readFileBytes(path, "NRRD file");
    NrrdHeader h = parseHeader(fileBytes, path);

    VoxelType type = parseType(requireField(h, "type", path), path);
    long long dimension;
    if (!parseInt(requireField(h, "dimension", path), dimension))
        malformed(path, "'dimension' must be an integer");
    if (dimension != 3)
        throw Error(path, "NRRD dimension " + std::to_string(dimension) + " is not supported (need 3)");

    auto sizeWords = splitWords(requireField(h, "sizes", path));
    if (sizeWords.size() != 3) malformed(path, "'sizes' must give 3 integers");
    std::array<long long, 3> rawDims{};
    for (int i = 0; i < 3; ++i)
        if (!parseInt(sizeWords[size_t(i)], rawDims[size_t(i)]))
            malformed(path, "'sizes' must give 3 integers");
    std::array<int, 3> dims = checkDims(rawDims, path);

    std::array<float, 3> spacing{1, 1, 1};
    if (const std::string* sd = field(h, {"space directions"}))
        spacing = parseSpaceDirections(*sd, path);
    else if (const std::string* sp = field(h, {"spacings"}))
        spacing = parseSpacings(*sp, path);

    bool bigEndian = false;
    if (const std::string* e = field(h, {"endian"})) {
        std::string v = lower(*e);
        if (v == "big")
            bigEndian = true;
        else if (v != "little")
            malformed(path, "'endian' must be little or big, got '" + *e + "'");
    }

    std::string encoding = lower(requireField(h, "encoding", path));
    bool gzip = encoding == "gzip" || encoding == "gz";
    if (!gzip && encoding != "raw")
        throw Error(path, "unsupported NRRD encoding '" + encoding + "' (supported: raw, gzip)");

    long long lineSkip = 0, byteSkip = 0;
    if (const std::string* v = field(h, {"line skip", "lineskip"}))
        if (!parseInt(*v, lineSkip) || lineSkip < 0)
            malformed(path, "'line skip' must be a non-negative integer");
    if (const std::string* v = field(h, {"byte skip", "byteskip"}))
        if (!parseInt(*v, byteSkip) || byteSkip < -1) malformed(path, "'byte skip' must be an integer >= -1");
    if (byteSkip == -1 && gzip) malformed(path, "'byte skip: -1' is only allowed with raw encoding");

    // The data: after the header, or in the detached file.
    fs::path dataPath = path;
    std::vector<std::byte> detached;
    std::span<const std::byte> data(fileBytes);
    data = data.subspan(h.dataOffset);
    if (const std::string* df = field(h, {"data file", "datafile"})) {
        if (df->empty() || lower(*df).starts_with("list") || splitWords(*df).size() != 1)
            throw Error(path,
                        "unsupported 'data file: " + *df + "' (only a single detached file is supported)");
        dataPath = resolveDataFile(path, *df, options, "'data file'");
        detached = readFileBytes(dataPath, "data file named by " + path.filename().string());
        data = std::span<const std::byte>(detached);
    }
    for (long long l = 0; l < lineSkip; ++l) {
        const char* b = reinterpret_cast<const char*>(data.data());
        // An empty detached file has no data pointer: memchr must not see it (undefined behaviour).
        const void* nl = data.empty() ? nullptr : std::memchr(b, '\n', data.size());
        if (!nl)
            throw Error(dataPath,
                        "'line skip: " + std::to_string(lineSkip) + "' skips past the end of the data");
        data = data.subspan(size_t(static_cast<const char*>(nl) - b) + 1);
    }

    const size_t need = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]) * voxelSize(type);
    std::vector<std::byte> inflated;
    if (gzip) {
        if (size_t(byteSkip) > data.size())
            throw Error(dataPath, "'byte skip' skips past the end of the data");
        data = data.subspan(size_t(byteSkip));
        inflated = inflateExactly(data, need, 16 + MAX_WBITS, dataPath, "gzip");
        data = std::span<const std::byte>(inflated);
    } else if (byteSkip == -1) {
        // NRRD: "byte skip: -1" means the data are the last bytes of the file.
        if (data.size() < need)
            throw Error(dataPath, "has " + std::to_string(data.size()) + " bytes of data, fewer than the " +
                                      expectedBytesText(dims, type) + " needed");
        data = data.subspan(data.size() - need);
    } else {
        if (size_t(byteSkip) > data.size())
            throw Error(dataPath, "'byte skip' skips past the end of the data");
        data = data.subspan(size_t(byteSkip));
    }
    if (data.size() != need)
        throw Error(dataPath, "data size " + std::to_string(data.size()) +
                                  " bytes does not match the header: " + expectedBytesText(dims, type));
    std::vector<float> values = decodeValues(data, type, bigEndian, dims, dataPath);
    fileBytes = {};
    detached = {};
    inflated = {};
    return volumeFromOwnedValues(std::move(values), dims, spacing, type, options, path.stem().string());
}

} // namespace eigenpack
