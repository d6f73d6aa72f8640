// The web player's WebAssembly face: a thin C layer over PlayerPack (and GpuLayout), called from
// player/web/js/player.js. Every function catches every C++ exception and leaves its message
// for epw_last_error(), so JavaScript sees a status and a one-line message naming the pack
// ("engine.epk: section QSCR: checksum mismatch"), never a trap.
//
// Buffers (scores, the CPU image, the GPU texel data) live in the module and are returned as
// pointers into its heap; JavaScript views them through a fresh HEAP* view after each call,
// since memory growth may move the heap.
#include "RuntimeReconstruct.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PlayerPack.h"
#if EPW_HAVE_GPU_LAYOUT
#include "eigenpack/player/GpuLayout.h"
#endif

#include <cstdint>
#include <emscripten/emscripten.h>
#include <exception>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace eigenpack;

struct Session {
    explicit Session(PlayerPack p) : pack(std::move(p)) {}
    PlayerPack pack;
    std::vector<float> scores; // the current direction's blended scores
    SurroundingViews around;
    std::vector<uint8_t> image; // CPU fallback output, RGBA8
    std::string info;
#if EPW_HAVE_GPU_LAYOUT
    std::optional<GpuLayout> gpu;
    std::vector<float> coefficients;
    std::string gpuInfo;
#endif
};

std::map<int, std::unique_ptr<Session>> gSessions;
int gNextHandle = 1;
std::string gLastError;

// Runs f, turning any exception into a message and `failed`.
template <class R, class F> R guarded(R failed, F&& f) {
    try {
        gLastError.clear();
        return f();
    } catch (const std::bad_alloc&) {
        gLastError = "out of memory";
    } catch (const std::exception& e) {
        gLastError = e.what();
    } catch (...) {
        gLastError = "unknown error";
    }
    return failed;
}

Session& session(int handle) {
    auto it = gSessions.find(handle);
    if (it == gSessions.end()) throw Error("no open pack with handle " + std::to_string(handle));
    return *it->second;
}

std::string jsonString(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        if (static_cast<unsigned char>(c) < 0x20) continue;
        out += c;
    }
    return out + "\"";
}

std::string describe(const PlayerPack& p) {
    const RuntimePack& r = p.runtime();
    std::ostringstream o;
    o.precision(9);
    o << "{\"source\":" << jsonString(p.sourceName()) << ",\"width\":" << r.imageWidth
      << ",\"height\":" << r.imageHeight << ",\"cellSize\":" << r.cellSize << ",\"channelMode\":\""
      << (r.channelMode == ChannelMode::JointRgba ? "joint-rgba" : "per-channel")
      << "\",\"viewCount\":" << p.viewCount() << ",\"scoresPerView\":" << p.scoresPerView()
      << ",\"maxK\":" << r.maxK << ",\"blocks\":" << r.blocks.size() << ",\"fileBytes\":" << p.fileBytes()
      << ",\"cpuBytes\":" << p.cpuBytes() << ",\"scoresCoded\":" << (p.scoresCoded() ? "true" : "false")
      << ",\"recommendedFormat\":\"" << gpuBasisFormatName(p.recommendedGpuFormat()) << "\""
      << ",\"grid\":";
    if (p.grid() && p.grid()->layout != ViewLayout::AzimuthElevation)
        o << "{\"layout\":\""
          << (p.grid()->layout == ViewLayout::Octahedral ? "octahedral" : "hemi-octahedral")
          << "\",\"side\":" << p.grid()->side << "}";
    else if (p.grid())
        o << "{\"layout\":\"azimuth-elevation\",\"azimuthCount\":" << p.grid()->azimuthCount
          << ",\"elevationCount\":" << p.grid()->elevationsDeg.size() << "}";
    else
        o << "null";
    o << ",\"views\":[";
    for (size_t i = 0; i < p.viewAzEl().size(); ++i)
        o << (i ? "," : "") << "[" << p.viewAzEl()[i][0] << "," << p.viewAzEl()[i][1] << "]";
    o << "]}";
    return o.str();
}

#if EPW_HAVE_GPU_LAYOUT
std::string extentJson(const GpuTextureExtent& e) {
    return "[" + std::to_string(e.width) + "," + std::to_string(e.height) + "," + std::to_string(e.layers) +
           "]";
}

std::string describeGpu(const GpuLayout& g) {
    std::ostringstream o;
    o << "{\"format\":\"" << gpuBasisFormatName(g.format) << "\",\"texelChannels\":" << g.texelChannels
      << ",\"imageWidth\":" << g.imageWidth << ",\"imageHeight\":" << g.imageHeight
      << ",\"cellSize\":" << g.cellSize << ",\"gridColumns\":" << g.gridColumns
      << ",\"gridRows\":" << g.gridRows << ",\"blocksPerCell\":" << g.blocksPerCell
      << ",\"maxRows\":" << g.maxRows << ",\"basis\":" << extentJson(g.basis)
      << ",\"basisWidthLog2\":" << g.basisWidthLog2 << ",\"rowCount\":" << g.rowCount
      << ",\"coefficientChannels\":" << g.coefficientChannels
      << ",\"coefficients\":" << extentJson(g.coefficients) << ",\"blockTable\":" << extentJson(g.blockTable)
      << ",\"cellMap\":" << extentJson(g.cellMap) << ",\"gpuBytes\":" << g.gpuBytes()
      << ",\"bytesPerFrame\":" << g.bytesPerFrame() << "}";
    return o.str();
}
#endif

} // namespace

extern "C" {

EMSCRIPTEN_KEEPALIVE const char* epw_last_error() {
    return gLastError.c_str();
}

// Parses a pack from `size` bytes at `bytes` (the caller's; not kept). Returns a handle > 0, or 0
// with epw_last_error() set. basisFp32: keep the runtime basis in fp32 (exact) instead of fp16.
EMSCRIPTEN_KEEPALIVE int epw_open(const uint8_t* bytes, uint32_t size, const char* name, int basisFp32) {
    return guarded(0, [&] {
        auto s = std::make_unique<Session>(PlayerPack::fromBytes(
            std::span(reinterpret_cast<const std::byte*>(bytes), size), name ? name : "pack",
            basisFp32 ? StorageType::Float32 : StorageType::Float16));
        s->scores.assign(s->pack.scoresPerView(), 0.0f);
        s->info = describe(s->pack);
        const int h = gNextHandle++;
        gSessions[h] = std::move(s);
        return h;
    });
}

EMSCRIPTEN_KEEPALIVE void epw_close(int handle) {
    gSessions.erase(handle);
}

// The pack's sizes and view directions as JSON (valid until epw_close).
EMSCRIPTEN_KEEPALIVE const char* epw_info(int handle) {
    return guarded<const char*>(nullptr, [&] { return session(handle).info.c_str(); });
}

// Blends the scores for a camera direction (degrees; mode 0 nearest, 1 bilinear) into the
// session's score buffer. Returns how many stored views it blends (1..4), or 0 on error.
EMSCRIPTEN_KEEPALIVE int epw_set_direction(int handle, float azimuthDeg, float elevationDeg, int mode) {
    return guarded(0, [&] {
        Session& s = session(handle);
        s.around = s.pack.surrounding(azimuthDeg, elevationDeg,
                                      mode == 0 ? BlendMode::Nearest : BlendMode::Bilinear);
        s.pack.blendScores(s.around, s.scores);
        return s.around.count;
    });
}

// Uses one stored view's scores as they are (no blending).
EMSCRIPTEN_KEEPALIVE int epw_set_view(int handle, int view) {
    return guarded(0, [&] {
        Session& s = session(handle);
        s.pack.decodeScores(view, s.scores);
        s.around = SurroundingViews{};
        s.around.index[0] = view;
        s.around.weight[0] = 1.0f;
        s.around.count = 1;
        return 1;
    });
}

// The blended views of the last epw_set_direction / epw_set_view: index and weight of entry i.
EMSCRIPTEN_KEEPALIVE int epw_blend_view(int handle, int i) {
    return guarded(-1, [&] { return i >= 0 && i < 4 ? session(handle).around.index[size_t(i)] : -1; });
}
EMSCRIPTEN_KEEPALIVE float epw_blend_weight(int handle, int i) {
    return guarded(0.0f, [&] { return i >= 0 && i < 4 ? session(handle).around.weight[size_t(i)] : 0.0f; });
}

// The current scores (scoresPerView floats).
EMSCRIPTEN_KEEPALIVE const float* epw_scores(int handle) {
    return guarded<const float*>(nullptr, [&] { return session(handle).scores.data(); });
}

// CPU fallback: reconstructs the current scores into a width * height * 4 RGBA8 buffer
// (premultiplied, top row first) and returns it, or null on error.
EMSCRIPTEN_KEEPALIVE const uint8_t* epw_reconstruct_rgba8(int handle) {
    return guarded<const uint8_t*>(nullptr, [&] {
        Session& s = session(handle);
        const RuntimePack& r = s.pack.runtime();
        s.image.resize(size_t(r.imageWidth) * size_t(r.imageHeight) * 4);
        web::reconstructRuntimeRgba8(r, s.scores, s.image);
        return s.image.data();
    });
}

// 1 when this module was built with the GPU texture plan (GpuLayout).
EMSCRIPTEN_KEEPALIVE int epw_has_gpu_layout() {
    return EPW_HAVE_GPU_LAYOUT ? 1 : 0;
}

#if EPW_HAVE_GPU_LAYOUT
// Builds the texture plan (format 0 fp16, 1 snorm8, 2 nibble4, 3 nibble4w; maxTextureSide: the context's
// limit, at most 4096 for phones' sake). Returns its description as JSON, or null on error.
EMSCRIPTEN_KEEPALIVE const char* epw_gpu_build(int handle, int format, int maxTextureSide) {
    return guarded<const char*>(nullptr, [&] {
        Session& s = session(handle);
        const GpuBasisFormat f = format == 3   ? GpuBasisFormat::Nibble4Wide
                                 : format == 2 ? GpuBasisFormat::Nibble4
                                 : format == 1 ? GpuBasisFormat::Snorm8
                                               : GpuBasisFormat::Float16;
        s.gpu = buildGpuLayout(s.pack.runtime(), f, maxTextureSide);
        s.coefficients.assign(s.gpu->coefficients.texels() * size_t(s.gpu->coefficientChannels), 0.0f);
        s.gpuInfo = describeGpu(*s.gpu);
        return s.gpuInfo.c_str();
    });
}

// The texel data to upload (null when not built or released): basis (fp16 bits, int8 levels or
// Nibble4 16-bit words,
// basis.texels() * texelChannels), block table (4 words a texel), cell map (1 word a texel).
EMSCRIPTEN_KEEPALIVE const void* epw_gpu_basis(int handle) {
    return guarded<const void*>(nullptr, [&]() -> const void* {
        const Session& s = session(handle);
        if (!s.gpu) return nullptr;
        if (isNibbleFormat(s.gpu->format)) return static_cast<const void*>(s.gpu->basisWords.data());
        return s.gpu->format == GpuBasisFormat::Float16 ? static_cast<const void*>(s.gpu->basisHalf.data())
                                                        : static_cast<const void*>(s.gpu->basisSnorm.data());
    });
}
EMSCRIPTEN_KEEPALIVE const uint32_t* epw_gpu_block_table(int handle) {
    return guarded<const uint32_t*>(
        nullptr, [&] { return session(handle).gpu ? session(handle).gpu->blockTexels.data() : nullptr; });
}
EMSCRIPTEN_KEEPALIVE const uint32_t* epw_gpu_cell_map(int handle) {
    return guarded<const uint32_t*>(
        nullptr, [&] { return session(handle).gpu ? session(handle).gpu->cellBlocks.data() : nullptr; });
}
// Frees the basis texels and the CPU runtime basis once uploaded (the GPU holds them now; the
// CPU path is no longer available for this handle).
EMSCRIPTEN_KEEPALIVE void epw_gpu_release_basis(int handle) {
    guarded(0, [&] {
        Session& s = session(handle);
        if (s.gpu) s.gpu->releaseBasisTexels();
        s.pack.releaseBasis();
        return 0;
    });
}
// CPU bytes the handle keeps now (PlayerPack::cpuBytes + the texture plan's tables).
EMSCRIPTEN_KEEPALIVE double epw_cpu_bytes(int handle) {
    return guarded(0.0, [&] {
        Session& s = session(handle);
        return double(s.pack.cpuBytes() + (s.gpu ? s.gpu->cpuBytes() : 0) +
                      s.scores.capacity() * sizeof(float) + s.coefficients.capacity() * sizeof(float));
    });
}
// The coefficients texture's contents for the current scores (coefficients.texels() times
// coefficientChannels floats).
EMSCRIPTEN_KEEPALIVE const float* epw_gpu_coefficients(int handle) {
    return guarded<const float*>(nullptr, [&]() -> const float* {
        Session& s = session(handle);
        if (!s.gpu) throw Error(s.pack.sourceName() + ": GPU layout not built");
        s.gpu->fillCoefficients(s.scores, s.coefficients);
        return s.coefficients.data();
    });
}
#endif

} // extern "C"
