// Compiled with -fno-exceptions -fno-rtti (as engines build): uses only the C API. Opens a golden
// pack, hits every kind of failure (which must come back as a status, not an exception), then
// reconstructs a blended direction in float and checks it against its own RGBA8 output.
// Usage: noexcept_consumer PACK
#include "eigenpack/player/eigenpack_player.h"

#include <cmath>
#include <cstdio>
#include <vector>

namespace {

int failures = 0;

void expect(bool ok, const char* what) {
    if (!ok) {
        std::printf("FAILED: %s (last error: %s)\n", what, eigenpack_player_last_error());
        ++failures;
    }
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: noexcept_consumer PACK\n");
        return 2;
    }
    std::FILE* f = std::fopen(argv[1], "rb");
    if (!f) {
        std::printf("%s: cannot open\n", argv[1]);
        return 1;
    }
    std::vector<unsigned char> bytes;
    for (int c; (c = std::fgetc(f)) != EOF;)
        bytes.push_back(static_cast<unsigned char>(c));
    std::fclose(f);

    eigenpack_player* player = nullptr;
    // Failures the library reports by throwing internally.
    std::vector<unsigned char> bad = bytes;
    bad[bad.size() / 2] ^= 0x5a;
    expect(eigenpack_player_open_memory(bad.data(), bad.size(), "damaged.epk", nullptr, &player) ==
               EIGENPACK_ERROR_BAD_PACK,
           "a damaged pack is refused");
    expect(player == nullptr, "no handle for a damaged pack");
    expect(eigenpack_player_open_memory(bytes.data(), 3, "short.epk", nullptr, &player) ==
               EIGENPACK_ERROR_BAD_PACK,
           "a truncated pack is refused");

    expect(eigenpack_player_open_memory(bytes.data(), bytes.size(), argv[1], nullptr, &player) ==
               EIGENPACK_OK,
           "the pack opens");
    if (!player) return 1;
    eigenpack_pack_info info{};
    expect(eigenpack_player_get_info(player, &info) == EIGENPACK_OK, "info");
    std::vector<float> scores(static_cast<size_t>(info.scores_per_view));
    expect(eigenpack_player_decode_scores(player, info.view_count, scores.data(), scores.size()) ==
               EIGENPACK_ERROR_INVALID_ARGUMENT,
           "a view out of range is refused");
    eigenpack_blend used{};
    expect(eigenpack_player_blend_scores(player, 100.0f, 5.0f, EIGENPACK_BLEND_BILINEAR, scores.data(),
                                         scores.size(), &used) == EIGENPACK_OK,
           "blend");
    const size_t values = static_cast<size_t>(info.width) * static_cast<size_t>(info.height) * 4;
    std::vector<float> image(values);
    std::vector<unsigned char> rgba8(values);
    expect(eigenpack_player_reconstruct_float(player, scores.data(), scores.size(), image.data(), values) ==
               EIGENPACK_OK,
           "float reconstruction");
    expect(eigenpack_player_reconstruct_rgba8(player, scores.data(), scores.size(), rgba8.data(), values) ==
               EIGENPACK_OK,
           "RGBA8 reconstruction");
    int worst = 0;
    for (size_t i = 0; i < values; ++i) {
        const float v = image[i] < 0 ? 0 : image[i] > 1 ? 1 : image[i];
        const int d = static_cast<int>(std::lround(v * 255.0f)) - rgba8[i];
        worst = d < 0 ? (-d > worst ? -d : worst) : (d > worst ? d : worst);
    }
    expect(worst <= 1, "RGBA8 and float outputs agree within one code");
    eigenpack_player_close(player);
    std::printf("noexcept_consumer: %s: %d failures, blend of %d views, float/RGBA8 max diff %d\n", argv[1],
                failures, used.count, worst);
    return failures == 0 ? 0 : 1;
}
