// Load-time decoding of a pack's basis (docs/spatial-coding.md): parsePack of a 720x720 pack in
// 10-pixel cells (5184 joint-RGBA cells) with its rows coded as basisStorage 5 (coded pixel
// levels), as basisStorage 6 (transform-coded, Hadamard) and as basisStorage 8 (transform-coded,
// channel differences), all measured in one run; the difference is the transform's decoding. The issue's
// target: <= 1 s for a 720^2 pack here.
//   BM_LoadTiled720: EIGENPACK_BENCH_PACK=baked.epk (a real bake, e.g. a rate-distortion pack of
//     the engine): its interior cells tiled over 720 x 720 (same k, rows, means and scores per
//     cell; its first 16 views, so that the basis dominates the load), the basis quantised both
//     ways at the pack's score step: real coefficient statistics.
//   BM_LoadSynthetic720: k = 24 random orthonormal rows per cell, step 0.01: every coefficient
//     non-zero, the decoder's worst case.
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

// The source pack's interior (full-size, joint) cells tiled over side x side pixels (side a
// multiple of the cell size: no clipped cells).
PackModel tiled(const PackModel& src, int side) {
    PackModel m;
    m.imageWidth = m.imageHeight = side;
    m.cellSize = src.cellSize;
    m.channelMode = src.channelMode;
    m.storage = src.storage;
    // 16 views: the scores' decoding (V x S values) stays a small part of the load, which is
    // then the basis' (and the means') decoding.
    m.viewAzEl.assign(src.viewAzEl.begin(), src.viewAzEl.begin() + std::min<ptrdiff_t>(16, src.viewCount()));
    m.scoreStep = src.scoreStep;
    m.meanStep = src.meanStep;
    std::vector<size_t> interior;
    for (size_t b = 0; b < src.blocks.size(); ++b)
        if (src.blocks[b].width == src.cellSize && src.blocks[b].height == src.cellSize &&
            src.blocks[b].channelCount == 4)
            interior.push_back(b);
    const int columns = m.gridColumns(), cells = columns * m.gridRows();
    std::vector<size_t> from;
    uint32_t scoreCursor = 0;
    for (int cell = 0; cell < cells; ++cell) {
        const size_t sb = interior[size_t(cell) % interior.size()];
        BlockModel b = src.blocks[sb];
        b.cell = cell;
        b.x = (cell % columns) * m.cellSize;
        b.y = (cell / columns) * m.cellSize;
        m.scoreOffset.push_back(scoreCursor);
        scoreCursor += uint32_t(b.k);
        from.push_back(sb);
        m.blocks.push_back(std::move(b));
    }
    m.scoresPerView = scoreCursor;
    m.scores.resize(size_t(m.viewCount()) * scoreCursor);
    for (int v = 0; v < m.viewCount(); ++v)
        for (size_t b = 0; b < m.blocks.size(); ++b)
            for (int j = 0; j < m.blocks[b].k; ++j)
                m.scores[size_t(v) * scoreCursor + m.scoreOffset[b] + size_t(j)] =
                    src.scores[size_t(v) * src.scoresPerView + src.scoreOffset[from[b]] + size_t(j)];
    return m;
}

// coding 0: basisStorage 5 (pixel levels), 1: 6 (transform, Hadamard), 2: 8 (transform, channel
// differences).
std::vector<std::byte> coded(PackModel m, int coding, float step) {
    if (coding > 0)
        transformQuantizeBasis(m, step, coding == 2);
    else
        quantizeBasis(m, step);
    return serializePack(m);
}

void timeLoad(benchmark::State& state, const std::vector<std::byte>& bytes, int coding) {
    for (auto _ : state) {
        PackModel m = parsePack(bytes, "bench.epk");
        benchmark::DoNotOptimize(m.blocks.data());
    }
    state.SetLabel(coding == 2   ? "basisStorage 8 (transform, channel differences)"
                   : coding == 1 ? "basisStorage 6 (transform, Hadamard)"
                                 : "basisStorage 5 (pixel levels)");
    state.counters["pack MB"] = double(bytes.size()) / 1e6;
}

void BM_LoadTiled720(benchmark::State& state) {
    const char* path = std::getenv("EIGENPACK_BENCH_PACK");
    if (!path) {
        state.SkipWithError("set EIGENPACK_BENCH_PACK=baked.epk");
        return;
    }
    const int coding = int(state.range(0));
    static std::vector<std::byte> bytes[3];
    if (bytes[coding].empty()) {
        const PackModel src = parsePack(readPackBytes(path), path);
        bytes[coding] = coded(tiled(src, 72 * src.cellSize), coding, src.scoreStep);
    }
    timeLoad(state, bytes[coding], coding);
}
BENCHMARK(BM_LoadTiled720)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_LoadSynthetic720(benchmark::State& state) {
    const int coding = int(state.range(0));
    static std::vector<std::byte> bytes[3];
    if (bytes[coding].empty()) {
        PackModel m = syntheticPackModel(720, 720, 10, 24, ChannelMode::JointRgba, 64);
        quantizeScores(m, 0.01f);
        bytes[coding] = coded(std::move(m), coding, 0.01f);
    }
    timeLoad(state, bytes[coding], coding);
}
BENCHMARK(BM_LoadSynthetic720)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);

} // namespace

BENCHMARK_MAIN();
