// The player's C API (eigenpack_player.h) on resealed bytes: open, info, view angles, decoded and
// blended scores, reconstruction. Nothing throws across it; every call returns a status.
#include "PackReseal.h"
#include "eigenpack/player/eigenpack_player.h"

#include <cstdint>
#include <cstdlib>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    // First byte: options (bit 0 basis_float32, bit 1 keep the CRCs as they are); the rest: the pack.
    if (size < 1) return 0;
    const uint8_t flags = data[0];
    std::vector<std::byte> bytes(reinterpret_cast<const std::byte*>(data + 1),
                                 reinterpret_cast<const std::byte*>(data + 1) + (size - 1));
    if (!(flags & 2)) eigenpack::test::resealPack(bytes, eigenpack::test::ResealFileSize::FromBytes);
    eigenpack_open_options options{1, flags & 1};
    eigenpack_player* player = nullptr;
    if (eigenpack_player_open_memory(bytes.data(), bytes.size(), "fuzz.epk", &options, &player) !=
        EIGENPACK_OK) {
        if (player) std::abort(); // on failure *out must be NULL
        (void)eigenpack_player_last_error();
        return 0;
    }
    eigenpack_pack_info info{};
    if (eigenpack_player_get_info(player, &info) != EIGENPACK_OK) std::abort();
    std::vector<float> scores(size_t(info.scores_per_view));
    for (int v = 0; v < info.view_count && v < 3; ++v) {
        float az = 0, el = 0;
        if (eigenpack_player_view_angles(player, v, &az, &el) != EIGENPACK_OK) std::abort();
        (void)eigenpack_player_decode_scores(player, v, scores.data(), scores.size());
    }
    (void)eigenpack_player_view_angles(player, info.view_count, nullptr, nullptr); // out of range
    const size_t pixels = size_t(info.width) * size_t(info.height) * 4;
    std::vector<unsigned char> rgba8(pixels);
    std::vector<float> rgba(pixels);
    const float directions[3][2] = {{10.0f, 5.0f}, {359.9f, -89.0f}, {180.0f, 90.0f}};
    for (const auto& d : directions) {
        for (eigenpack_blend_mode mode : {EIGENPACK_BLEND_NEAREST, EIGENPACK_BLEND_BILINEAR}) {
            eigenpack_blend used{};
            if (eigenpack_player_blend_scores(player, d[0], d[1], mode, scores.data(), scores.size(),
                                              &used) == EIGENPACK_OK) {
                (void)eigenpack_player_reconstruct_rgba8(player, scores.data(), scores.size(), rgba8.data(),
                                                         rgba8.size());
            }
        }
    }
    (void)eigenpack_player_reconstruct_float(player, scores.data(), scores.size(), rgba.data(), rgba.size());
    (void)eigenpack_player_reconstruct_rgba8(player, scores.data(), scores.size(), rgba8.data(),
                                             1); // wrong size
    eigenpack_player_close(player);
    return 0;
}
