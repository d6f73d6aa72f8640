// The C API (eigenpack_player.h) over PlayerPack and CpuSimdReconstructor. Every entry point runs
// its body inside guard(), which turns any C++ exception into a status and the thread's last-error
// message: the library is built with exceptions (its reader and decoders report through
// eigenpack::Error), but none may unwind into a caller that may be C or -fno-exceptions C++.
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/StringCat.h"
#include "eigenpack/player/eigenpack_player.h"

#include <cmath>
#include <cstddef>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <string>

struct eigenpack_player {
    eigenpack::PlayerPack pack;
    int formatVersion = 0;
    int threads = 0;
    // Started on the first reconstruction: opening a pack only to query it costs no threads.
    std::unique_ptr<eigenpack::CpuSimdReconstructor> reconstructor;
};

namespace {

thread_local std::string tLastError;

// Thrown by the argument checks below, so they map to EIGENPACK_ERROR_INVALID_ARGUMENT while an
// eigenpack::Error from the library (bad bytes) maps to EIGENPACK_ERROR_BAD_PACK.
struct InvalidArgument {
    std::string message;
};

eigenpack_status failWith(eigenpack_status status, std::string message) {
    // Assigning may itself throw bad_alloc; the status still goes back.
    try {
        tLastError = std::move(message);
    } catch (...) {
        tLastError.clear();
    }
    return status;
}

template <class Body> eigenpack_status guard(const char* function, Body&& body) noexcept {
    try {
        body();
        return EIGENPACK_OK;
    } catch (const InvalidArgument& e) {
        return failWith(EIGENPACK_ERROR_INVALID_ARGUMENT, std::string(function) + ": " + e.message);
    } catch (const eigenpack::Error& e) {
        return failWith(EIGENPACK_ERROR_BAD_PACK, e.what());
    } catch (const std::bad_alloc&) {
        return failWith(EIGENPACK_ERROR_OUT_OF_MEMORY, std::string(function) + ": out of memory");
    } catch (const std::length_error& e) {
        return failWith(EIGENPACK_ERROR_UNSUPPORTED, std::string(function) + ": " + e.what());
    } catch (const std::exception& e) {
        return failWith(EIGENPACK_ERROR_INTERNAL, std::string(function) + ": " + e.what());
    } catch (...) {
        return failWith(EIGENPACK_ERROR_INTERNAL, std::string(function) + ": unknown exception");
    }
}

void require(bool condition, const char* what) {
    if (!condition) throw InvalidArgument{what};
}

void requireCount(size_t given, size_t expected, const char* what) {
    if (given != expected)
        throw InvalidArgument{eigenpack::cat(what, " holds ", given, ", expected ", expected)};
}

size_t imageValues(const eigenpack_player& p) {
    return size_t(p.pack.runtime().imageWidth) * size_t(p.pack.runtime().imageHeight) * 4;
}

eigenpack::CpuSimdReconstructor& reconstructor(eigenpack_player& p) {
    if (!p.reconstructor)
        p.reconstructor = std::make_unique<eigenpack::CpuSimdReconstructor>(p.pack.runtime(), p.threads);
    return *p.reconstructor;
}

// A C caller may pass any int where the API takes an enum: read it as an int (loading a value
// outside the enumerators through the enum type is undefined in C++; UBSan: "load of value 99,
// which is not a valid value for type 'eigenpack_status'").
// Takes the parameter's address: copying it by value would be such a load already.
template <class Enum> int enumValue(const Enum* e) {
    static_assert(sizeof(Enum) == sizeof(int));
    int value = 0;
    std::memcpy(&value, e, sizeof value);
    return value;
}

} // namespace

extern "C" {

unsigned long eigenpack_player_version(void) {
    return EIGENPACK_PLAYER_VERSION;
}

const char* eigenpack_player_version_string(void) {
    return "0.1.0";
}

const char* eigenpack_status_name(eigenpack_status status) {
    switch (enumValue(&status)) {
    case EIGENPACK_OK:
        return "ok";
    case EIGENPACK_ERROR_INVALID_ARGUMENT:
        return "invalid argument";
    case EIGENPACK_ERROR_BAD_PACK:
        return "bad pack";
    case EIGENPACK_ERROR_OUT_OF_MEMORY:
        return "out of memory";
    case EIGENPACK_ERROR_UNSUPPORTED:
        return "unsupported";
    case EIGENPACK_ERROR_INTERNAL:
        return "internal error";
    }
    return "unknown status";
}

const char* eigenpack_player_last_error(void) {
    return tLastError.c_str();
}

eigenpack_status eigenpack_player_open_memory(const void* bytes, size_t size, const char* source_name,
                                              const eigenpack_open_options* options, eigenpack_player** out) {
    if (out) *out = nullptr;
    return guard("eigenpack_player_open_memory", [&] {
        require(out != nullptr, "out is NULL");
        require(bytes != nullptr || size == 0, "bytes is NULL");
        const eigenpack_open_options defaults{};
        const eigenpack_open_options& o = options ? *options : defaults;
        require(o.threads >= 0, "options->threads is negative");
        const auto span = std::span<const std::byte>(static_cast<const std::byte*>(bytes), size);
        const std::string source = source_name ? source_name : "pack";
        auto player = std::make_unique<eigenpack_player>(eigenpack_player{
            eigenpack::PlayerPack::fromBytes(span, source,
                                             o.basis_float32 ? eigenpack::StorageType::Float32
                                                             : eigenpack::StorageType::Float16),
            0, o.threads, nullptr});
        // fromBytes has validated the header.
        player->formatVersion = int(eigenpack::decodePackHeader(span.data()).version);
        *out = player.release();
    });
}

void eigenpack_player_close(eigenpack_player* player) {
    delete player;
}

eigenpack_status eigenpack_player_get_info(const eigenpack_player* player, eigenpack_pack_info* out) {
    return guard("eigenpack_player_get_info", [&] {
        require(player != nullptr, "player is NULL");
        require(out != nullptr, "out is NULL");
        const eigenpack::RuntimePack& r = player->pack.runtime();
        eigenpack_pack_info info{};
        info.format_version = player->formatVersion;
        info.width = r.imageWidth;
        info.height = r.imageHeight;
        info.cell_size = r.cellSize;
        info.view_count = player->pack.viewCount();
        info.scores_per_view = int(r.scoresPerView);
        info.max_k = r.maxK;
        info.scores_coded = player->pack.scoresCoded() ? 1 : 0;
        info.channel_mode = r.channelMode == eigenpack::ChannelMode::PerChannel
                                ? EIGENPACK_CHANNELS_PER_CHANNEL
                                : EIGENPACK_CHANNELS_JOINT_RGBA;
        info.file_bytes = player->pack.fileBytes();
        info.cpu_bytes = player->pack.cpuBytes();
        info.bytes_per_frame = r.bytesPerFrame();
        *out = info;
    });
}

eigenpack_status eigenpack_player_view_angles(const eigenpack_player* player, int view, float* azimuth_deg,
                                              float* elevation_deg) {
    return guard("eigenpack_player_view_angles", [&] {
        require(player != nullptr, "player is NULL");
        require(azimuth_deg != nullptr && elevation_deg != nullptr, "an output pointer is NULL");
        if (view < 0 || view >= player->pack.viewCount())
            throw InvalidArgument{
                eigenpack::cat("view ", view, " out of range (", player->pack.viewCount(), " views)")};
        *azimuth_deg = player->pack.viewAzEl()[size_t(view)][0];
        *elevation_deg = player->pack.viewAzEl()[size_t(view)][1];
    });
}

eigenpack_status eigenpack_player_decode_scores(const eigenpack_player* player, int view, float* scores,
                                                size_t score_count) {
    return guard("eigenpack_player_decode_scores", [&] {
        require(player != nullptr, "player is NULL");
        require(scores != nullptr, "scores is NULL");
        if (view < 0 || view >= player->pack.viewCount())
            throw InvalidArgument{
                eigenpack::cat("view ", view, " out of range (", player->pack.viewCount(), " views)")};
        requireCount(score_count, player->pack.scoresPerView(), "the score buffer");
        player->pack.decodeScores(view, std::span<float>(scores, score_count));
    });
}

eigenpack_status eigenpack_player_blend_scores(eigenpack_player* player, float azimuth_deg,
                                               float elevation_deg, eigenpack_blend_mode mode, float* scores,
                                               size_t score_count, eigenpack_blend* used) {
    return guard("eigenpack_player_blend_scores", [&] {
        require(player != nullptr, "player is NULL");
        require(scores != nullptr, "scores is NULL");
        const int modeValue = enumValue(&mode);
        require(modeValue == EIGENPACK_BLEND_NEAREST || modeValue == EIGENPACK_BLEND_BILINEAR,
                "unknown blend mode");
        require(std::isfinite(azimuth_deg) && std::isfinite(elevation_deg), "the direction is not finite");
        requireCount(score_count, player->pack.scoresPerView(), "the score buffer");
        const eigenpack::SurroundingViews around =
            player->pack.surrounding(azimuth_deg, elevation_deg,
                                     modeValue == EIGENPACK_BLEND_NEAREST ? eigenpack::BlendMode::Nearest
                                                                          : eigenpack::BlendMode::Bilinear);
        player->pack.blendScores(around, std::span<float>(scores, score_count));
        if (used) {
            eigenpack_blend b{};
            b.count = around.count;
            for (int i = 0; i < 4; ++i) {
                b.view[i] = i < around.count ? around.index[size_t(i)] : -1;
                b.weight[i] = i < around.count ? around.weight[size_t(i)] : 0.0f;
            }
            *used = b;
        }
    });
}

eigenpack_status eigenpack_player_reconstruct_rgba8(eigenpack_player* player, const float* scores,
                                                    size_t score_count, unsigned char* out,
                                                    size_t out_bytes) {
    return guard("eigenpack_player_reconstruct_rgba8", [&] {
        require(player != nullptr, "player is NULL");
        require(scores != nullptr && out != nullptr, "scores or out is NULL");
        requireCount(score_count, player->pack.scoresPerView(), "the score buffer");
        requireCount(out_bytes, imageValues(*player), "the output buffer (bytes)");
        reconstructor(*player).reconstructScoresRgba8(scores, out);
    });
}

eigenpack_status eigenpack_player_reconstruct_float(eigenpack_player* player, const float* scores,
                                                    size_t score_count, float* out, size_t out_count) {
    return guard("eigenpack_player_reconstruct_float", [&] {
        require(player != nullptr, "player is NULL");
        require(scores != nullptr && out != nullptr, "scores or out is NULL");
        requireCount(score_count, player->pack.scoresPerView(), "the score buffer");
        requireCount(out_count, imageValues(*player), "the output buffer (floats)");
        reconstructor(*player).reconstructScores(scores, out);
    });
}

} // extern "C"
