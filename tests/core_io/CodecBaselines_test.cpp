#include "eigenpack/core/MeasureViews.h"
#include "eigenpack/io/CodecBaselines.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <gtest/gtest.h>
#include <random>
#include <sstream>

using namespace eigenpack;

namespace {

// 4 views of 32 x 32: smooth colour gradients plus a soft disc, different per view.
ImageSet smallSet() {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = 4, .elevationCount = 1});
    for (int v = 0; v < 4; ++v) {
        ImageRGBA img(32, 32);
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                float* p = img.pixel(x, y);
                const float d = std::hypot(float(x) - 12.0f - 2.0f * float(v), float(y) - 16.0f);
                const float disc = 1.0f / (1.0f + std::exp(d - 8.0f));
                p[0] = 0.2f + 0.6f * float(x) / 31.0f * (1 - disc) + 0.7f * disc;
                p[1] = 0.1f + 0.5f * float(y) / 31.0f;
                p[2] = 0.3f + 0.2f * std::sin(0.3f * float(x + y) + float(v));
                p[3] = 1.0f;
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

} // namespace

TEST(CodecBaselines, BytesFollowTheFormatsAndQualityFollowsTheRate) {
    const ImageSet set = smallSet();
    CodecBaselineSettings s;
    s.astcBlocks = {4, 8, 12};
    s.jpegQualities = {50, 97};
    s.webpQualities = {50, 97};
    s.threads = 2;
    const std::vector<ComparePoint> p = codecBaselines(set, s);
    ASSERT_EQ(p.size(), 3u + 1u + 2u + 2u + 1u);
    EXPECT_EQ(p[8].method, "rgb8");
    EXPECT_EQ(p[8].bytes, 4u * 32 * 32 * 3);
    EXPECT_GT(p[8].psnrDb, p[0].psnrDb) << "no codec beats its own 8-bit input";
    EXPECT_EQ(p[8].peak, 1.0f);
    EXPECT_EQ(p[0].bytes, 4u * 8 * 8 * 16); // ASTC 4x4: 64 blocks of 16 bytes per view
    EXPECT_EQ(p[1].bytes, 4u * 4 * 4 * 16); // 8x8
    EXPECT_EQ(p[2].bytes, 4u * 3 * 3 * 16); // 12x12: 32 / 12 rounded up
    EXPECT_GT(p[0].psnrDb, p[1].psnrDb);
    EXPECT_GT(p[1].psnrDb, p[2].psnrDb);
    EXPECT_EQ(p[3].method, "bc1");
    EXPECT_EQ(p[3].bytes, 4u * 64 * 8); // 8 bytes per 4x4 block
    EXPECT_EQ(p[4].method, "jpg");
    EXPECT_LT(p[4].bytes, p[5].bytes);
    EXPECT_LT(p[4].psnrDb, p[5].psnrDb);
    EXPECT_EQ(p[6].method, "webp");
    EXPECT_LT(p[6].bytes, p[7].bytes);
    EXPECT_LT(p[6].psnrDb, p[7].psnrDb);
    for (const auto& q : p) {
        // Player memory: texture codecs as stored, the others one RGBA8 texture + their bytes.
        const bool texture = q.method == "astc" || q.method == "bc1";
        EXPECT_EQ(q.playerBytes, texture ? q.bytes : q.bytes + 32 * 32 * 4) << q.method;
        EXPECT_EQ(q.accessFrames, 1) << q.method;
        EXPECT_GT(q.psnrDb, 20.0) << q.method << " " << q.params;
        EXPECT_LT(q.psnrDb, 60.0) << "8-bit input caps PSNR near 59 dB";
        EXPECT_GT(q.ssim, 0.5);
        EXPECT_LE(q.ssim, 1.0);
    }
}

TEST(CodecBaselines, ValuesAboveOneAreScaledNotClipped) {
    ImageSet bright = smallSet();
    for (ImageRGBA& img : bright.images)
        for (float& x : img.rgba)
            x *= 2.0f; // shaded highlights reach 2
    CodecBaselineSettings s;
    s.astcBlocks = {};
    s.bc1 = false;
    s.jpegQualities = {};
    s.webpQualities = {};
    const std::vector<ComparePoint> p = codecBaselines(bright, s);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_NEAR(p[0].peak, 2.0f * 0.9f, 0.1f);
    // Uniform rounding at step peak / 255: PSNR about 10 log10(12 (255 / peak)^2) ~ 54 dB.
    EXPECT_GT(p[0].psnrDb, 50.0);
}

TEST(CodecBaselines, MeasureViewsCsvAndZstd) {
    const ImageSet set = smallSet();
    MeasureOptions two;
    two.threads = 2;
    SetMetrics m = measureViews(
        set, [&](int v, ImageRGBA& out) { out = set.images[size_t(v)]; }, two);
    EXPECT_TRUE(std::isinf(m.psnrOverall));
    EXPECT_NEAR(m.ssimMean, 1.0, 1e-9);
    m = measureViews(
        set,
        [&](int v, ImageRGBA& out) {
            out = set.images[size_t(v)];
            for (float& x : out.rgba)
                x += 0.01f; // MSE 1e-4 -> 40 dB
        },
        two);
    EXPECT_NEAR(m.psnrOverall, 40.0, 1e-3);

    const std::string csv = compareCsv({{"astc", "8x8 medium", 1234, 40.5, 0.97, 0, 1234},
                                        {"hevc-gop10", "crf 20", 99, 41.25, 0.98, 0, 4195, 10}});
    EXPECT_EQ(csv, "method,params,bytes,psnr_db,ssim,player_bytes,access_frames\nastc,8x8 "
                   "medium,1234,40.5000,0.970000,1234,1\nhevc-gop10,crf 20,99,41.2500,0.980000,4195,10\n");

    std::vector<std::byte> zeros(100000, std::byte{0}), noise(100000);
    std::mt19937 rng(1);
    for (auto& b : noise)
        b = std::byte(rng() & 0xffu);
    EXPECT_LT(zstdCompressedSize(zeros, 3), 100u);
    EXPECT_GT(zstdCompressedSize(noise, 3), 99000u);

    EXPECT_THROW(codecBaselines(ImageSet{}, {}), Error);
    CodecBaselineSettings bad;
    bad.astcBlocks = {13}; // not an ASTC block size
    bad.bc1 = false;
    bad.raw8 = false;
    bad.jpegQualities = {};
    bad.webpQualities = {};
    try {
        codecBaselines(set, bad);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("astcenc: block size 13"), std::string::npos) << e.what();
    }
}
