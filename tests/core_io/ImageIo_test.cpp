#include "TestSupport.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <random>
#include <string>
#include <vector>
#include <zlib.h>

using namespace eigenpack;
namespace fs = std::filesystem;

using eigenpack::test::expectErrorContaining;

namespace {

float srgbDecode(float s) {
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}
float srgbEncode(float l) {
    return l <= 0.0031308f ? l * 12.92f : 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

// Random premultiplied image: straight colour in [0, maxColour], alpha in [0, 1] (some exact 0 and 1).
ImageRGBA randomImage(int w, int h, unsigned seed, float maxColour) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    ImageRGBA im(w, h);
    for (size_t p = 0; p < im.pixelCount(); ++p) {
        float a = u(rng);
        if (p % 7 == 0) a = 1.0f;
        if (p % 11 == 0) a = 0.0f;
        float* px = im.rgba.data() + p * 4;
        for (int c = 0; c < 3; ++c)
            px[c] = u(rng) * maxColour * a;
        px[3] = a;
    }
    return im;
}

std::string readText(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void writeBytes(const fs::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary);
    out << bytes;
}

void put32(std::string& s, uint32_t v) {
    s.append(reinterpret_cast<const char*>(&v), 4);
} // little endian host
void put64(std::string& s, uint64_t v) {
    s.append(reinterpret_cast<const char*>(&v), 8);
}
void putAttr(std::string& s, const std::string& name, const std::string& type, const std::string& value) {
    s.append(name).push_back('\0');
    s.append(type).push_back('\0');
    put32(s, uint32_t(value.size()));
    s.append(value);
}

// A minimal uncompressed scan-line OpenEXR file written byte by byte from the specification
// (not through OpenEXR), so the reader is tested on a file our writer did not make.
// channels: names in alphabetical order; halves: per pixel, one half bit pattern per channel.
void writeRawExr(const fs::path& path, int w, int h, const std::vector<std::string>& channels,
                 const std::vector<uint16_t>& halves) {
    std::string s;
    put32(s, 20000630); // magic
    put32(s, 2);        // version 2, single-part scan-line
    std::string chlist;
    for (const auto& c : channels) {
        chlist.append(c).push_back('\0');
        put32(chlist, 1);       // HALF
        chlist.append(4, '\0'); // pLinear + reserved
        put32(chlist, 1);       // x sampling
        put32(chlist, 1);       // y sampling
    }
    chlist.push_back('\0');
    putAttr(s, "channels", "chlist", chlist);
    putAttr(s, "compression", "compression", std::string(1, '\0'));
    std::string box;
    for (int v : {0, 0, w - 1, h - 1})
        put32(box, uint32_t(v));
    putAttr(s, "dataWindow", "box2i", box);
    putAttr(s, "displayWindow", "box2i", box);
    putAttr(s, "lineOrder", "lineOrder", std::string(1, '\0'));
    float one = 1.0f, zero = 0.0f;
    putAttr(s, "pixelAspectRatio", "float", std::string(reinterpret_cast<const char*>(&one), 4));
    std::string centre(reinterpret_cast<const char*>(&zero), 4);
    centre += centre;
    putAttr(s, "screenWindowCenter", "v2f", centre);
    putAttr(s, "screenWindowWidth", "float", std::string(reinterpret_cast<const char*>(&one), 4));
    s.push_back('\0');
    const size_t nc = channels.size();
    const uint32_t lineBytes = uint32_t(size_t(w) * nc * 2);
    uint64_t offset = s.size() + size_t(h) * 8;
    for (int y = 0; y < h; ++y)
        put64(s, offset + uint64_t(y) * (8 + lineBytes));
    for (int y = 0; y < h; ++y) {
        put32(s, uint32_t(y));
        put32(s, lineBytes);
        for (size_t c = 0; c < nc; ++c)
            for (int x = 0; x < w; ++x) {
                uint16_t v = halves[(size_t(y) * size_t(w) + size_t(x)) * nc + c];
                s.append(reinterpret_cast<const char*>(&v), 2);
            }
    }
    writeBytes(path, s);
}

void putBe32(std::string& s, uint32_t v) {
    for (int shift : {24, 16, 8, 0})
        s.push_back(char((v >> shift) & 0xff));
}
void putChunk(std::string& s, const char* type, const std::string& data) {
    putBe32(s, uint32_t(data.size()));
    std::string body(type, 4);
    body += data;
    s += body;
    putBe32(s, uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
}

// A PNG written from the specification with zlib (not through OpenCV): samples row-major,
// channel-interleaved, big-endian for 16 bits. colourType: 0 gray, 2 RGB, 4 gray+alpha, 6 RGBA.
void writeRawPng(const fs::path& path, int w, int h, int bitDepth, int colourType,
                 const std::vector<uint16_t>& samples) {
    const int channels = colourType == 0 ? 1 : colourType == 2 ? 3 : colourType == 4 ? 2 : 4;
    std::string raw;
    size_t k = 0;
    for (int y = 0; y < h; ++y) {
        raw.push_back('\0'); // filter: none
        for (int i = 0; i < w * channels; ++i, ++k) {
            if (bitDepth == 16) raw.push_back(char(samples[k] >> 8));
            raw.push_back(char(samples[k] & 0xff));
        }
    }
    uLongf zsize = compressBound(uLong(raw.size()));
    std::string z(zsize, '\0');
    ASSERT_EQ(compress(reinterpret_cast<Bytef*>(z.data()), &zsize, reinterpret_cast<const Bytef*>(raw.data()),
                       uLong(raw.size())),
              Z_OK);
    z.resize(zsize);
    std::string s("\x89PNG\r\n\x1a\n", 8);
    std::string ihdr;
    putBe32(ihdr, uint32_t(w));
    putBe32(ihdr, uint32_t(h));
    ihdr.push_back(char(bitDepth));
    ihdr.push_back(char(colourType));
    ihdr.append(3, '\0');
    putChunk(s, "IHDR", ihdr);
    putChunk(s, "IDAT", z);
    putChunk(s, "IEND", "");
    writeBytes(path, s);
}

} // namespace

TEST(ImageIo, ExrRoundTripIsWithinHalfPrecision) {
    fs::path dir = test::tempDir();
    ImageRGBA in = randomImage(37, 23, 1, 4.0f);
    writeExr(dir / "a.exr", in);
    ImageRGBA out = readImage(dir / "a.exr");
    ASSERT_EQ(out.width, in.width);
    ASSERT_EQ(out.height, in.height);
    double maxRel = 0;
    for (size_t i = 0; i < in.rgba.size(); ++i) {
        // Half has an 11-bit significand: relative error <= 2^-11 ~ 4.9e-4 for normal values;
        // below 6.1e-5 (subnormals) the absolute step is 6e-8.
        EXPECT_NEAR(out.rgba[i], in.rgba[i], 1e-3f * std::fabs(in.rgba[i]) + 1e-7f) << i;
        if (in.rgba[i] > 1e-4f)
            maxRel = std::max(maxRel, double(std::fabs(out.rgba[i] - in.rgba[i]) / in.rgba[i]));
    }
    EXPECT_GT(maxRel, 0.0); // the file really is half precision, not a float copy
    EXPECT_LT(maxRel, 4.9e-4);
}

TEST(ImageIo, ExrIsPremultipliedOnDiskAndReadsForeignFiles) {
    fs::path dir = test::tempDir();
    // Half bit patterns: 0x3800 = 0.5, 0x3400 = 0.25, 0x3c00 = 1, 0 = 0. Channels A B G R.
    writeRawExr(dir / "rgba.exr", 2, 1, {"A", "B", "G", "R"},
                {0x3800, 0x0000, 0x3400, 0x3800, 0x3c00, 0x3c00, 0, 0});
    ImageRGBA im = readImage(dir / "rgba.exr");
    ASSERT_EQ(im.width, 2);
    ASSERT_EQ(im.height, 1);
    std::vector<float> expected{0.5f, 0.25f, 0.0f, 0.5f, 0.0f, 0.0f, 1.0f, 1.0f};
    EXPECT_EQ(im.rgba, expected);

    // No alpha channel: opaque.
    writeRawExr(dir / "rgb.exr", 1, 2, {"B", "G", "R"}, {0x3c00, 0x3800, 0x3400, 0, 0, 0x3c00});
    im = readImage(dir / "rgb.exr");
    EXPECT_EQ(im.rgba, (std::vector<float>{0.25f, 0.5f, 1.0f, 1.0f, 1.0f, 0.0f, 0.0f, 1.0f}));
}

TEST(ImageIo, ExrWithNaNIsRefusedNamingTheFile) {
    fs::path dir = test::tempDir();
    writeRawExr(dir / "nan.exr", 2, 2, {"A", "B", "G", "R"},
                {0x3c00, 0, 0, 0, 0x3c00, 0, 0x7e00, 0, 0x3c00, 0, 0, 0, 0x3c00, 0, 0, 0});
    expectErrorContaining([&] { readImage(dir / "nan.exr"); }, "nan.exr", "NaN");
    expectErrorContaining([&] { readImage(dir / "nan.exr"); }, "NaN", "pixel (1, 0)");
    writeRawExr(dir / "inf.exr", 1, 1, {"A", "B", "G", "R"}, {0x3c00, 0x7c00, 0, 0});
    expectErrorContaining([&] { readImage(dir / "inf.exr"); }, "inf.exr", "infinite");
}

TEST(ImageIo, WritingNonFiniteOrOutOfHalfRangeValuesThrows) {
    fs::path dir = test::tempDir();
    ImageRGBA im(3, 2);
    im.pixel(2, 1)[1] = std::nanf("");
    expectErrorContaining([&] { writeExr(dir / "a.exr", im); }, "a.exr", "NaN");
    expectErrorContaining([&] { writePng(dir / "a.png", im); }, "a.png", "NaN");
    im.pixel(2, 1)[1] = 1e6f;
    expectErrorContaining([&] { writeExr(dir / "b.exr", im); }, "b.exr", "pixel (2, 1)");
    EXPECT_FALSE(fs::exists(dir / "a.exr"));
    EXPECT_FALSE(fs::exists(dir / "b.exr"));
    expectErrorContaining([&] { writeExr(dir / "e.exr", ImageRGBA()); }, "e.exr", "empty");
    expectErrorContaining([&] { writePng(dir / "e.png", ImageRGBA()); }, "e.png", "empty");
}

TEST(ImageIo, PngRoundTripIsWithinSrgbQuantisation) {
    fs::path dir = test::tempDir();
    ImageRGBA in = randomImage(29, 17, 2, 1.0f);
    writePng(dir / "a.png", in);
    ImageRGBA out = readImage(dir / "a.png");
    ASSERT_EQ(out.width, in.width);
    ASSERT_EQ(out.height, in.height);
    const float half = 0.5f / 255.0f + 1e-5f;
    for (size_t p = 0; p < in.pixelCount(); ++p) {
        const float* a = in.rgba.data() + p * 4;
        const float* b = out.rgba.data() + p * 4;
        EXPECT_NEAR(b[3], a[3], half) << p;
        if (b[3] <= 0) {
            EXPECT_EQ(b[0] + b[1] + b[2], 0.0f); // no colour without coverage
            continue;
        }
        // Straight colour, compared in sRGB space where the 8-bit step is uniform.
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(srgbEncode(b[c] / b[3]), srgbEncode(a[c] / a[3]), half) << p;
    }
}

TEST(ImageIo, PngOfPngIsExact) {
    // Re-encoding a decoded PNG must reproduce its codes exactly (rounding is to nearest).
    fs::path dir = test::tempDir();
    writePng(dir / "a.png", randomImage(16, 9, 3, 1.0f));
    ImageRGBA once = readImage(dir / "a.png");
    writePng(dir / "b.png", once);
    EXPECT_EQ(readText(dir / "a.png"), readText(dir / "b.png"));
}

TEST(ImageIo, PngIsStraightAlphaSrgbOnDisk) {
    fs::path dir = test::tempDir();
    // One RGBA pixel (188, 64, 0, 128) and one gray pixel written by hand.
    writeRawPng(dir / "rgba8.png", 1, 1, 8, 6, {188, 64, 0, 128});
    ImageRGBA im = readImage(dir / "rgba8.png");
    float a = 128.0f / 255.0f;
    EXPECT_NEAR(im.rgba[0], srgbDecode(188.0f / 255.0f) * a, 1e-6f);
    EXPECT_NEAR(im.rgba[1], srgbDecode(64.0f / 255.0f) * a, 1e-6f);
    EXPECT_EQ(im.rgba[2], 0.0f);
    EXPECT_NEAR(im.rgba[3], a, 1e-6f);

    // Writing the same straight colour gives back the same codes: (188, 64, 0, 128) -> read -> write -> read.
    writePng(dir / "again.png", im);
    ImageRGBA again = readImage(dir / "again.png");
    for (int c = 0; c < 4; ++c)
        EXPECT_FLOAT_EQ(again.rgba[size_t(c)], im.rgba[size_t(c)]);

    writeRawPng(dir / "gray8.png", 2, 1, 8, 0, {0, 255});
    im = readImage(dir / "gray8.png");
    EXPECT_EQ(im.rgba, (std::vector<float>{0, 0, 0, 1, 1, 1, 1, 1}));
}

TEST(ImageIo, Reads16BitPngs) {
    fs::path dir = test::tempDir();
    writeRawPng(dir / "rgba16.png", 2, 1, 16, 6, {65535, 32768, 0, 65535, 1000, 2000, 3000, 0});
    ImageRGBA im = readImage(dir / "rgba16.png");
    ASSERT_EQ(im.width, 2);
    EXPECT_NEAR(im.rgba[0], 1.0f, 1e-6f);
    EXPECT_NEAR(im.rgba[1], srgbDecode(32768.0f / 65535.0f), 1e-6f);
    EXPECT_NEAR(im.rgba[2], 0.0f, 1e-7f);
    EXPECT_NEAR(im.rgba[3], 1.0f, 1e-7f);
    for (int c = 4; c < 8; ++c)
        EXPECT_EQ(im.rgba[size_t(c)], 0.0f); // alpha 0: nothing
    writeRawPng(dir / "gray16.png", 1, 1, 16, 0, {30000});
    im = readImage(dir / "gray16.png");
    float g = srgbDecode(30000.0f / 65535.0f);
    EXPECT_NEAR(im.rgba[0], g, 1e-6f);
    EXPECT_NEAR(im.rgba[2], g, 1e-6f);
    EXPECT_EQ(im.rgba[3], 1.0f);
}

TEST(ImageIo, PngRgb8StoresTheBytesAsIs) {
    fs::path dir = test::tempDir();
    std::vector<uint8_t> rgb{255, 0, 0, 0, 128, 0, 0, 0, 7, 10, 20, 30, 40, 50, 60, 70, 80, 90};
    writePngRgb8(dir / "plot.png", 3, 2, rgb);
    ImageRGBA im = readImage(dir / "plot.png");
    ASSERT_EQ(im.width, 3);
    ASSERT_EQ(im.height, 2);
    for (size_t p = 0; p < 6; ++p) {
        for (size_t c = 0; c < 3; ++c)
            EXPECT_NEAR(im.rgba[p * 4 + c], srgbDecode(float(rgb[p * 3 + c]) / 255.0f), 1e-6f);
        EXPECT_EQ(im.rgba[p * 4 + 3], 1.0f);
    }
    expectErrorContaining([&] { writePngRgb8(dir / "bad.png", 3, 3, rgb); }, "bad.png", "expected 27");
    expectErrorContaining([&] { writePngRgb8(dir / "bad.png", 0, 3, {}); }, "bad.png", "empty");
}

TEST(ImageIo, WriteImageAndReadImagePickTheFormatByExtension) {
    fs::path dir = test::tempDir();
    ImageRGBA in = randomImage(8, 8, 4, 3.0f);
    writeImage(dir / "a.EXR", in);
    writeImage(dir / "a.png", in);
    EXPECT_EQ(readText(dir / "a.EXR").substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
    EXPECT_EQ(readText(dir / "a.png").substr(1, 3), "PNG");
    ImageRGBA exr = readImage(dir / "a.EXR");
    for (size_t i = 0; i < in.rgba.size(); ++i)
        EXPECT_NEAR(exr.rgba[i], in.rgba[i], 1e-3f * in.rgba[i] + 1e-7f);
    expectErrorContaining([&] { writeImage(dir / "a.tif", in); }, "a.tif",
                          "unsupported image file extension");
    writeBytes(dir / "a.jpg", "x");
    expectErrorContaining([&] { readImage(dir / "a.jpg"); }, "a.jpg", "unsupported image file extension");
    // Every write went through a temporary file that is gone now.
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        ++files;
        EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    }
    EXPECT_EQ(files, 3);
}

TEST(ImageIo, MissingAndCorruptFilesThrowNamingTheFile) {
    fs::path dir = test::tempDir();
    expectErrorContaining([&] { readImage(dir / "none.exr"); }, "none.exr", "not found");
    expectErrorContaining([&] { readImage(dir / "none.png"); }, "none.png", "not found");

    writeBytes(dir / "text.png", "hello, not an image");
    expectErrorContaining([&] { readImage(dir / "text.png"); }, "text.png", "not a PNG");
    writeBytes(dir / "text.exr", "hello, not an image");
    expectErrorContaining([&] { readImage(dir / "text.exr"); }, "text.exr", "not an OpenEXR");

    ImageRGBA in = randomImage(32, 32, 5, 1.0f);
    writePng(dir / "full.png", in);
    writeExr(dir / "full.exr", in);
    std::string png = readText(dir / "full.png"), exr = readText(dir / "full.exr");
    writeBytes(dir / "cut.png", png.substr(0, png.size() / 2));
    writeBytes(dir / "cut.exr", exr.substr(0, exr.size() / 2));
    expectErrorContaining([&] { readImage(dir / "cut.png"); }, "cut.png", "corrupt");
    expectErrorContaining([&] { readImage(dir / "cut.exr"); }, "cut.exr", "corrupt");
    // Damaged compressed data with intact headers.
    for (size_t i = exr.size() / 2; i < exr.size(); i += 3)
        exr[i] = char(exr[i] ^ 0x5a);
    writeBytes(dir / "garbled.exr", exr);
    expectErrorContaining([&] { readImage(dir / "garbled.exr"); }, "garbled.exr", "corrupt");
}
