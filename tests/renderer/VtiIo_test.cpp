// VTK XML ImageData (.vti): files written by the small writer below in every encoding VTK uses.
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <gtest/gtest.h>
#include <string>
#include <vector>
#include <zlib.h>

using namespace eigenpack;
namespace fs = std::filesystem;
using eigenpack::test::expectErrorContaining;

namespace {

using Bytes = std::vector<unsigned char>;

enum class Format { Ascii, Binary, AppendedRaw, AppendedBase64 };

struct VtiSpec {
    Format format = Format::AppendedRaw;
    bool zlib = false;
    bool header64 = false;
    bool bigEndian = false;
    std::string type = "Float32";
    std::array<int, 3> dims{3, 4, 5};
    bool cells = false;
    std::string spacing = "1 2 3";
    std::string direction;      // empty: none
    size_t blockSize = 16;      // zlib block size in bytes (small: several blocks)
    bool separateBase64 = true; // VTK's way: header and data as two base64 runs
    std::string arrayName = "density";
    std::string extraArrays; // more DataArray elements inside PointData (ascii)
    std::string components = "1";
    std::string compressor = "vtkZLibDataCompressor";
    // Applied to the binary block (header + data) before encoding: corrupt it.
    std::function<void(Bytes&)> editBlock;
    std::string vtkType = "ImageData";
};

void putWord(Bytes& out, unsigned long long v, size_t n, bool big) {
    for (size_t k = 0; k < n; ++k)
        out.push_back(static_cast<unsigned char>(big ? v >> (8 * (n - 1 - k)) : v >> (8 * k)));
}

template <class T> void putValue(Bytes& out, double v, bool big) {
    T t = T(v);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &t, sizeof(T));
    for (size_t k = 0; k < sizeof(T); ++k)
        out.push_back(b[big ? sizeof(T) - 1 - k : k]);
}

Bytes encodeValues(const std::vector<double>& values, const std::string& type, bool big) {
    Bytes out;
    for (double v : values) {
        if (type == "Int8") putValue<int8_t>(out, v, big);
        if (type == "UInt8") putValue<uint8_t>(out, v, big);
        if (type == "Int16") putValue<int16_t>(out, v, big);
        if (type == "UInt16") putValue<uint16_t>(out, v, big);
        if (type == "Int32") putValue<int32_t>(out, v, big);
        if (type == "UInt32") putValue<uint32_t>(out, v, big);
        if (type == "Int64") putValue<int64_t>(out, v, big);
        if (type == "UInt64") putValue<uint64_t>(out, v, big);
        if (type == "Float32") putValue<float>(out, v, big);
        if (type == "Float64") putValue<double>(out, v, big);
    }
    return out;
}

std::string base64(const Bytes& b) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string s;
    for (size_t i = 0; i < b.size(); i += 3) {
        unsigned v = unsigned(b[i]) << 16 | (i + 1 < b.size() ? unsigned(b[i + 1]) << 8 : 0) |
                     (i + 2 < b.size() ? unsigned(b[i + 2]) : 0);
        s += k[v >> 18 & 63];
        s += k[v >> 12 & 63];
        s += i + 1 < b.size() ? k[v >> 6 & 63] : '=';
        s += i + 2 < b.size() ? k[v & 63] : '=';
    }
    return s;
}

// Header words and payload of one binary block.
std::pair<Bytes, Bytes> binaryBlock(const Bytes& data, const VtiSpec& s) {
    const size_t w = s.header64 ? 8 : 4;
    Bytes header, payload;
    if (!s.zlib) {
        putWord(header, data.size(), w, s.bigEndian);
        payload = data;
    } else {
        size_t blocks = (data.size() + s.blockSize - 1) / s.blockSize;
        std::vector<Bytes> parts;
        for (size_t b = 0; b < blocks; ++b) {
            size_t n = std::min(s.blockSize, data.size() - b * s.blockSize);
            uLongf cap = compressBound(uLong(n));
            Bytes c(cap);
            compress(c.data(), &cap, data.data() + b * s.blockSize, uLong(n));
            c.resize(cap);
            parts.push_back(c);
        }
        putWord(header, blocks, w, s.bigEndian);
        putWord(header, s.blockSize, w, s.bigEndian);
        putWord(header, data.size() % s.blockSize, w, s.bigEndian);
        for (const Bytes& p : parts)
            putWord(header, p.size(), w, s.bigEndian);
        for (const Bytes& p : parts)
            payload.insert(payload.end(), p.begin(), p.end());
    }
    return {header, payload};
}

fs::path writeVti(const fs::path& path, const std::vector<double>& values, const VtiSpec& s) {
    std::array<int, 3> ext{};
    for (int a = 0; a < 3; ++a)
        ext[size_t(a)] = s.cells ? s.dims[size_t(a)] : s.dims[size_t(a)] - 1;
    std::string extent =
        "0 " + std::to_string(ext[0]) + " 0 " + std::to_string(ext[1]) + " 0 " + std::to_string(ext[2]);
    std::string xml = "<?xml version=\"1.0\"?>\n<!-- written by VtiIo_test -->\n<VTKFile type=\"" +
                      s.vtkType + "\" version=\"1.0\" byte_order=\"" +
                      (s.bigEndian ? "BigEndian" : "LittleEndian") + "\" header_type=\"" +
                      (s.header64 ? "UInt64" : "UInt32") + "\"";
    if (s.zlib) xml += " compressor=\"" + s.compressor + "\"";
    xml += ">\n  <ImageData WholeExtent=\"" + extent + "\" Origin=\"0 0 0\" Spacing=\"" + s.spacing + "\"";
    if (!s.direction.empty()) xml += " Direction=\"" + s.direction + "\"";
    xml += ">\n    <Piece Extent=\"" + extent + "\">\n";
    std::string section = s.cells ? "CellData" : "PointData";
    xml += "      <" + section + " Scalars=\"" + s.arrayName + "\">\n" + s.extraArrays;
    std::string fmt = s.format == Format::Ascii    ? "ascii"
                      : s.format == Format::Binary ? "binary"
                                                   : "appended";
    xml += "        <DataArray type=\"" + s.type + "\" Name=\"" + s.arrayName + "\" NumberOfComponents=\"" +
           s.components + "\" format=\"" + fmt + "\"";
    std::string appended;
    // Not a structured binding: clang 14 (the sanitizer build) cannot capture one in a lambda.
    const auto parts = binaryBlock(encodeValues(values, s.type, s.bigEndian), s);
    const Bytes& header = parts.first;
    const Bytes& payload = parts.second;
    Bytes block = header;
    block.insert(block.end(), payload.begin(), payload.end());
    if (s.editBlock) s.editBlock(block);
    auto encoded = [&] {
        if (!s.separateBase64 || s.editBlock) return base64(block);
        return base64(header) + base64(payload);
    };
    if (s.format == Format::Ascii) {
        xml += ">\n";
        for (double v : values)
            xml += std::to_string(v) + (&v == &values.back() ? "\n" : " ");
        xml += "        </DataArray>\n";
    } else if (s.format == Format::Binary) {
        xml += ">\n          " + encoded() + "\n        </DataArray>\n";
    } else {
        xml += " offset=\"0\"/>\n";
    }
    xml += "      </" + section + ">\n    </Piece>\n  </ImageData>\n";
    std::string tail;
    if (s.format == Format::AppendedRaw) {
        xml += "  <AppendedData encoding=\"raw\">\n   _";
        tail.assign(block.begin(), block.end());
    } else if (s.format == Format::AppendedBase64) {
        xml += "  <AppendedData encoding=\"base64\">\n   _";
        tail = encoded();
    }
    if (s.format == Format::AppendedRaw || s.format == Format::AppendedBase64)
        tail += "\n  </AppendedData>\n";
    tail += "</VTKFile>\n";
    std::ofstream(path, std::ios::binary) << xml << tail;
    return path;
}

std::vector<double> ramp(const std::array<int, 3>& d, double scale = 1) {
    std::vector<double> v;
    for (int z = 0; z < d[2]; ++z)
        for (int y = 0; y < d[1]; ++y)
            for (int x = 0; x < d[0]; ++x)
                v.push_back(std::floor((1 + x + 10 * y + 100 * z) * scale));
    return v;
}

double rawAt(const Volume& v, int x, int y, int z) {
    return v.sourceRange[0] + v.at(x, y, z) * (v.sourceRange[1] - v.sourceRange[0]);
}

void expectRamp(const Volume& v, const std::array<int, 3>& d, double scale = 1) {
    ASSERT_EQ(v.dims, d);
    for (int z = 0; z < d[2]; ++z)
        for (int y = 0; y < d[1]; ++y)
            for (int x = 0; x < d[0]; ++x)
                ASSERT_NEAR(rawAt(v, x, y, z), std::floor((1 + x + 10 * y + 100 * z) * scale), 1e-2)
                    << x << "," << y << "," << z;
}

std::string caseName(int n) {
    std::string s = "c";
    s += std::to_string(n);
    s += ".vti";
    return s;
}

} // namespace

TEST(VtiIo, EveryFormatCompressionHeaderAndByteOrder) {
    fs::path dir = test::tempDir();
    int n = 0;
    for (Format f : {Format::Ascii, Format::Binary, Format::AppendedRaw, Format::AppendedBase64})
        for (bool zlib : {false, true})
            for (bool h64 : {false, true})
                for (bool big : {false, true})
                    for (bool separate : {true, false}) {
                        if (f == Format::Ascii && (zlib || h64 || big || !separate)) continue;
                        VtiSpec s;
                        s.format = f, s.zlib = zlib, s.header64 = h64, s.bigEndian = big,
                        s.separateBase64 = separate;
                        s.type = (n % 2) ? "Float64" : "Int16";
                        fs::path p = writeVti(dir / caseName(n++), ramp(s.dims), s);
                        SCOPED_TRACE(p.string());
                        Volume v = loadVolume(p);
                        expectRamp(v, s.dims);
                        EXPECT_FLOAT_EQ(v.spacing[1], 2);
                        EXPECT_FLOAT_EQ(v.spacing[2], 3);
                    }
}

TEST(VtiIo, EveryDataType) {
    fs::path dir = test::tempDir();
    int n = 0;
    for (const char* t :
         {"Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Float32", "Float64"})
        for (bool big : {false, true}) {
            VtiSpec s;
            s.type = t, s.bigEndian = big, s.zlib = n % 3 == 0;
            double scale = std::string(t).find("8") != std::string::npos ? 0.2 : 1;
            fs::path p = writeVti(dir / caseName(n++), ramp(s.dims, scale), s);
            SCOPED_TRACE(p.string());
            expectRamp(loadVti(p), s.dims, scale);
        }
}

TEST(VtiIo, CellDataChosenArrayAndDirection) {
    fs::path dir = test::tempDir();
    VtiSpec cells;
    cells.cells = true;
    expectRamp(loadVti(writeVti(dir / "cells.vti", ramp(cells.dims), cells)), cells.dims);

    // Two arrays: the active scalars by default, the other through options.grid.
    VtiSpec two;
    two.format = Format::Binary;
    two.extraArrays = "        <DataArray type=\"UInt8\" Name=\"mask\" format=\"ascii\">";
    for (int i = 0; i < 60; ++i)
        two.extraArrays += i < 30 ? "0 " : "7 ";
    two.extraArrays += "</DataArray>\n";
    fs::path p = writeVti(dir / "two.vti", ramp(two.dims), two);
    expectRamp(loadVti(p), two.dims);
    VolumeLoadOptions opt;
    opt.grid = "mask";
    Volume mask = loadVolume(p, opt);
    EXPECT_EQ(mask.sourceRange[0], 0);
    EXPECT_EQ(mask.sourceRange[1], 7);

    // Direction: voxel axis 0 runs along world y, axis 1 along world x, axis 2 along world -z.
    VtiSpec d;
    d.direction = "0 1 0  1 0 0  0 0 -1"; // row-major: column j is axis j
    d.dims = {3, 4, 5};
    Volume v = loadVti(writeVti(dir / "dir.vti", ramp(d.dims), d));
    ASSERT_EQ(v.dims, (std::array<int, 3>{4, 3, 5}));
    EXPECT_FLOAT_EQ(v.spacing[0], 2); // world x is voxel axis 1 (spacing 2)
    EXPECT_FLOAT_EQ(v.spacing[1], 1);
    for (int z = 0; z < 5; ++z)
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 4; ++x)
                ASSERT_NEAR(rawAt(v, x, y, z), 1 + y + 10 * x + 100 * (4 - z), 1e-3);
}

TEST(VtiIoErrors, EveryBadFile) {
    fs::path dir = test::tempDir();
    struct Case {
        const char* name;
        std::function<void(VtiSpec&)> edit;
        const char* message;
    };
    const std::vector<Case> cases = {
        {"polydata", [](VtiSpec& s) { s.vtkType = "PolyData"; }, "(need ImageData)"},
        {"lz4", [](VtiSpec& s) { s.zlib = true, s.compressor = "vtkLZ4DataCompressor"; },
         "vtkLZ4DataCompressor"},
        {"vector", [](VtiSpec& s) { s.components = "3"; }, "3 components"},
        {"type", [](VtiSpec& s) { s.type = "Bit"; }, "unsupported type 'Bit'"},
        {"nbytes", [](VtiSpec& s) { s.editBlock = [](Bytes& b) { b[0] = 7; }; }, "holds 7 bytes"},
        {"cut", [](VtiSpec& s) { s.editBlock = [](Bytes& b) { b.resize(b.size() / 2); }; }, "cut short"},
        {"cut-binary",
         [](VtiSpec& s) {
             s.format = Format::Binary, s.editBlock = [](Bytes& b) { b.resize(b.size() - 6); };
         },
         "cut short"},
        {"hostile-blocks",
         [](VtiSpec& s) {
             s.zlib = true,
             s.editBlock = [](Bytes& b) { b[0] = 0xff, b[1] = 0xff, b[2] = 0xff, b[3] = 0x7f; };
         },
         "compressed block count"},
        {"hostile-csize",
         [](VtiSpec& s) {
             s.zlib = true,
             s.editBlock = [](Bytes& b) { b[12] = 0xff, b[13] = 0xff, b[14] = 0xff, b[15] = 0xff; };
         },
         "claims 4294967295 bytes"},
        {"bad-zlib",
         [](VtiSpec& s) {
             s.zlib = true, s.editBlock = [](Bytes& b) { b[b.size() - 3] ^= 0x55, b[b.size() - 9] ^= 0x55; };
         },
         "zlib block"},
        {"zlib-size", [](VtiSpec& s) { s.zlib = true, s.editBlock = [](Bytes& b) { b[4] = 8; }; },
         "inflates to"},
        {"base64",
         [](VtiSpec& s) {
             s.format = Format::Binary, s.editBlock = [](Bytes& b) { b.resize(b.size() - 1); };
         },
         "cut short"},
    };
    for (const Case& c : cases) {
        VtiSpec s;
        c.edit(s);
        fs::path p = writeVti(dir / (std::string(c.name) + ".vti"), ramp(s.dims), s);
        SCOPED_TRACE(c.name);
        expectErrorContaining([&] { loadVolume(p); }, {p.string(), c.message});
    }
    // Hand-made files.
    auto write = [&](const char* name, const std::string& text) {
        fs::path p = dir / name;
        std::ofstream(p, std::ios::binary) << text;
        return p;
    };
    const std::string head =
        "<VTKFile type=\"ImageData\" byte_order=\"LittleEndian\"><ImageData WholeExtent=\"0 1 0 1 0 1\">"
        "<Piece Extent=\"0 1 0 1 0 1\"><PointData>";
    fs::path p = write(
        "few.vti", head + "<DataArray type=\"Float32\" Name=\"a\" format=\"ascii\">1 2 3 4 5 6 7</DataArray>"
                          "</PointData></Piece></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "too short"});
    p = write("count.vti",
              head + "<DataArray type=\"Float32\" Name=\"a\" format=\"ascii\">1 2 3 4 5 6 7 8 9</DataArray>"
                     "</PointData></Piece></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "more than the 8 values"});
    p = write("junk.vti",
              head + "<DataArray type=\"Float32\" Name=\"a\" format=\"ascii\">1 2 3 x 5 6 7 8</DataArray>"
                     "</PointData></Piece></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "'x', not a number"});
    p = write("b64.vti", head + "<DataArray type=\"Float32\" Name=\"a\" format=\"binary\">AAA*</DataArray>"
                                "</PointData></Piece></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "bad base64"});
    p = write("noarray.vti", head + "</PointData></Piece></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "no point or cell data"});
    p = write(
        "offset.vti",
        head +
            "<DataArray type=\"Float32\" Name=\"a\" format=\"appended\" offset=\"999\"/>"
            "</PointData></Piece></ImageData><AppendedData encoding=\"raw\">_abc</AppendedData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "past the end"});
    p = write("huge.vti", "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 99999 0 99999 0 99999\">"
                          "<Piece Extent=\"0 99999 0 99999 0 99999\"><PointData><DataArray type=\"Float32\" "
                          "format=\"ascii\">1</DataArray></PointData></Piece></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "absurd"});
    p = write(
        "pieces.vti",
        "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 0\"/>"
        "<Piece Extent=\"0 1 0 1 1 1\"/></ImageData></VTKFile>");
    expectErrorContaining([&] { loadVti(p); }, {p.string(), "2 pieces"});
    VolumeLoadOptions opt;
    opt.grid = "temperature";
    VtiSpec s;
    p = writeVti(dir / "name.vti", ramp(s.dims), s);
    expectErrorContaining([&] { loadVti(p, opt); },
                          {p.string(), "no data array named 'temperature'", "density"});
}
