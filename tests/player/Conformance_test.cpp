// One conformance suite over every reconstruction backend of the build (ConformanceBackends.cpp:
// CPU SIMD scalar / AVX2 / AVX-512 where the CPU has them, OpenCL where a device is there, the GL
// player's fragment and compute passes on a headless EGL context; the browser's WebGL2 path is
// checked by tests/web against the same reference), on the golden packs and on synthetic ones, for
// every stored view and for blended directions, against the CPU reference (reconstructFromScores
// on the parsed model, float32, the file's values exactly).
//
// Tolerances (per value, premultiplied linear RGBA):
//   fp16 runtime basis: float |d| <= 2e-3, RGBA8 |d| <= 2 (2/255);
//   fp32 runtime basis: float |d| <= 1e-4, RGBA8 |d| <= 1 (the sum's order differs; rounding
//   at .5 may flip one code).
//   GL: fp16 textures whatever the runtime storage, RGBA8 output only: RGBA8 |d| <= 2;
//   GL with Nibble4 / Nibble4Wide textures (gl_fragment_nibble4, _nibble4w): RGBA8 |d| <= 2
//   (ConformanceBackends.cpp).
// The fp16 figures bound the basis and means rounded to 11 significant bits (relative error
// 2^-11 on values of a few tenths, times a few scores of order 1).
#include "ConformanceBackends.h"
#include "GoldenPacks.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/PlayerPack.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <gtest/gtest.h>
#include <ostream>
#include <tuple>

using namespace eigenpack;
using namespace eigenpack::test;

namespace eigenpack {
// Readable parameters in test listings (gtest finds it by argument-dependent lookup).
void PrintTo(StorageType storage, std::ostream* os) {
    *os << (storage == StorageType::Float16 ? "fp16" : "fp32");
}
} // namespace eigenpack

namespace {

struct ConformancePack {
    std::string name;
    std::function<std::vector<std::byte>()> bytes;
};

std::vector<std::byte> syntheticBytes(int width, int height, int cell, int k, ChannelMode mode, int views,
                                      bool ring) {
    PackModel model = syntheticPackModel(width, height, cell, k, mode, views, 7);
    // A full ring of azimuths is a one-row grid (bilinear in azimuth); otherwise the views stay
    // scattered (syntheticPackModel's 3.6 degree steps) and blend by inverse angle.
    if (ring)
        for (int v = 0; v < views; ++v)
            model.viewAzEl[size_t(v)] = {float(v) * 360.0f / float(views), 0.0f};
    return serializePack(model);
}

const std::vector<ConformancePack>& conformancePacks() {
    static const std::vector<ConformancePack> packs = [] {
        std::vector<ConformancePack> p;
        for (const char* v : {"1", "2", "3"})
            p.push_back({std::string("golden_v") + v, [v] {
                             return readBytes(goldenDataDir() / (std::string("golden-v") + v + ".epk"));
                         }});
        p.push_back({"synthetic_joint_ring",
                     [] { return syntheticBytes(64, 48, 16, 4, ChannelMode::JointRgba, 6, true); }});
        p.push_back({"synthetic_perchannel_scattered",
                     [] { return syntheticBytes(50, 30, 12, 3, ChannelMode::PerChannel, 5, false); }});
        // More packs on request (not in CI: e.g. the shared volumes' packs, which the repo does
        // not hold): EIGENPACK_CONFORMANCE_PACKS=a.epk:b.epk.
        if (const char* extra = std::getenv("EIGENPACK_CONFORMANCE_PACKS")) {
            std::string list = extra;
            for (size_t at = 0; at <= list.size();) {
                const size_t end = std::min(list.find(':', at), list.size());
                const std::filesystem::path path = list.substr(at, end - at);
                at = end + 1;
                if (path.empty()) continue;
                std::string name = "extra_" + path.stem().string();
                for (char& c : name)
                    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                p.push_back({name, [path] { return readBytes(path); }});
            }
        }
        return p;
    }();
    return packs;
}

// The blended directions: between stored views, past the elevation range, across azimuth 0.
constexpr std::array<std::array<float, 2>, 3> kDirections = {
    {{37.0f, 11.0f}, {200.0f, -30.0f}, {359.0f, 2.0f}}};

using Param = std::tuple<size_t, size_t, StorageType>; // backend, pack, runtime basis

class Conformance : public ::testing::TestWithParam<Param> {};

TEST_P(Conformance, StoredViewsAndBlendedDirectionsMatchTheReference) {
    const auto [backendIndex, packIndex, storage] = GetParam();
    const ConformanceBackend& backend = conformanceBackends()[backendIndex];
    if (const std::string why = backend.unavailable(); !why.empty())
        GTEST_SKIP() << backend.name << ": " << why;
    const ConformancePack& packCase = conformancePacks()[packIndex];
    const std::vector<std::byte> bytes = packCase.bytes();
    const PackModel model = parsePack(bytes, packCase.name);
    const PlayerPack player = PlayerPack::fromBytes(bytes, packCase.name, storage);

    // Every stored view's scores, then the blended directions' (nearest and bilinear), as one
    // runtime pack whose "views" are these score sets: every backend takes them the same way.
    std::vector<std::string> labels;
    std::vector<float> scores;
    std::vector<float> one(player.scoresPerView());
    for (int v = 0; v < player.viewCount(); ++v) {
        player.decodeScores(v, one);
        scores.insert(scores.end(), one.begin(), one.end());
        labels.push_back("stored view " + std::to_string(v));
    }
    for (const auto& d : kDirections)
        for (BlendMode mode : {BlendMode::Nearest, BlendMode::Bilinear}) {
            const SurroundingViews around = player.surrounding(d[0], d[1], mode);
            player.blendScores(around, one);
            scores.insert(scores.end(), one.begin(), one.end());
            labels.push_back("direction (" + std::to_string(d[0]) + ", " + std::to_string(d[1]) + ") " +
                             (mode == BlendMode::Nearest ? "nearest" : "bilinear") + " of " +
                             std::to_string(around.count) + " views");
        }
    RuntimePack runtime = player.runtime();
    runtime.viewCount = int(labels.size());
    runtime.scores = scores;
    std::unique_ptr<ReconstructionBackend> recon = backend.make(runtime);

    const bool fp16 = storage == StorageType::Float16 || backend.fp16Always;
    const float floatTolerance = fp16 ? 2e-3f : 1e-4f;
    const int rgba8Tolerance = backend.rgba8Tolerance > 0 ? backend.rgba8Tolerance : fp16 ? 2 : 1;
    const size_t values = size_t(runtime.imageWidth) * size_t(runtime.imageHeight) * 4;
    std::vector<float> out(values);
    std::vector<uint8_t> out8(values);
    float worstFloat = 0;
    int worst8 = 0;
    for (size_t s = 0; s < labels.size(); ++s) {
        SCOPED_TRACE(labels[s]);
        ImageRGBA reference;
        reconstructFromScores(
            model, std::span<const float>(scores.data() + s * runtime.scoresPerView, runtime.scoresPerView),
            reference);
        const std::vector<uint8_t> reference8 = toRgba8(reference.rgba);
        recon->reconstruct(int(s), out.data());
        recon->reconstructRgba8(int(s), out8.data());
        float viewFloat = 0;
        int view8 = 0;
        size_t at = 0;
        for (size_t i = 0; i < values; ++i) {
            const float d = std::fabs(out[i] - reference.rgba[i]);
            if (!(d <= viewFloat)) at = i;
            viewFloat = std::max(viewFloat, std::isnan(d) ? INFINITY : d);
            view8 = std::max(view8, std::abs(int(out8[i]) - int(reference8[i])));
        }
        if (backend.floatOutput)
            EXPECT_LE(viewFloat, floatTolerance)
                << "float, worst at value " << at << " (pixel " << at / 4 << ")";
        else
            viewFloat = 0; // RGBA8-only backend: its float output is the RGBA8 image / 255
        EXPECT_LE(view8, rgba8Tolerance) << "RGBA8";
        worstFloat = std::max(worstFloat, viewFloat);
        worst8 = std::max(worst8, view8);
    }
    RecordProperty("worst_float", std::to_string(worstFloat));
    RecordProperty("worst_rgba8", worst8);
    std::printf("%s on %s (%s basis): %zu score sets, worst float %.2e, worst RGBA8 %d\n",
                backend.name.c_str(), packCase.name.c_str(), fp16 ? "fp16" : "fp32", labels.size(),
                double(worstFloat), worst8);
}

std::string caseName(const ::testing::TestParamInfo<Param>& info) {
    const auto [b, p, storage] = info.param;
    return conformanceBackends()[b].name + "_" + conformancePacks()[p].name +
           (storage == StorageType::Float16 ? "_fp16" : "_fp32");
}

std::vector<size_t> indices(size_t n) {
    std::vector<size_t> out(n);
    for (size_t i = 0; i < n; ++i)
        out[i] = i;
    return out;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Conformance,
                         ::testing::Combine(::testing::ValuesIn(indices(conformanceBackends().size())),
                                            ::testing::ValuesIn(indices(conformancePacks().size())),
                                            ::testing::Values(StorageType::Float16, StorageType::Float32)),
                         caseName);

// The suite must not pass by testing nothing: the CPU reference path of this machine always runs.
TEST(ConformanceCoverage, AtLeastOneBackendRunsHere) {
    size_t runnable = 0;
    for (const ConformanceBackend& b : conformanceBackends())
        runnable += b.unavailable().empty();
    EXPECT_GE(runnable, 2u) << "scalar and at least one more backend";
}

} // namespace
