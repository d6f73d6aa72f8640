// VTK XML ImageData reader (.vti; the format of vtkXMLImageDataWriter, docs at
// docs.vtk.org/en/latest/design_documents/VTKFileFormats.html). A small tag scanner, no XML
// library: the header is plain XML, and the appended section (after "<AppendedData ...>_")
// holds raw bytes that must not be parsed as XML.
//
// Binary blocks: a header of UInt32 or UInt64 words (header_type) in the file's byte order.
// Uncompressed: [nbytes] then the data. vtkZLibDataCompressor: [nblocks][blocksize][last block
// size, 0 = full][compressed size of each block], then the zlib blocks back to back. Inline
// ("binary") blocks are base64; VTK encodes header and data as separate base64 runs, other
// writers as one: decoding four characters at a time with per-group padding reads both.
#include "VolumeAxes.h"
#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <cmath>
#include <map>
#include <optional>
#include <zlib.h>

namespace eigenpack {
namespace fs = std::filesystem;
using namespace volumeio;

namespace {

constexpr unsigned long long kMaxDeflateRatio = 1032; // deflate's best case; more is a lying header

struct Element {
    std::string name;
    std::map<std::string, std::string> attributes;
    size_t contentBegin = 0; // just past the start tag's '>'
    size_t contentEnd = 0;   // the '<' of the matching end tag (DataArray only)
    std::string parent;      // PointData / CellData for a DataArray
};

[[noreturn]] void malformed(const fs::path& file, const std::string& what) {
    throw Error(file, "malformed VTK ImageData file: " + what);
}

const std::string* attr(const Element& e, const char* name) {
    auto it = e.attributes.find(name);
    return it == e.attributes.end() ? nullptr : &it->second;
}

// Scans start tags in [0, end) of `text`. Attributes: name="value" or name='value'.
std::vector<Element> scanElements(std::string_view text, const fs::path& file) {
    std::vector<Element> out;
    std::vector<std::string> stack;
    size_t pos = 0;
    while (true) {
        size_t lt = text.find('<', pos);
        if (lt == std::string_view::npos) break;
        if (text.substr(lt, 4) == "<!--") {
            size_t e = text.find("-->", lt + 4);
            if (e == std::string_view::npos) malformed(file, "unterminated comment");
            pos = e + 3;
            continue;
        }
        size_t gt = text.find('>', lt + 1);
        if (gt == std::string_view::npos) malformed(file, "unterminated tag at byte " + std::to_string(lt));
        std::string_view tag = text.substr(lt + 1, gt - lt - 1);
        pos = gt + 1;
        if (tag.empty() || tag[0] == '?' || tag[0] == '!') continue;
        if (tag[0] == '/') {
            std::string name(trim(tag.substr(1)));
            if (!stack.empty() && stack.back() == name) stack.pop_back();
            if (name == "DataArray")
                for (auto it = out.rbegin(); it != out.rend(); ++it)
                    if (it->name == "DataArray" && it->contentEnd == 0) {
                        it->contentEnd = lt;
                        break;
                    }
            continue;
        }
        bool selfClosing = tag.back() == '/';
        if (selfClosing) tag.remove_suffix(1);
        Element e;
        size_t i = 0;
        while (i < tag.size() && !std::isspace(static_cast<unsigned char>(tag[i])))
            ++i;
        e.name = std::string(tag.substr(0, i));
        while (i < tag.size()) {
            while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i])))
                ++i;
            if (i >= tag.size()) break;
            size_t eq = tag.find('=', i);
            if (eq == std::string_view::npos)
                malformed(file, "attribute without a value in <" + e.name + ">");
            std::string key(trim(tag.substr(i, eq - i)));
            size_t q = eq + 1;
            while (q < tag.size() && std::isspace(static_cast<unsigned char>(tag[q])))
                ++q;
            if (q >= tag.size() || (tag[q] != '"' && tag[q] != '\''))
                malformed(file, "attribute " + key + " of <" + e.name + "> is not quoted");
            size_t close = tag.find(tag[q], q + 1);
            if (close == std::string_view::npos)
                malformed(file, "attribute " + key + " of <" + e.name + "> is not closed");
            e.attributes[key] = std::string(tag.substr(q + 1, close - q - 1));
            i = close + 1;
        }
        e.contentBegin = gt + 1;
        if (!stack.empty()) e.parent = stack.back();
        if (selfClosing && e.name == "DataArray") e.contentEnd = e.contentBegin;
        out.push_back(std::move(e));
        if (!selfClosing) stack.push_back(out.back().name);
    }
    return out;
}

int base64Value(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

// Four characters at a time; '=' padding ends its group only, so concatenated runs decode too.
// Whitespace is skipped; anything else ends the run (`stopAtOther`) or is an error.
std::vector<unsigned char> decodeBase64(std::string_view text, bool stopAtOther, const fs::path& file) {
    std::vector<unsigned char> out;
    out.reserve(text.size() / 4 * 3 + 3);
    int group[4];
    int filled = 0, pad = 0;
    for (char c : text) {
        if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
        int v = base64Value(c);
        if (c == '=') {
            if (filled < 2) malformed(file, "bad base64 data: '=' too early in a group");
            group[filled++] = 0;
            ++pad;
        } else if (v < 0) {
            if (stopAtOther) break;
            malformed(file, std::string("bad base64 data: character '") + c + "'");
        } else {
            if (pad > 0) malformed(file, "bad base64 data: a character after '=' in a group");
            group[filled++] = v;
        }
        if (filled == 4) {
            unsigned bits = unsigned(group[0]) << 18 | unsigned(group[1]) << 12 | unsigned(group[2]) << 6 |
                            unsigned(group[3]);
            out.push_back(static_cast<unsigned char>(bits >> 16));
            if (pad < 2) out.push_back(static_cast<unsigned char>(bits >> 8));
            if (pad < 1) out.push_back(static_cast<unsigned char>(bits));
            filled = pad = 0;
        }
    }
    if (filled != 0) malformed(file, "bad base64 data: length is not a multiple of 4");
    return out;
}

struct VtkType {
    const char* name;
    size_t bytes;
    VoxelType sourceType;
};

constexpr VtkType kTypes[] = {
    {"Int8", 1, VoxelType::Float32},    {"UInt8", 1, VoxelType::UInt8},    {"Int16", 2, VoxelType::Int16},
    {"UInt16", 2, VoxelType::UInt16},   {"Int32", 4, VoxelType::Float32},  {"UInt32", 4, VoxelType::Float32},
    {"Int64", 8, VoxelType::Float32},   {"UInt64", 8, VoxelType::Float32}, {"Float32", 4, VoxelType::Float32},
    {"Float64", 8, VoxelType::Float32},
};

void convertAll(const std::string& type, const unsigned char* src, size_t n, bool swap, float* dst) {
    if (type == "Int8") return decodeAs<int8_t>(src, n, false, dst);
    if (type == "UInt8") return decodeAs<uint8_t>(src, n, false, dst);
    if (type == "Int16") return decodeAs<int16_t>(src, n, swap, dst);
    if (type == "UInt16") return decodeAs<uint16_t>(src, n, swap, dst);
    if (type == "Int32") return decodeAs<int32_t>(src, n, swap, dst);
    if (type == "UInt32") return decodeAs<uint32_t>(src, n, swap, dst);
    if (type == "Int64") return decodeAs<int64_t>(src, n, swap, dst);
    if (type == "UInt64") return decodeAs<uint64_t>(src, n, swap, dst);
    if (type == "Float32") return decodeAs<float>(src, n, swap, dst);
    if (type == "Float64") return decodeAs<double>(src, n, swap, dst);
}

// The header's words (UInt32 / UInt64) in the file's byte order.
class WordReader {
  public:
    WordReader(std::span<const unsigned char> bytes, size_t wordBytes, bool bigEndian, const fs::path& file)
        : mBytes(bytes), mWord(wordBytes), mBig(bigEndian), mFile(file) {}
    unsigned long long at(size_t index) const {
        if ((index + 1) * mWord > mBytes.size())
            malformed(mFile,
                      "binary block header is cut short (" + std::to_string(mBytes.size()) + " bytes)");
        const unsigned char* p = mBytes.data() + index * mWord;
        unsigned long long v = 0;
        for (size_t k = 0; k < mWord; ++k) // most significant byte first
            v = (v << 8) | p[mBig ? k : mWord - 1 - k];
        return v;
    }

  private:
    std::span<const unsigned char> mBytes;
    size_t mWord;
    bool mBig;
    const fs::path& mFile;
};

// The data bytes of one binary block (header + payload, compressed or not), exactly `need` long.
std::vector<unsigned char> blockBytes(std::span<const unsigned char> block, size_t headerBytes,
                                      bool bigEndian, bool zlib, size_t need, const fs::path& file) {
    WordReader w(block, headerBytes, bigEndian, file);
    if (!zlib) {
        unsigned long long nbytes = w.at(0);
        if (nbytes != need)
            throw Error(file, "VTK data array holds " + std::to_string(nbytes) + " bytes, but " +
                                  std::to_string(need) + " are needed");
        if (block.size() - headerBytes < need)
            throw Error(file, "VTK data array is cut short: " + std::to_string(block.size() - headerBytes) +
                                  " of " + std::to_string(need) + " bytes present");
        return {block.begin() + ptrdiff_t(headerBytes), block.begin() + ptrdiff_t(headerBytes + need)};
    }
    const unsigned long long blocks = w.at(0), blockSize = w.at(1), lastSize = w.at(2);
    if (blocks == 0 || blocks > block.size() / headerBytes)
        malformed(file, "compressed block count " + std::to_string(blocks) + " does not fit the " +
                            std::to_string(block.size()) + " bytes present");
    if (blockSize == 0 || lastSize > blockSize) malformed(file, "bad compressed block sizes");
    const unsigned long long last = lastSize == 0 ? blockSize : lastSize;
    if (blockSize > need || (blocks - 1) * blockSize + last != need)
        throw Error(file, "VTK compressed data array inflates to " +
                              std::to_string((blocks - 1) * blockSize + last) + " bytes, but " +
                              std::to_string(need) + " are needed");
    size_t pos = size_t(3 + blocks) * headerBytes;
    unsigned long long compressedTotal = 0;
    for (unsigned long long b = 0; b < blocks; ++b) {
        const unsigned long long c = w.at(size_t(3 + b));
        if (c > block.size()) // also keeps the sum from wrapping
            throw Error(file, "VTK compressed data array is cut short: block " + std::to_string(b) +
                                  " claims " + std::to_string(c) + " bytes");
        compressedTotal += c;
    }
    if (compressedTotal > block.size() - pos)
        throw Error(file, "VTK compressed data array is cut short: its blocks need " +
                              std::to_string(compressedTotal) + " bytes, " +
                              std::to_string(block.size() - pos) + " are present");
    if (need / kMaxDeflateRatio > compressedTotal + 1)
        malformed(file, "compressed blocks of " + std::to_string(compressedTotal) +
                            " bytes cannot inflate to " + std::to_string(need));
    std::vector<unsigned char> out(need);
    size_t outPos = 0;
    for (unsigned long long b = 0; b < blocks; ++b) {
        size_t csize = size_t(w.at(size_t(3 + b)));
        size_t usize = size_t(b + 1 == blocks ? last : blockSize);
        auto in = std::as_bytes(block.subspan(pos, csize));
        std::vector<std::byte> inflated =
            inflateExactly(in, usize, MAX_WBITS, file, "zlib block " + std::to_string(b));
        if (usize > 0) std::memcpy(out.data() + outPos, inflated.data(), usize); // no null source
        outPos += usize;
        pos += csize;
    }
    return out;
}

std::vector<double> parseNumbers(const std::string& text, size_t count, const char* what,
                                 const fs::path& file) {
    auto words = splitWords(text);
    std::vector<double> out;
    for (auto w : words) {
        double v;
        if (!parseDouble(w, v)) malformed(file, std::string(what) + " must be numbers, got '" + text + "'");
        out.push_back(v);
    }
    if (out.size() != count)
        malformed(file,
                  std::string(what) + " must give " + std::to_string(count) + " numbers, got '" + text + "'");
    return out;
}

} // namespace

Volume loadVti(const fs::path& path, const VolumeLoadOptions& options) {
    checkWindow(options, path);
    std::vector<std::byte> fileBytes = readFileBytes(path, "VTK ImageData file");
    std::string_view all(reinterpret_cast<const char*>(fileBytes.data()), fileBytes.size());
    const size_t appendedTag = all.find("<AppendedData");
    std::string_view xml = all.substr(0, appendedTag);
    std::vector<Element> elements = scanElements(xml, path);

    const Element* vtkFile = nullptr;
    const Element* image = nullptr;
    std::vector<const Element*> pieces, arrays;
    const Element* pointData = nullptr;
    const Element* cellData = nullptr;
    for (const Element& e : elements) {
        if (e.name == "VTKFile" && !vtkFile) vtkFile = &e;
        if (e.name == "ImageData" && !image) image = &e;
        if (e.name == "Piece") pieces.push_back(&e);
        if (e.name == "PointData" && !pointData) pointData = &e;
        if (e.name == "CellData" && !cellData) cellData = &e;
        if (e.name == "DataArray" && (e.parent == "PointData" || e.parent == "CellData"))
            arrays.push_back(&e);
    }
    if (!vtkFile) throw Error(path, "not a VTK XML file: no <VTKFile> element");
    if (const std::string* t = attr(*vtkFile, "type"); !t || *t != "ImageData")
        throw Error(path, "VTK XML file of type '" + (t ? *t : std::string()) +
                              "' is not supported (need ImageData)");
    if (!image) malformed(path, "no <ImageData> element");
    if (pieces.size() != 1)
        throw Error(path, "VTK ImageData with " + std::to_string(pieces.size()) +
                              " pieces is not supported (need exactly one)");

    bool bigEndian = false;
    if (const std::string* b = attr(*vtkFile, "byte_order")) {
        if (*b == "BigEndian")
            bigEndian = true;
        else if (*b != "LittleEndian")
            malformed(path, "byte_order must be LittleEndian or BigEndian, got '" + *b + "'");
    }
    const bool swap = bigEndian != (std::endian::native == std::endian::big);
    size_t headerBytes = 4;
    if (const std::string* h = attr(*vtkFile, "header_type")) {
        if (*h == "UInt64")
            headerBytes = 8;
        else if (*h != "UInt32")
            malformed(path, "header_type must be UInt32 or UInt64, got '" + *h + "'");
    }
    bool zlib = false;
    if (const std::string* c = attr(*vtkFile, "compressor"); c && !c->empty()) {
        if (*c != "vtkZLibDataCompressor")
            throw Error(path, "VTK compressor '" + *c + "' is not supported (only vtkZLibDataCompressor)");
        zlib = true;
    }

    const std::string* extentText = attr(*pieces[0], "Extent");
    if (!extentText) extentText = attr(*image, "WholeExtent");
    if (!extentText) malformed(path, "no Extent / WholeExtent");
    std::array<long long, 6> extent{};
    {
        auto words = splitWords(*extentText);
        if (words.size() != 6) malformed(path, "Extent must give 6 integers, got '" + *extentText + "'");
        for (int i = 0; i < 6; ++i)
            if (!parseInt(words[size_t(i)], extent[size_t(i)]) || std::llabs(extent[size_t(i)]) > (1LL << 40))
                malformed(path, "Extent must give 6 integers, got '" + *extentText + "'");
    }
    if (const std::string* whole = attr(*image, "WholeExtent"); whole && trim(*whole) != trim(*extentText)) {
        auto a = splitWords(*whole), b = splitWords(*extentText);
        if (a != b)
            throw Error(path, "VTK ImageData piece Extent '" + *extentText + "' is not the WholeExtent '" +
                                  *whole + "' (pieces of a larger image are not supported)");
    }

    // The array: options.grid by name, else the active scalars, else the first; point data first.
    const Element* array = nullptr;
    bool cells = false;
    auto activeName = [&](const Element* data) -> std::string {
        const std::string* s = data ? attr(*data, "Scalars") : nullptr;
        return s ? *s : std::string();
    };
    std::string names;
    for (const Element* a : arrays) {
        const std::string* n = attr(*a, "Name");
        names += (names.empty() ? "" : ", ") + (n ? *n : std::string("(unnamed)"));
    }
    if (!options.grid.empty()) {
        for (const Element* a : arrays)
            if (const std::string* n = attr(*a, "Name"); n && *n == options.grid && !array) array = a;
        if (!array)
            throw Error(path, "no data array named '" + options.grid +
                                  "' (arrays in the file: " + (names.empty() ? "none" : names) + ")");
    } else {
        for (const char* parent : {"PointData", "CellData"}) {
            std::string active = activeName(std::string(parent) == "PointData" ? pointData : cellData);
            for (const Element* a : arrays)
                if (!array && a->parent == parent && !active.empty())
                    if (const std::string* n = attr(*a, "Name"); n && *n == active) array = a;
            for (const Element* a : arrays)
                if (!array && a->parent == parent) array = a;
        }
        if (!array) throw Error(path, "VTK ImageData holds no point or cell data arrays");
    }
    cells = array->parent == "CellData";
    const std::string arrayName = attr(*array, "Name") ? *attr(*array, "Name") : std::string("(unnamed)");

    std::array<long long, 3> rawDims{};
    for (int a = 0; a < 3; ++a) {
        long long span = extent[size_t(2 * a + 1)] - extent[size_t(2 * a)];
        if (span < 0) malformed(path, "Extent '" + *extentText + "' runs backwards");
        rawDims[size_t(a)] = cells ? std::max(span, 1LL) : span + 1;
    }
    std::array<int, 3> dims = checkDims(rawDims, path);
    const size_t n = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);

    const std::string* typeName = attr(*array, "type");
    const VtkType* type = nullptr;
    for (const VtkType& t : kTypes)
        if (typeName && *typeName == t.name) type = &t;
    if (!type)
        throw Error(path, "VTK data array '" + arrayName + "' has unsupported type '" +
                              (typeName ? *typeName : std::string()) +
                              "' (supported: Int8..UInt64, Float32, Float64)");
    if (const std::string* c = attr(*array, "NumberOfComponents"); c && trim(*c) != "1")
        throw Error(path, "VTK data array '" + arrayName + "' has " + *c +
                              " components; only scalar (1-component) arrays are supported");
    const std::string format = attr(*array, "format") ? *attr(*array, "format") : std::string("ascii");
    const size_t need = n * type->bytes;

    std::vector<float> values;
    if (format == "ascii") {
        std::string_view text = all.substr(array->contentBegin, array->contentEnd - array->contentBegin);
        if (array->contentEnd < array->contentBegin || text.size() + 1 < 2 * n)
            throw Error(path, "VTK ascii data array '" + arrayName + "' is too short for " + dimsText(dims) +
                                  " values");
        values.reserve(n);
        size_t i = 0;
        while (i < text.size()) {
            while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i])))
                ++i;
            size_t b = i;
            while (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i])))
                ++i;
            if (i == b) break;
            std::string_view tok = text.substr(b, i - b);
            double v;
            if (!parseDouble(tok, v))
                malformed(path, "ascii data array '" + arrayName + "' holds '" +
                                    std::string(tok.substr(0, 40)) + "', not a number");
            if (values.size() == n)
                throw Error(path, "VTK ascii data array '" + arrayName + "' holds more than the " +
                                      std::to_string(n) + " values of " + dimsText(dims));
            values.push_back(float(v));
        }
        if (values.size() != n)
            throw Error(path, "VTK ascii data array '" + arrayName + "' holds " +
                                  std::to_string(values.size()) + " values, but " + dimsText(dims) +
                                  " needs " + std::to_string(n));
    } else {
        std::vector<unsigned char> decoded;
        std::span<const unsigned char> block;
        if (format == "binary") {
            if (array->contentEnd < array->contentBegin) malformed(path, "unterminated <DataArray>");
            decoded = decodeBase64(all.substr(array->contentBegin, array->contentEnd - array->contentBegin),
                                   false, path);
            block = decoded;
        } else if (format == "appended") {
            if (appendedTag == std::string_view::npos)
                malformed(path, "data array '" + arrayName + "' is appended, but there is no <AppendedData>");
            size_t tagEnd = all.find('>', appendedTag);
            if (tagEnd == std::string_view::npos) malformed(path, "unterminated <AppendedData>");
            std::vector<Element> app = scanElements(all.substr(appendedTag, tagEnd + 1 - appendedTag), path);
            std::string encoding =
                app.empty() || !attr(app[0], "encoding") ? "raw" : *attr(app[0], "encoding");
            size_t underscore = all.find('_', tagEnd);
            if (underscore == std::string_view::npos) malformed(path, "<AppendedData> has no '_' marker");
            long long offset = 0;
            const std::string* o = attr(*array, "offset");
            if (!o || !parseInt(trim(*o), offset) || offset < 0)
                malformed(path, "appended data array '" + arrayName + "' needs a non-negative offset");
            const size_t start = underscore + 1;
            if (size_t(offset) > all.size() - start)
                throw Error(path, "appended data array '" + arrayName + "' offset " + std::to_string(offset) +
                                      " lies past the end of the file");
            auto rest = std::span<const unsigned char>(
                            reinterpret_cast<const unsigned char*>(all.data()) + start, all.size() - start)
                            .subspan(size_t(offset));
            if (encoding == "base64") {
                decoded = decodeBase64(
                    std::string_view(reinterpret_cast<const char*>(rest.data()), rest.size()), true, path);
                block = decoded;
            } else if (encoding == "raw") {
                block = rest;
            } else {
                malformed(path, "AppendedData encoding must be raw or base64, got '" + encoding + "'");
            }
        } else {
            malformed(path, "data array format must be ascii, binary or appended, got '" + format + "'");
        }
        std::vector<unsigned char> bytes = blockBytes(block, headerBytes, bigEndian, zlib, need, path);
        decoded = {};
        values.resize(n);
        convertAll(type->name, bytes.data(), n, swap, values.data());
    }
    fileBytes = {};
    requireFinite(values, dims, path);

    std::array<float, 3> spacing{1, 1, 1};
    if (const std::string* s = attr(*image, "Spacing")) {
        auto v = parseNumbers(*s, 3, "Spacing", path);
        for (int i = 0; i < 3; ++i) {
            if (!std::isfinite(v[size_t(i)]) || v[size_t(i)] == 0)
                malformed(path, "Spacing must be non-zero and finite, got '" + *s + "'");
            spacing[size_t(i)] = float(std::abs(v[size_t(i)]));
        }
    }
    Mat3 axes{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    if (const std::string* d = attr(*image, "Direction")) {
        auto v = parseNumbers(*d, 9, "Direction", path);
        for (int j = 0; j < 3; ++j)
            for (int w = 0; w < 3; ++w)
                axes[size_t(j)][size_t(w)] = v[size_t(w * 3 + j)]; // row-major; axis j is column j
    }
    if (const std::string* s = attr(*image, "Spacing")) {
        auto v = parseNumbers(*s, 3, "Spacing", path);
        for (int j = 0; j < 3; ++j)
            if (v[size_t(j)] < 0)
                for (double& c : axes[size_t(j)])
                    c = -c;
    }
    permuteAxes(values, dims, spacing, axesTowards(axes, {{{0, 1}, {1, 1}, {2, 1}}}, path));
    return volumeFromOwnedValues(std::move(values), dims, spacing, type->sourceType, options,
                                 path.stem().string());
}

} // namespace eigenpack
