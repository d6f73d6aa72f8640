// MetaImage reader (ITK MetaIO: itk.org/Wiki/ITK/MetaIO/Documentation) for 3D scalar images:
// "Tag = Value" lines ended by ElementDataFile, which is LOCAL (.mha: the data follow that line)
// or the name of a detached data file (.mhd).
#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <cmath>
#include <map>
#include <zlib.h>

namespace eigenpack {
namespace fs = std::filesystem;
using namespace volumeio;

namespace {

struct MetaHeader {
    std::map<std::string, std::string> tags; // lower-case tag -> value
    size_t dataOffset = 0;                   // where LOCAL data start in the file
};

[[noreturn]] void malformed(const fs::path& file, const std::string& what) {
    throw Error(file, "malformed MetaImage header: " + what);
}

MetaHeader parseHeader(std::span<const std::byte> bytes, const fs::path& file) {
    std::string_view all(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    MetaHeader h;
    size_t pos = 0;
    int lineNo = 0;
    while (pos < all.size()) {
        size_t eol = all.find('\n', pos);
        size_t next = eol == std::string_view::npos ? all.size() : eol + 1;
        std::string_view line = trim(all.substr(pos, next - pos));
        pos = next;
        ++lineNo;
        if (line.empty()) continue;
        bool binary = false;
        for (char c : line)
            if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f) binary = true;
        if (binary)
            malformed(file, "line " + std::to_string(lineNo) +
                                " holds binary data: missing ElementDataFile before the data?");
        size_t eq = line.find('=');
        if (eq == std::string_view::npos)
            malformed(file, "line " + std::to_string(lineNo) + " '" + std::string(line.substr(0, 80)) +
                                "' is not 'Tag = Value'");
        std::string tag = lower(trim(line.substr(0, eq)));
        if (tag.empty()) malformed(file, "line " + std::to_string(lineNo) + " has no tag before '='");
        h.tags[tag] = std::string(trim(line.substr(eq + 1)));
        if (tag == "elementdatafile") {
            h.dataOffset = pos;
            return h;
        }
    }
    if (h.tags.empty()) throw Error(file, "not a MetaImage file: no 'Tag = Value' lines");
    malformed(file, "missing ElementDataFile (it must be the last tag)");
}

const std::string* tag(const MetaHeader& h, std::initializer_list<const char*> names) {
    for (const char* n : names)
        if (auto it = h.tags.find(n); it != h.tags.end()) return &it->second;
    return nullptr;
}

const std::string& requireTag(const MetaHeader& h, const char* lowerName, const char* displayName,
                              const fs::path& file) {
    const std::string* v = tag(h, {lowerName});
    if (!v) malformed(file, std::string("missing required tag ") + displayName);
    return *v;
}

bool parseBool(const std::string& value, const char* name, const fs::path& file) {
    std::string v = lower(value);
    if (v == "true" || v == "1") return true;
    if (v == "false" || v == "0") return false;
    malformed(file, std::string(name) + " must be True or False, got '" + value + "'");
}

VoxelType parseType(const std::string& value, const fs::path& file) {
    std::string t = lower(value);
    if (t == "met_uchar") return VoxelType::UInt8;
    if (t == "met_ushort") return VoxelType::UInt16;
    if (t == "met_short") return VoxelType::Int16;
    if (t == "met_float") return VoxelType::Float32;
    throw Error(file, "unsupported MetaImage ElementType '" + value +
                          "' (supported: MET_UCHAR, MET_USHORT, MET_SHORT, MET_FLOAT)");
}

} // namespace

Volume loadMetaImage(const fs::path& path, const VolumeLoadOptions& options) {
    checkWindow(options, path);
    std::vector<std::byte> fileBytes = readFileBytes(path, "MetaImage file");
    MetaHeader h = parseHeader(fileBytes, path);

    if (const std::string* o = tag(h, {"objecttype"}); o && lower(*o) != "image")
        throw Error(path, "MetaImage ObjectType '" + *o + "' is not supported (need Image)");
    long long ndims;
    if (!parseInt(requireTag(h, "ndims", "NDims", path), ndims)) malformed(path, "NDims must be an integer");
    if (ndims != 3)
        throw Error(path, "MetaImage NDims " + std::to_string(ndims) + " is not supported (need 3)");

    auto sizeWords = splitWords(requireTag(h, "dimsize", "DimSize", path));
    if (sizeWords.size() != 3) malformed(path, "DimSize must give 3 integers");
    std::array<long long, 3> rawDims{};
    for (int i = 0; i < 3; ++i)
        if (!parseInt(sizeWords[size_t(i)], rawDims[size_t(i)]))
            malformed(path, "DimSize must give 3 integers");
    std::array<int, 3> dims = checkDims(rawDims, path);

    VoxelType type = parseType(requireTag(h, "elementtype", "ElementType", path), path);

    std::array<float, 3> spacing{1, 1, 1};
    if (const std::string* s = tag(h, {"elementspacing", "elementsize"})) {
        auto words = splitWords(*s);
        if (words.size() != 3)
            malformed(path, "ElementSpacing must give 3 positive numbers, got '" + *s + "'");
        for (int i = 0; i < 3; ++i) {
            double d;
            if (!parseDouble(words[size_t(i)], d) || !std::isfinite(d) || !(d > 0))
                malformed(path, "ElementSpacing must give 3 positive numbers, got '" + *s + "'");
            spacing[size_t(i)] = float(d);
        }
    }
    if (const std::string* c = tag(h, {"elementnumberofchannels"}); c && trim(*c) != "1")
        throw Error(path, "MetaImage ElementNumberOfChannels " + *c + " is not supported (need 1)");
    if (const std::string* b = tag(h, {"binarydata"}); b && !parseBool(*b, "BinaryData", path))
        throw Error(path, "ASCII MetaImage data (BinaryData = False) is not supported");

    bool bigEndian = false;
    if (const std::string* m = tag(h, {"binarydatabyteordermsb", "elementbyteordermsb", "byteordermsb"}))
        bigEndian = parseBool(*m, "BinaryDataByteOrderMSB", path);
    bool compressed = false;
    if (const std::string* c = tag(h, {"compresseddata"})) compressed = parseBool(*c, "CompressedData", path);
    long long compressedSize = -1, headerSize = 0;
    if (const std::string* c = tag(h, {"compresseddatasize"}))
        if (!parseInt(*c, compressedSize) || compressedSize < 0)
            malformed(path, "CompressedDataSize must be a non-negative integer");
    if (const std::string* c = tag(h, {"headersize"}))
        if (!parseInt(*c, headerSize) || headerSize < -1)
            malformed(path, "HeaderSize must be an integer >= -1");
    if (headerSize == -1 && compressed)
        malformed(path, "HeaderSize = -1 is not allowed with compressed data");

    const std::string& dataFile = h.tags.at("elementdatafile");
    fs::path dataPath = path;
    std::vector<std::byte> detached;
    std::span<const std::byte> data = std::span<const std::byte>(fileBytes).subspan(h.dataOffset);
    if (lower(dataFile) != "local") {
        if (dataFile.empty() || lower(dataFile).starts_with("list") || splitWords(dataFile).size() != 1)
            throw Error(path, "unsupported ElementDataFile '" + dataFile + "' (only LOCAL or a single file)");
        dataPath = resolveDataFile(path, dataFile, options, "ElementDataFile");
        detached = readFileBytes(dataPath, "data file named by " + path.filename().string());
        data = std::span<const std::byte>(detached);
    }

    const size_t need = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]) * voxelSize(type);
    if (headerSize == -1) {
        // MetaIO: HeaderSize = -1 means the data are the last bytes of the file.
        if (data.size() < need)
            throw Error(dataPath, "has " + std::to_string(data.size()) + " bytes of data, fewer than the " +
                                      expectedBytesText(dims, type) + " needed");
        data = data.subspan(data.size() - need);
    } else {
        if (size_t(headerSize) > data.size())
            throw Error(dataPath, "HeaderSize skips past the end of the data");
        data = data.subspan(size_t(headerSize));
    }
    std::vector<std::byte> inflated;
    if (compressed) {
        if (compressedSize >= 0) {
            if (size_t(compressedSize) > data.size())
                throw Error(dataPath, "CompressedDataSize " + std::to_string(compressedSize) +
                                          " exceeds the " + std::to_string(data.size()) + " bytes present");
            data = data.first(size_t(compressedSize));
        }
        // 32 + MAX_WBITS: MetaIO writes zlib streams; accept gzip ones too.
        inflated = inflateExactly(data, need, 32 + MAX_WBITS, dataPath, "zlib");
        data = std::span<const std::byte>(inflated);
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
