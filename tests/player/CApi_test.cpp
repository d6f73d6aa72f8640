// The C API (eigenpack_player.h): results equal PlayerPack's, sizes are the runtime's, and every
// failure comes back as a status and a one-line message -- nothing throws across the boundary.
#include "GoldenPacks.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/eigenpack_player.h"

#include <cmath>
#include <gtest/gtest.h>
#include <string>
#include <thread>

using namespace eigenpack;
using namespace eigenpack::test;

namespace {

struct Handle {
    eigenpack_player* p = nullptr;
    ~Handle() { eigenpack_player_close(p); }
};

std::vector<std::byte> goldenBytes(const std::string& file) {
    return readBytes(goldenDataDir() / file);
}

TEST(CApi, VersionAndStatusNames) {
    EXPECT_EQ(eigenpack_player_version(), static_cast<unsigned long>(EIGENPACK_PLAYER_VERSION));
    EXPECT_STREQ(eigenpack_player_version_string(), "0.1.0");
    EXPECT_STREQ(eigenpack_status_name(EIGENPACK_OK), "ok");
    EXPECT_STREQ(eigenpack_status_name(EIGENPACK_ERROR_BAD_PACK), "bad pack");
    EXPECT_STREQ(eigenpack_status_name(eigenpack_status(99)), "unknown status");
}

TEST(CApi, InfoMatchesPlayerPack) {
    for (const GoldenEntry& e : readGoldenManifest()) {
        SCOPED_TRACE(e.file);
        const std::vector<std::byte> bytes = goldenBytes(e.file);
        Handle h;
        ASSERT_EQ(eigenpack_player_open_memory(bytes.data(), bytes.size(), e.file.c_str(), nullptr, &h.p),
                  EIGENPACK_OK)
            << eigenpack_player_last_error();
        const PlayerPack pack = PlayerPack::fromBytes(bytes, e.file);
        eigenpack_pack_info info{};
        ASSERT_EQ(eigenpack_player_get_info(h.p, &info), EIGENPACK_OK);
        EXPECT_EQ(info.format_version, int(e.version));
        EXPECT_EQ(info.width, pack.runtime().imageWidth);
        EXPECT_EQ(info.height, pack.runtime().imageHeight);
        EXPECT_EQ(info.cell_size, pack.runtime().cellSize);
        EXPECT_EQ(info.view_count, pack.viewCount());
        EXPECT_EQ(info.scores_per_view, int(pack.scoresPerView()));
        EXPECT_EQ(info.max_k, pack.runtime().maxK);
        EXPECT_EQ(info.scores_coded, e.version >= 2 ? 1 : 0);
        EXPECT_EQ(info.channel_mode,
                  e.version == 2 ? EIGENPACK_CHANNELS_PER_CHANNEL : EIGENPACK_CHANNELS_JOINT_RGBA);
        EXPECT_EQ(info.file_bytes, bytes.size());
        EXPECT_EQ(info.cpu_bytes, pack.cpuBytes());
        EXPECT_EQ(info.bytes_per_frame, pack.runtime().basisBytes() + pack.scoresPerView() * 4 +
                                            pack.runtime().blocks.size() * sizeof(RuntimeBlock));
        for (int v = 0; v < info.view_count; ++v) {
            float az = -1, el = -1;
            ASSERT_EQ(eigenpack_player_view_angles(h.p, v, &az, &el), EIGENPACK_OK);
            EXPECT_EQ(az, pack.viewAzEl()[size_t(v)][0]);
            EXPECT_EQ(el, pack.viewAzEl()[size_t(v)][1]);
        }
    }
}

TEST(CApi, ScoresBlendAndReconstructionMatchTheLibrary) {
    const GoldenEntry e = readGoldenManifest().back();
    const std::vector<std::byte> bytes = goldenBytes(e.file);
    Handle h;
    const eigenpack_open_options options{1, 1}; // one thread, fp32 basis
    ASSERT_EQ(eigenpack_player_open_memory(bytes.data(), bytes.size(), "x.epk", &options, &h.p),
              EIGENPACK_OK);
    const PlayerPack pack = PlayerPack::fromBytes(bytes, "x.epk", StorageType::Float32);
    const size_t n = pack.scoresPerView();
    std::vector<float> a(n), b(n);
    ASSERT_EQ(eigenpack_player_decode_scores(h.p, 3, a.data(), n), EIGENPACK_OK);
    pack.decodeScores(3, b);
    EXPECT_EQ(a, b);

    for (eigenpack_blend_mode mode : {EIGENPACK_BLEND_NEAREST, EIGENPACK_BLEND_BILINEAR}) {
        eigenpack_blend used{};
        ASSERT_EQ(eigenpack_player_blend_scores(h.p, 123.0f, -3.0f, mode, a.data(), n, &used), EIGENPACK_OK);
        const SurroundingViews around = pack.surrounding(
            123.0f, -3.0f, mode == EIGENPACK_BLEND_NEAREST ? BlendMode::Nearest : BlendMode::Bilinear);
        pack.blendScores(around, b);
        EXPECT_EQ(a, b);
        ASSERT_EQ(used.count, around.count);
        EXPECT_EQ(used.count, mode == EIGENPACK_BLEND_NEAREST ? 1 : 4);
        float sum = 0;
        for (int i = 0; i < used.count; ++i) {
            EXPECT_EQ(used.view[i], around.index[size_t(i)]);
            sum += used.weight[i];
        }
        EXPECT_NEAR(sum, 1.0f, 1e-6f);
    }

    // fp32 basis: the SIMD path is within fp rounding of the reference, RGBA8 within one code.
    const size_t values = size_t(pack.runtime().imageWidth) * size_t(pack.runtime().imageHeight) * 4;
    std::vector<float> image(values);
    std::vector<unsigned char> rgba8(values);
    ASSERT_EQ(eigenpack_player_reconstruct_float(h.p, a.data(), n, image.data(), values), EIGENPACK_OK);
    ASSERT_EQ(eigenpack_player_reconstruct_rgba8(h.p, a.data(), n, rgba8.data(), values), EIGENPACK_OK);
    const PackModel model = parsePack(bytes, "x.epk");
    const std::vector<uint8_t> reference = referenceScoresRgba8(model, a);
    const std::vector<uint8_t> fromFloat = toRgba8(image);
    for (size_t i = 0; i < values; ++i) {
        ASSERT_LE(std::abs(int(rgba8[i]) - int(reference[i])), 1) << i;
        ASSERT_LE(std::abs(int(fromFloat[i]) - int(rgba8[i])), 1) << i;
    }
}

TEST(CApi, FailuresReturnAStatusAndAMessage) {
    const std::vector<std::byte> bytes = goldenBytes(readGoldenManifest().front().file);
    eigenpack_player* p = reinterpret_cast<eigenpack_player*>(1);
    EXPECT_EQ(eigenpack_player_open_memory(nullptr, 10, "a.epk", nullptr, &p),
              EIGENPACK_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(p, nullptr);
    EXPECT_EQ(std::string(eigenpack_player_last_error()), "eigenpack_player_open_memory: bytes is NULL");

    std::vector<std::byte> bad = bytes;
    bad[0] = std::byte{'X'};
    EXPECT_EQ(eigenpack_player_open_memory(bad.data(), bad.size(), "bad.epk", nullptr, &p),
              EIGENPACK_ERROR_BAD_PACK);
    EXPECT_EQ(p, nullptr);
    EXPECT_EQ(std::string(eigenpack_player_last_error()).rfind("bad.epk: header: wrong magic", 0), 0u)
        << eigenpack_player_last_error();
    EXPECT_EQ(eigenpack_player_open_memory(bytes.data(), 100, nullptr, nullptr, &p),
              EIGENPACK_ERROR_BAD_PACK);
    EXPECT_EQ(std::string(eigenpack_player_last_error()).rfind("pack: ", 0), 0u)
        << eigenpack_player_last_error();
    const eigenpack_open_options negative{-1, 0};
    EXPECT_EQ(eigenpack_player_open_memory(bytes.data(), bytes.size(), nullptr, &negative, &p),
              EIGENPACK_ERROR_INVALID_ARGUMENT);

    Handle h;
    ASSERT_EQ(eigenpack_player_open_memory(bytes.data(), bytes.size(), "g.epk", nullptr, &h.p), EIGENPACK_OK);
    eigenpack_pack_info info{};
    ASSERT_EQ(eigenpack_player_get_info(h.p, &info), EIGENPACK_OK);
    std::vector<float> scores(size_t(info.scores_per_view));
    EXPECT_EQ(eigenpack_player_decode_scores(h.p, info.view_count, scores.data(), scores.size()),
              EIGENPACK_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(eigenpack_player_last_error()).find("view 8 out of range (8 views)"),
              std::string::npos)
        << eigenpack_player_last_error();
    EXPECT_EQ(eigenpack_player_decode_scores(h.p, 0, scores.data(), scores.size() - 1),
              EIGENPACK_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(eigenpack_player_last_error()).find("the score buffer holds"), std::string::npos);
    std::vector<unsigned char> small(10);
    EXPECT_EQ(
        eigenpack_player_reconstruct_rgba8(h.p, scores.data(), scores.size(), small.data(), small.size()),
        EIGENPACK_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(eigenpack_player_blend_scores(h.p, NAN, 0, EIGENPACK_BLEND_BILINEAR, scores.data(),
                                            scores.size(), nullptr),
              EIGENPACK_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(eigenpack_player_blend_scores(h.p, 0, 0, eigenpack_blend_mode(7), scores.data(), scores.size(),
                                            nullptr),
              EIGENPACK_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(eigenpack_player_get_info(nullptr, &info), EIGENPACK_ERROR_INVALID_ARGUMENT);
    float az = 0, el = 0;
    EXPECT_EQ(eigenpack_player_view_angles(h.p, -1, &az, &el), EIGENPACK_ERROR_INVALID_ARGUMENT);
    eigenpack_player_close(nullptr);
}

// options.basis_float32 doubles the runtime basis (the bytes a frame reads and the handle keeps).
TEST(CApi, Float32BasisOption) {
    const std::vector<std::byte> bytes = goldenBytes(readGoldenManifest().front().file);
    Handle half, full;
    const eigenpack_open_options fp32{0, 1};
    ASSERT_EQ(eigenpack_player_open_memory(bytes.data(), bytes.size(), "a", nullptr, &half.p), EIGENPACK_OK);
    ASSERT_EQ(eigenpack_player_open_memory(bytes.data(), bytes.size(), "a", &fp32, &full.p), EIGENPACK_OK);
    eigenpack_pack_info a{}, b{};
    eigenpack_player_get_info(half.p, &a);
    eigenpack_player_get_info(full.p, &b);
    const PlayerPack pack = PlayerPack::fromBytes(bytes, "a");
    EXPECT_EQ(b.bytes_per_frame - a.bytes_per_frame, pack.runtime().basisBytes());
    EXPECT_EQ(b.cpu_bytes - a.cpu_bytes, pack.runtime().basisBytes());
}

TEST(CApi, LastErrorIsPerThread) {
    eigenpack_player* p = nullptr;
    EXPECT_EQ(eigenpack_player_open_memory(nullptr, 1, nullptr, nullptr, &p),
              EIGENPACK_ERROR_INVALID_ARGUMENT);
    std::string other = "unset";
    std::thread([&] { other = eigenpack_player_last_error(); }).join();
    EXPECT_EQ(other, "");
    EXPECT_NE(std::string(eigenpack_player_last_error()), "");
}

} // namespace
