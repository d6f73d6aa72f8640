// Codec baselines (CodecBaselines.h): astcenc, libsquish, OpenCV imencode/imdecode, zstd.
#include "eigenpack/io/CodecBaselines.h"

#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <astcenc.h>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <squish.h>
#include <type_traits>
#include <zstd.h>

namespace eigenpack {

namespace {

int threadCount(int requested) {
    return parallelThreads(requested);
}

// 8-bit code of a value in [0, peak] (peak >= 1: the set's largest RGB value, so shaded
// highlights above 1 are not clipped away from the codecs).
uint8_t toByte(float v, float peak) {
    return codecByte(v, peak);
}
float fromByte(uint8_t b, float peak) {
    return codecValue(b, peak);
}

// RGBA8 (alpha 255) of a view's premultiplied RGB.
std::vector<uint8_t> rgba8(const ImageRGBA& img, float peak) {
    std::vector<uint8_t> out(img.pixelCount() * 4);
    for (size_t i = 0; i < img.pixelCount(); ++i) {
        for (int c = 0; c < 3; ++c)
            out[4 * i + size_t(c)] = toByte(img.rgba[4 * i + size_t(c)], peak);
        out[4 * i + 3] = 255;
    }
    return out;
}

void fromRgba8(const std::vector<uint8_t>& rgba, ImageRGBA& out, int w, int h, float peak) {
    out = ImageRGBA(w, h);
    for (size_t i = 0; i < out.pixelCount(); ++i) {
        for (int c = 0; c < 3; ++c)
            out.rgba[4 * i + size_t(c)] = fromByte(rgba[4 * i + size_t(c)], peak);
        out.rgba[4 * i + 3] = 1.0f;
    }
}

// Per-view figures in fixed slots (filled by any thread), summed in view order at the end.
struct Sums {
    std::vector<double> mse, ssim;
    std::vector<uint64_t> bytes;
    explicit Sums(int views) : mse(size_t(views)), ssim(size_t(views)), bytes(size_t(views)) {}
};

ComparePoint finish(const std::string& method, const std::string& params, const Sums& s) {
    ComparePoint p;
    p.method = method;
    p.params = params;
    for (uint64_t b : s.bytes)
        p.bytes += b;
    p.psnrDb = setPsnr(s.mse);
    double ssimSum = 0;
    for (double q : s.ssim)
        ssimSum += q;
    p.ssim = ssimSum / double(s.ssim.size());
    return p;
}

void addView(Sums& s, int view, const ImageRGBA& ref, const ImageRGBA& test, uint64_t bytes) {
    const ViewMetrics m = measureView(ref, test, SsimSet::Gaussian11);
    s.mse[size_t(view)] = m.mse;
    s.ssim[size_t(view)] = m.ssim;
    s.bytes[size_t(view)] = bytes;
}

// The image a fixed-rate codec codes: the view, or its area-downscaled copy at w x h.
ImageRGBA codedInput(const ImageRGBA& img, int w, int h) {
    if (w == img.width && h == img.height) return img;
    const cv::Mat src(img.height, img.width, CV_32FC4, const_cast<float*>(img.rgba.data()));
    ImageRGBA out(w, h);
    cv::Mat dst(h, w, CV_32FC4, out.rgba.data());
    cv::resize(src, dst, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    return out;
}

// The decoded image back at the render's size (bilinear), for the metrics.
ImageRGBA atFullSize(ImageRGBA decoded, int w, int h) {
    if (w == decoded.width && h == decoded.height) return decoded;
    const cv::Mat src(decoded.height, decoded.width, CV_32FC4, decoded.rgba.data());
    ImageRGBA out(w, h);
    cv::Mat dst(h, w, CV_32FC4, out.rgba.data());
    cv::resize(src, dst, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    return out;
}

std::string atSize(int w, int h, const ImageSet& set) {
    return w == set.width() && h == set.height() ? std::string() : cat(" at ", w, "x", h);
}

// body(view, worker) for every view of the set on `threads` threads (parallelFor).
template <class Body> void forEachView(const ImageSet& set, int threads, Body&& body) {
    parallelFor(
        size_t(set.size()), [&](size_t v, int worker) { body(int(v), worker); }, threads);
}

ComparePoint astcPoint(const ImageSet& set, int block, int threads, float peak, int w, int h) {
    astcenc_config config;
    if (astcenc_config_init(ASTCENC_PRF_LDR, unsigned(block), unsigned(block), 1, ASTCENC_PRE_MEDIUM, 0,
                            &config) != ASTCENC_SUCCESS)
        throw Error(cat("astcenc: block size ", block, " is not supported"));
    std::vector<astcenc_context*> contexts(size_t(threads), nullptr);
    for (auto& c : contexts)
        if (astcenc_context_alloc(&config, 1, &c) != ASTCENC_SUCCESS)
            throw Error("astcenc: context allocation failed");
    const size_t blocks = size_t((w + block - 1) / block) * size_t((h + block - 1) / block);
    const astcenc_swizzle swizzle{ASTCENC_SWZ_R, ASTCENC_SWZ_G, ASTCENC_SWZ_B, ASTCENC_SWZ_A};
    Sums sums(set.size());
    try {
        forEachView(set, threads, [&](int v, int worker) {
            astcenc_context* ctx = contexts[size_t(worker)];
            std::vector<uint8_t> in = rgba8(codedInput(set.images[size_t(v)], w, h), peak);
            void* slice = in.data();
            astcenc_image image{unsigned(w), unsigned(h), 1, ASTCENC_TYPE_U8, &slice};
            std::vector<uint8_t> coded(blocks * 16);
            astcenc_error e = astcenc_compress_image(ctx, &image, &swizzle, coded.data(), coded.size(), 0);
            astcenc_compress_reset(ctx);
            if (e != ASTCENC_SUCCESS)
                throw Error(cat("astcenc: view ", v, ": ", astcenc_get_error_string(e)));
            std::vector<uint8_t> decoded(in.size());
            void* outSlice = decoded.data();
            astcenc_image outImage{unsigned(w), unsigned(h), 1, ASTCENC_TYPE_U8, &outSlice};
            e = astcenc_decompress_image(ctx, coded.data(), coded.size(), &outImage, &swizzle, 0);
            astcenc_decompress_reset(ctx);
            if (e != ASTCENC_SUCCESS)
                throw Error(cat("astcenc: view ", v, ": ", astcenc_get_error_string(e)));
            ImageRGBA test;
            fromRgba8(decoded, test, w, h, peak);
            addView(sums, v, set.images[size_t(v)], atFullSize(std::move(test), set.width(), set.height()),
                    coded.size());
        });
    } catch (...) {
        for (auto* c : contexts)
            astcenc_context_free(c);
        throw;
    }
    for (auto* c : contexts)
        astcenc_context_free(c);
    return finish("astc", cat(block, "x", block, " medium", atSize(w, h, set)), sums);
}

ComparePoint bc1Point(const ImageSet& set, int threads, float peak, int w, int h) {
    const int flags = squish::kDxt1 | squish::kColourClusterFit;
    const size_t size = size_t(squish::GetStorageRequirements(w, h, flags));
    Sums sums(set.size());
    forEachView(set, threads, [&](int v, int) {
        std::vector<uint8_t> in = rgba8(codedInput(set.images[size_t(v)], w, h), peak);
        std::vector<uint8_t> coded(size), decoded(in.size());
        squish::CompressImage(in.data(), w, h, coded.data(), flags);
        squish::DecompressImage(decoded.data(), w, h, coded.data(), flags);
        ImageRGBA test;
        fromRgba8(decoded, test, w, h, peak);
        addView(sums, v, set.images[size_t(v)], atFullSize(std::move(test), set.width(), set.height()),
                coded.size());
    });
    return finish("bc1", "cluster fit" + atSize(w, h, set), sums);
}

// The 8-bit input itself, uncompressed: the ceiling every codec here works under.
ComparePoint rawPoint(const ImageSet& set, int threads, float peak) {
    const int w = set.width(), h = set.height();
    Sums sums(set.size());
    forEachView(set, threads, [&](int v, int) {
        ImageRGBA test;
        fromRgba8(rgba8(set.images[size_t(v)], peak), test, w, h, peak);
        addView(sums, v, set.images[size_t(v)], test, uint64_t(w) * uint64_t(h) * 3);
    });
    return finish("rgb8", "uncompressed", sums);
}

ComparePoint imagePoint(const ImageSet& set, const char* extension, int qualityFlag, int quality, int threads,
                        float peak) {
    const int w = set.width(), h = set.height();
    Sums sums(set.size());
    forEachView(set, threads, [&](int v, int) {
        const ImageRGBA& ref = set.images[size_t(v)];
        cv::Mat bgr(h, w, CV_8UC3);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float* p = ref.pixel(x, y);
                bgr.at<cv::Vec3b>(y, x) =
                    cv::Vec3b(toByte(p[2], peak), toByte(p[1], peak), toByte(p[0], peak));
            }
        std::vector<uchar> coded;
        if (!cv::imencode(extension, bgr, coded, {qualityFlag, quality}))
            throw Error(cat("OpenCV: cannot encode ", extension, " (view ", v, ")"));
        const cv::Mat back = cv::imdecode(coded, cv::IMREAD_COLOR);
        if (back.rows != h || back.cols != w)
            throw Error(cat("OpenCV: cannot decode ", extension, " (view ", v, ")"));
        ImageRGBA test(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const cv::Vec3b c = back.at<cv::Vec3b>(y, x);
                float* p = test.pixel(x, y);
                p[0] = fromByte(c[2], peak);
                p[1] = fromByte(c[1], peak);
                p[2] = fromByte(c[0], peak);
                p[3] = 1.0f;
            }
        addView(sums, v, ref, test, coded.size());
    });
    return finish(extension + 1, cat("q", quality), sums);
}

} // namespace

std::vector<ComparePoint> codecBaselines(const ImageSet& set, const CodecBaselineSettings& s,
                                         const std::function<void(const std::string&)>& progress) {
    if (set.size() == 0) throw Error("codec baselines: empty image set");
    const int threads = threadCount(s.threads);
    const float peak = codecPeak(set);
    std::vector<ComparePoint> out;
    auto say = [&](const std::string& label) {
        if (progress) progress(label);
    };
    const int cw = s.codedWidth > 0 ? s.codedWidth : set.width();
    const int ch = s.codedHeight > 0 ? s.codedHeight : set.height();
    for (int b : s.astcBlocks) {
        say(cat("ASTC ", b, "x", b));
        out.push_back(astcPoint(set, b, threads, peak, cw, ch));
    }
    if (s.bc1) {
        say("BC1");
        out.push_back(bc1Point(set, threads, peak, cw, ch));
    }
    for (int q : s.jpegQualities) {
        say(cat("JPEG q", q));
        out.push_back(imagePoint(set, ".jpg", cv::IMWRITE_JPEG_QUALITY, q, threads, peak));
    }
    for (int q : s.webpQualities) {
        say(cat("WebP q", q));
        out.push_back(imagePoint(set, ".webp", cv::IMWRITE_WEBP_QUALITY, q, threads, peak));
    }
    if (s.raw8) out.push_back(rawPoint(set, threads, peak));
    // Player memory: a texture codec's blocks are what the GPU holds; an image codec (and the raw
    // input) keeps its coded views in CPU memory and decodes the one shown into one RGBA8 texture.
    const uint64_t texture = uint64_t(set.width()) * uint64_t(set.height()) * 4;
    for (ComparePoint& p : out) {
        p.peak = peak;
        p.playerBytes = p.method == "astc" || p.method == "bc1" ? p.bytes : p.bytes + texture;
    }
    return out;
}

float codecPeak(const ImageSet& set) {
    float peak = 1.0f;
    for (const ImageRGBA& img : set.images)
        for (size_t i = 0; i < img.rgba.size(); ++i)
            if (i % 4 != 3 && std::isfinite(img.rgba[i])) peak = std::max(peak, img.rgba[i]);
    return peak;
}

std::array<int, 2> codedSizeForBytes(int width, int height, int views, int block, uint64_t bytes) {
    // BC1: 4x4 blocks of 8 bytes; ASTC: block x block of 16 bytes.
    const int side = block > 0 ? block : 4;
    const uint64_t perBlock = block > 0 ? 16 : 8;
    std::array<int, 2> best{0, 0};
    for (int w = 1; w <= width; ++w) {
        const int h = std::max(1, int(std::lround(double(w) * height / width)));
        const uint64_t blocks = uint64_t((w + side - 1) / side) * uint64_t((h + side - 1) / side);
        if (blocks * perBlock * uint64_t(views) <= bytes) best = {w, h};
    }
    return best;
}

uint64_t zstdCompressedSize(std::span<const std::byte> bytes, int level) {
    std::vector<std::byte> out(ZSTD_compressBound(bytes.size()));
    const size_t n = ZSTD_compress(out.data(), out.size(), bytes.data(), bytes.size(), level);
    if (ZSTD_isError(n)) throw Error(cat("zstd: ", ZSTD_getErrorName(n)));
    return n;
}

std::string compareCsv(const std::vector<ComparePoint>& points) {
    std::string csv = "method,params,bytes,psnr_db,ssim,player_bytes,access_frames\n";
    for (const ComparePoint& p : points) {
        char line[256];
        std::snprintf(line, sizeof line, ",%llu,%.4f,%.6f,%llu,%d\n",
                      static_cast<unsigned long long>(p.bytes), p.psnrDb, p.ssim,
                      static_cast<unsigned long long>(p.playerBytes), p.accessFrames);
        csv.append(p.method).append(",").append(p.params).append(line);
    }
    return csv;
}

} // namespace eigenpack
