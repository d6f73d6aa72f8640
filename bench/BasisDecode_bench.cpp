// Load-time decoding of a pack's basis (docs/spatial-coding.md): parsePack of a 720x720 pack in
// 10-pixel cells (5184 joint-RGBA cells, k = 24 components each, random orthonormal rows: every
// coefficient non-zero, the decoder's worst case), its rows coded as basisStorage 5 (coded pixel
// levels) and as basisStorage 6 (transform-coded), so both are measured in one run. The issue's
// target: transform-coded rows load in <= 1 s for a 720^2 pack on this machine.
// EIGENPACK_BENCH_PACK=file.epk also times parsePack of that file.
//   ./build/bench/BasisDecode_bench
#include "eigenpack/core/BasisTransform.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Quantize.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/PackReader.h"

#include <benchmark/benchmark.h>
#include <cstdlib>

using namespace eigenpack;

namespace {

const std::vector<std::byte>& packBytes(bool transform) {
    static std::vector<std::byte> bytes[2];
    std::vector<std::byte>& b = bytes[transform ? 1 : 0];
    if (b.empty()) {
        PackModel m = syntheticPackModel(720, 720, 10, 24, ChannelMode::JointRgba, 64);
        const float step = 0.01f;
        quantizeScores(m, step);
        if (transform)
            transformQuantizeBasis(m, step);
        else
            quantizeBasis(m, step);
        b = serializePack(m);
    }
    return b;
}

void BM_LoadPack720(benchmark::State& state) {
    const bool transform = state.range(0) != 0;
    const std::vector<std::byte>& bytes = packBytes(transform);
    for (auto _ : state) {
        PackModel m = parsePack(bytes, "bench.epk");
        benchmark::DoNotOptimize(m.blocks.data());
    }
    state.SetLabel(transform ? "basisStorage 6 (transform)" : "basisStorage 5 (pixel levels)");
    state.counters["pack MB"] = double(bytes.size()) / 1e6;
}
BENCHMARK(BM_LoadPack720)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_LoadPackFile(benchmark::State& state) {
    const char* path = std::getenv("EIGENPACK_BENCH_PACK");
    if (!path) {
        state.SkipWithError("set EIGENPACK_BENCH_PACK=file.epk");
        return;
    }
    const std::vector<std::byte> bytes = readPackBytes(path);
    for (auto _ : state) {
        PackModel m = parsePack(bytes, path);
        benchmark::DoNotOptimize(m.blocks.data());
    }
    state.counters["pack MB"] = double(bytes.size()) / 1e6;
}
BENCHMARK(BM_LoadPackFile)->Unit(benchmark::kMillisecond)->Iterations(5);

} // namespace

BENCHMARK_MAIN();
