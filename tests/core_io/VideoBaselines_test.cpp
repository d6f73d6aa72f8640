#include "eigenpack/io/VideoBaselines.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace eigenpack;

namespace {

constexpr int kSide = 32, kAzimuths = 6, kRings = 2;

// kRings rings of kAzimuths views of 32 x 32: a gradient and a soft disc that moves with the
// azimuth (what a turntable does), a different tint per ring.
ImageSet ringSet() {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = kAzimuths, .elevationCount = kRings});
    for (int e = 0; e < kRings; ++e)
        for (int a = 0; a < kAzimuths; ++a) {
            ImageRGBA img(kSide, kSide);
            for (int y = 0; y < kSide; ++y)
                for (int x = 0; x < kSide; ++x) {
                    float* p = img.pixel(x, y);
                    const float d = std::hypot(float(x) - 10.0f - 1.5f * float(a), float(y) - 16.0f);
                    const float disc = 1.0f / (1.0f + std::exp(d - 7.0f));
                    p[0] = 0.1f + 0.5f * float(x) / 31.0f * (1 - disc) + 0.8f * disc;
                    p[1] = 0.1f + 0.1f * float(e) + 0.5f * float(y) / 31.0f;
                    p[2] = 0.3f + 0.2f * std::sin(0.4f * float(x + y) + 0.3f * float(a));
                    p[3] = 1.0f;
                }
            set.images.push_back(std::move(img));
        }
    return set;
}

// The codecs this machine's ffmpeg can run (each test skips the others, saying why).
const VideoProbe& probe() {
    static const VideoProbe p = [] {
        VideoBaselineSettings s;
        s.codecs = {VideoCodec::Av1, VideoCodec::Hevc, VideoCodec::Vp9};
        return probeVideoCodecs(s);
    }();
    return p;
}

std::string missingText() {
    std::string s;
    for (const std::string& m : probe().missing)
        s += m + "; ";
    return s;
}

} // namespace

TEST(VideoBaselines, RingsAreSequencesInAzimuthOrder) {
    const ImageSet set = ringSet();
    const auto seqs = videoSequences(set);
    ASSERT_EQ(seqs.size(), size_t(kRings));
    int next = 0;
    for (const auto& seq : seqs) {
        ASSERT_EQ(seq.size(), size_t(kAzimuths));
        for (int v : seq)
            EXPECT_EQ(v, next++) << "elevation-major index: ring e holds e * azimuths + a";
    }
}

TEST(VideoBaselines, RandomAccessCost) {
    const std::vector<std::vector<int>> rings(3, std::vector<int>(8));
    EXPECT_EQ(videoRandomAccess(rings, 1).worst, 1);
    EXPECT_DOUBLE_EQ(videoRandomAccess(rings, 1).mean, 1.0);
    // gop 3 over 8 views: costs 1 2 3 1 2 3 1 2.
    EXPECT_EQ(videoRandomAccess(rings, 3).worst, 3);
    EXPECT_DOUBLE_EQ(videoRandomAccess(rings, 3).mean, 15.0 / 8.0);
    // A GOP longer than the ring: the ring is one GOP, (n + 1) / 2 on average.
    EXPECT_EQ(videoRandomAccess(rings, 100).worst, 8);
    EXPECT_DOUBLE_EQ(videoRandomAccess(rings, 100).mean, 4.5);
}

TEST(VideoBaselines, MissingFfmpegIsOneLineAndNoPoints) {
    VideoBaselineSettings s;
    s.ffmpeg = "/no/such/dir/ffmpeg";
    const VideoProbe p = probeVideoCodecs(s);
    EXPECT_TRUE(p.usable.empty());
    ASSERT_EQ(p.missing.size(), 1u);
    EXPECT_NE(p.missing[0].find("not found"), std::string::npos) << p.missing[0];
    std::vector<std::string> said;
    const auto points = videoBaselines(ringSet(), s, [&](const std::string& l) { said.push_back(l); });
    EXPECT_TRUE(points.empty());
    ASSERT_EQ(said.size(), 1u);
    EXPECT_EQ(said[0], p.missing[0]);
    EXPECT_THROW(videoCodecFromName("h264"), Error);
    EXPECT_EQ(videoCodecFromName("av1-aom"), VideoCodec::Av1Aom);
}

class VideoCodecTest : public ::testing::TestWithParam<VideoCodec> {};

// Fine and coarse quality points of the tests (x265's CRF scale is shorter than the others').
std::vector<int> testCrf(VideoCodec codec) {
    return codec == VideoCodec::Hevc ? std::vector<int>{12, 36} : std::vector<int>{20, 50};
}

TEST_P(VideoCodecTest, QualityRisesAndBytesFallWithTheQualitySetting) {
    const VideoCodec codec = GetParam();
    const auto& usable = probe().usable;
    if (std::find(usable.begin(), usable.end(), codec) == usable.end())
        GTEST_SKIP() << videoCodecName(codec) << " not available: " << missingText();
    const ImageSet set = ringSet();
    VideoBaselineSettings s;
    s.codecs = {codec};
    s.gops = {1};
    s.av1Crf = s.hevcCrf = s.vp9Crf = testCrf(codec);
    s.threads = 2;
    const std::vector<ComparePoint> p = videoBaselines(set, s);
    ASSERT_EQ(p.size(), 2u);
    const ComparePoint &fine = p[0], &coarse = p[1];
    const std::string name = videoCodecName(codec);
    EXPECT_EQ(fine.method, name + "-intra");
    EXPECT_GT(fine.psnrDb, coarse.psnrDb + 1.0) << "PSNR rises with quality";
    EXPECT_GT(fine.bytes, coarse.bytes) << "bytes fall with lower quality";
    EXPECT_GT(coarse.psnrDb, 20.0);
    EXPECT_LT(fine.psnrDb, 60.0) << "no codec beats its 8-bit input";
    EXPECT_GE(fine.ssim, coarse.ssim);
    EXPECT_LE(fine.ssim, 1.0);
    for (const ComparePoint& q : p) {
        EXPECT_EQ(q.accessFrames, 1) << "all-intra: one frame decoded per view";
        EXPECT_EQ(q.params.find(','), std::string::npos) << "params are one CSV field: " << q.params;
        EXPECT_EQ(q.playerBytes, q.bytes + uint64_t(kSide * kSide * 4));
        EXPECT_LT(q.bytes, uint64_t(kSide * kSide * 3 * set.size())) << "less than the raw input";
    }
}

TEST_P(VideoCodecTest, EveryViewOfARingComesBackIntraOrInGops) {
    const VideoCodec codec = GetParam();
    const auto& usable = probe().usable;
    if (std::find(usable.begin(), usable.end(), codec) == usable.end())
        GTEST_SKIP() << videoCodecName(codec) << " not available: " << missingText();
    const ImageSet set = ringSet();
    const auto seqs = videoSequences(set);
    const std::vector<int>& ring = seqs[1];
    std::vector<uint8_t> rgb(size_t(kSide * kSide * 3) * ring.size());
    for (size_t f = 0; f < ring.size(); ++f)
        for (size_t i = 0; i < size_t(kSide * kSide); ++i)
            for (size_t c = 0; c < 3; ++c)
                rgb[(f * kSide * kSide + i) * 3 + c] =
                    codecByte(set.images[size_t(ring[f])].rgba[4 * i + c], 1.0f);
    const VideoBaselineSettings s;
    const int crf = testCrf(codec)[0];
    const VideoSequence intra =
        codeVideoSequence(rgb, kSide, kSide, int(ring.size()), codec, crf, 1, s, "ring 1");
    const VideoSequence gop =
        codeVideoSequence(rgb, kSide, kSide, int(ring.size()), codec, crf, 3, s, "ring 1");
    for (const VideoSequence* q : {&intra, &gop}) {
        EXPECT_EQ(q->decodedFrames, kAzimuths) << "one decoded frame per view";
        EXPECT_EQ(q->decoded.size(), rgb.size());
        EXPECT_GT(q->bytes, 0u);
    }
    EXPECT_LT(gop.bytes, intra.bytes) << "predicted frames cost less than key frames";
}

// One codec is enough for the message (each ffmpeg start costs a few tenths of a second).
TEST(VideoBaselines, FailureNamesTheCodecAndTheRing) {
    if (probe().usable.empty()) GTEST_SKIP() << "no video codec available: " << missingText();
    const VideoCodec codec = probe().usable.back();
    VideoBaselineSettings s;
    s.codecs = {codec};
    s.gops = {1};
    s.av1Crf = s.hevcCrf = s.vp9Crf = {20};
    s.svtPreset = 99; // out of every encoder's range
    s.x265Preset = "no-such-preset";
    s.vp9CpuUsed = 99;
    try {
        videoBaselines(ringSet(), s);
        FAIL() << "an invalid preset was accepted";
    } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(videoCodecName(codec)), std::string::npos) << m;
        EXPECT_NE(m.find("ring 0"), std::string::npos) << m;
        EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
    }
}

INSTANTIATE_TEST_SUITE_P(Codecs, VideoCodecTest,
                         ::testing::Values(VideoCodec::Av1, VideoCodec::Hevc, VideoCodec::Vp9),
                         [](const auto& info) {
                             std::string n = videoCodecName(info.param);
                             for (char& c : n)
                                 if (c == '-') c = '_';
                             return n;
                         });
