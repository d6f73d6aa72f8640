#include "eigenpack/io/ImageIo.h"

#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/player/Error.h"

#include <Imath/half.h>
#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <OpenEXR/ImfTestFile.h>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

namespace eigenpack {
namespace fs = std::filesystem;

namespace {

// Larger images are refused on read: they are not renders of this tool and would exhaust memory.
constexpr int kMaxImageSide = 1 << 15;
// zlib level 3: PNGs are for viewing; higher levels cost several times the time for a few %.
constexpr int kPngCompression = 3;
constexpr float kHalfMax = 65504.0f;
constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

// sRGB decoding (IEC 61966-2-1); encoding goes through SrgbEncoder below.
float srgbToLinear(float s) {
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

// Linear -> 8-bit sRGB code, rounded to nearest in sRGB space. Because the transfer function is
// monotonic, code k covers linear values in [decode((k-0.5)/255), decode((k+0.5)/255)): a binary
// search over those 255 thresholds is exact and avoids a pow per channel.
class SrgbEncoder {
  public:
    SrgbEncoder() {
        for (int k = 0; k < 255; ++k)
            mThreshold[size_t(k)] = srgbToLinear((float(k) + 0.5f) / 255.0f);
    }
    uint8_t operator()(float linear) const {
        return uint8_t(std::upper_bound(mThreshold.begin(), mThreshold.end(), linear) - mThreshold.begin());
    }

  private:
    std::array<float, 255> mThreshold{};
};

std::string lowerExtension(const fs::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

void requireNonEmpty(const fs::path& path, const ImageRGBA& image) {
    if (image.width <= 0 || image.height <= 0 || image.rgba.size() != image.pixelCount() * 4)
        throw Error(path, "cannot write an empty or malformed image (" + std::to_string(image.width) + "x" +
                              std::to_string(image.height) + ")");
}

std::string pixelName(size_t pixel, int width) {
    std::string s("(");
    s.append(std::to_string(pixel % size_t(width)))
        .append(", ")
        .append(std::to_string(pixel / size_t(width)));
    return s.append(")");
}

void requireFinite(const fs::path& path, const ImageRGBA& image, float maxMagnitude, const char* what) {
    for (size_t i = 0; i < image.rgba.size(); ++i) {
        float v = image.rgba[i];
        if (!std::isfinite(v) || std::fabs(v) > maxMagnitude)
            throw Error(path, std::string(what) + " at pixel " + pixelName(i / 4, image.width));
    }
}

// OpenEXR writes through an OStream; this one collects the file in memory so it can go to disk
// through writeFileAtomic in one piece.
class MemoryOStream : public Imf::OStream {
  public:
    MemoryOStream() : Imf::OStream("memory") {}
    void write(const char c[], int n) override {
        size_t end = mPos + size_t(n);
        if (end > mBytes.size()) mBytes.resize(end);
        std::memcpy(mBytes.data() + mPos, c, size_t(n));
        mPos = end;
    }
    uint64_t tellp() override { return mPos; }
    void seekp(uint64_t pos) override { mPos = size_t(pos); }
    std::span<const std::byte> bytes() const { return std::as_bytes(std::span<const char>(mBytes)); }

  private:
    std::vector<char> mBytes;
    size_t mPos = 0;
};

std::vector<char> readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path, "cannot open file");
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void requireFile(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, "file not found");
    if (!fs::is_regular_file(path, ec)) throw Error(path, "not a regular file");
}

void requireSize(const fs::path& path, long width, long height) {
    if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
        throw Error(path, "unsupported image size " + std::to_string(width) + "x" + std::to_string(height));
}

ImageRGBA readExr(const fs::path& path) {
    requireFile(path);
    if (!Imf::isOpenExrFile(path.c_str())) throw Error(path, "not an OpenEXR file (bad magic number)");
    ImageRGBA image;
    try {
        Imf::RgbaInputFile file(path.c_str());
        Imath::Box2i dw = file.dataWindow();
        long width = long(dw.max.x) - dw.min.x + 1;
        long height = long(dw.max.y) - dw.min.y + 1;
        requireSize(path, width, height);
        Imf::Array2D<Imf::Rgba> pixels(height, width);
        // The frame buffer is addressed by absolute data-window coordinates.
        file.setFrameBuffer(&pixels[0][0] - dw.min.x - long(dw.min.y) * width, 1, size_t(width));
        file.readPixels(dw.min.y, dw.max.y);
        image = ImageRGBA(int(width), int(height));
        float* out = image.rgba.data();
        for (long y = 0; y < height; ++y)
            for (long x = 0; x < width; ++x, out += 4) {
                const Imf::Rgba& p = pixels[y][x];
                out[0] = p.r;
                out[1] = p.g;
                out[2] = p.b;
                out[3] = p.a;
            }
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path, std::string("cannot read OpenEXR file (corrupt or unsupported): ") + e.what());
    }
    for (size_t i = 0; i < image.rgba.size(); ++i)
        if (!std::isfinite(image.rgba[i]))
            throw Error(path, "NaN or infinite value in EXR data at pixel " + pixelName(i / 4, image.width));
    return image;
}

ImageRGBA readPng(const fs::path& path) {
    requireFile(path);
    std::vector<char> bytes = readBytes(path);
    if (bytes.size() < 8 || std::memcmp(bytes.data(), kPngSignature, 8) != 0)
        throw Error(path, "not a PNG file (bad signature)");
    cv::Mat mat;
    try {
        mat = cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8UC1, bytes.data()), cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        throw Error(path, std::string("cannot decode PNG: ") + e.what());
    }
    if (mat.empty()) throw Error(path, "cannot decode PNG (corrupt or truncated)");
    requireSize(path, mat.cols, mat.rows);
    const int channels = mat.channels();
    if (mat.depth() != CV_8U && mat.depth() != CV_16U) throw Error(path, "unsupported PNG sample depth");
    if (channels < 1 || channels > 4)
        throw Error(path, "unsupported PNG channel count " + std::to_string(channels));

    const bool deep = mat.depth() == CV_16U;
    const float maxCode = deep ? 65535.0f : 255.0f;
    // 8-bit: a 256-entry table; 16-bit: decoded per sample (rare: foreign renders).
    std::array<float, 256> lut{};
    for (int k = 0; k < 256; ++k)
        lut[size_t(k)] = srgbToLinear(float(k) / 255.0f);
    auto sample = [&](int y, int x, int c) -> unsigned {
        return deep ? mat.ptr<uint16_t>(y)[x * channels + c] : mat.ptr<uint8_t>(y)[x * channels + c];
    };
    auto decode = [&](unsigned code) { return deep ? srgbToLinear(float(code) / maxCode) : lut[code]; };

    ImageRGBA image(mat.cols, mat.rows);
    for (int y = 0; y < mat.rows; ++y)
        for (int x = 0; x < mat.cols; ++x) {
            float r, g, b, a = 1.0f;
            if (channels <= 2) {
                r = g = b = decode(sample(y, x, 0));
                if (channels == 2) a = float(sample(y, x, 1)) / maxCode;
            } else {
                // OpenCV orders colour channels B, G, R.
                b = decode(sample(y, x, 0));
                g = decode(sample(y, x, 1));
                r = decode(sample(y, x, 2));
                if (channels == 4) a = float(sample(y, x, 3)) / maxCode;
            }
            float* p = image.pixel(x, y);
            p[0] = r * a;
            p[1] = g * a;
            p[2] = b * a;
            p[3] = a;
        }
    return image;
}

void writeEncodedPng(const fs::path& path, const cv::Mat& mat, Durability durability = Durability::Sync) {
    std::vector<uint8_t> encoded;
    bool ok = false;
    try {
        ok = cv::imencode(".png", mat, encoded, {cv::IMWRITE_PNG_COMPRESSION, kPngCompression});
    } catch (const cv::Exception& e) {
        throw Error(path, std::string("PNG encoding failed: ") + e.what());
    }
    if (!ok) throw Error(path, "PNG encoding failed");
    writeFileAtomic(path, std::as_bytes(std::span<const uint8_t>(encoded)), durability);
}

} // namespace

void writeExr(const fs::path& path, const ImageRGBA& image, Durability durability) {
    requireNonEmpty(path, image);
    requireFinite(path, image, kHalfMax, "cannot store a NaN, infinite or beyond-half-range value in EXR");
    std::vector<Imf::Rgba> pixels(image.pixelCount());
    for (size_t i = 0; i < pixels.size(); ++i) {
        const float* p = image.rgba.data() + i * 4;
        pixels[i] = Imf::Rgba(p[0], p[1], p[2], p[3]);
    }
    MemoryOStream stream;
    try {
        Imf::Header header(image.width, image.height);
        header.compression() = Imf::ZIP_COMPRESSION;
        Imf::RgbaOutputFile file(stream, header, Imf::WRITE_RGBA);
        file.setFrameBuffer(pixels.data(), 1, size_t(image.width));
        file.writePixels(image.height);
    } catch (const std::exception& e) {
        throw Error(path, std::string("OpenEXR encoding failed: ") + e.what());
    }
    // The RgbaOutputFile is closed (its offset table written) when it goes out of scope above.
    writeFileAtomic(path, stream.bytes(), durability);
}

void writePng(const fs::path& path, const ImageRGBA& image, Durability durability) {
    requireNonEmpty(path, image);
    requireFinite(path, image, std::numeric_limits<float>::max(),
                  "cannot store a NaN or infinite value in PNG");
    SrgbEncoder encode;
    cv::Mat mat(image.height, image.width, CV_8UC4);
    for (int y = 0; y < image.height; ++y) {
        uint8_t* row = mat.ptr<uint8_t>(y);
        for (int x = 0; x < image.width; ++x, row += 4) {
            const float* p = image.pixel(x, y);
            float a = std::clamp(p[3], 0.0f, 1.0f);
            uint8_t code = uint8_t(std::lround(a * 255.0f));
            // Straight colour from premultiplied. Where alpha rounds to code 0 the colour is invisible
            // and lost on reading anyway: store black, so PNG -> image -> PNG reproduces the file.
            auto straight = [&](float c) {
                return code > 0 ? encode(std::clamp(c / a, 0.0f, 1.0f)) : uint8_t(0);
            };
            row[0] = straight(p[2]); // B, G, R, A: OpenCV's order
            row[1] = straight(p[1]);
            row[2] = straight(p[0]);
            row[3] = code;
        }
    }
    writeEncodedPng(path, mat, durability);
}

void writePngRgb8(const fs::path& path, int width, int height, std::span<const uint8_t> rgb) {
    if (width <= 0 || height <= 0)
        throw Error(path, "cannot write an empty image (" + std::to_string(width) + "x" +
                              std::to_string(height) + ")");
    if (rgb.size() != size_t(width) * size_t(height) * 3)
        throw Error(path, "RGB buffer holds " + std::to_string(rgb.size()) + " bytes, expected " +
                              std::to_string(size_t(width) * size_t(height) * 3));
    cv::Mat mat(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y) {
        uint8_t* row = mat.ptr<uint8_t>(y);
        const uint8_t* in = rgb.data() + size_t(y) * size_t(width) * 3;
        for (int x = 0; x < width; ++x) {
            row[x * 3 + 0] = in[x * 3 + 2];
            row[x * 3 + 1] = in[x * 3 + 1];
            row[x * 3 + 2] = in[x * 3 + 0];
        }
    }
    writeEncodedPng(path, mat);
}

ImageRGBA readImage(const fs::path& path) {
    std::string ext = lowerExtension(path);
    if (ext == ".exr") return readExr(path);
    if (ext == ".png") return readPng(path);
    throw Error(path, "unsupported image file extension '" + path.extension().string() +
                          "' (expected .exr or .png)");
}

void writeImage(const fs::path& path, const ImageRGBA& image) {
    std::string ext = lowerExtension(path);
    if (ext == ".exr") return writeExr(path, image);
    if (ext == ".png") return writePng(path, image);
    throw Error(path, "unsupported image file extension '" + path.extension().string() +
                          "' (expected .exr or .png)");
}

} // namespace eigenpack
