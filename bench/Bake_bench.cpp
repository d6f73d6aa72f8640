// Bake throughput on the thesis-sized view set: 900 views (100 az x 9 el) of 64 x 64
// smooth synthetic images, 10 px cells (49 blocks of up to 900 x 400 values).
//   ./build/bench/Bake_bench --benchmark_filter=Bake
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/CellPca.h"
#include "eigenpack/core/PackInfo.h"

#include <benchmark/benchmark.h>
#include <cmath>
#include <random>

using namespace eigenpack;

namespace {

// Gaussian blobs whose centres and colours move smoothly with the view direction.
ImageSet smoothSet(int size) {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    struct Blob {
        float cx, cy, r, phase, colour[3];
    };
    std::vector<Blob> blobs(6);
    for (Blob& b : blobs)
        b = {u(rng), u(rng), 0.1f + 0.2f * u(rng), 6.28f * u(rng), {u(rng), u(rng), u(rng)}};
    for (const View& v : set.viewSet.views()) {
        const float az = v.azimuthDeg * 0.0174533f, el = v.elevationDeg * 0.0174533f;
        ImageRGBA img(size, size);
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                float px = float(x) / float(size), py = float(y) / float(size), a = 0, c[3] = {0, 0, 0};
                for (const Blob& b : blobs) {
                    float bx = b.cx + 0.15f * std::sin(az + b.phase),
                          by = b.cy + 0.15f * std::sin(el + b.phase);
                    float w = std::exp(-((px - bx) * (px - bx) + (py - by) * (py - by)) / (b.r * b.r));
                    a += w;
                    for (int i = 0; i < 3; ++i)
                        c[i] += w * b.colour[i];
                }
                float alpha = std::min(1.0f, a), scale = a > 0 ? alpha / a : 0;
                float* p = img.pixel(x, y);
                for (int i = 0; i < 3; ++i)
                    p[i] = c[i] * scale;
                p[3] = alpha;
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

void bakeWith(benchmark::State& state, BudgetMode mode) {
    const ImageSet set = smoothSet(64);
    BakeSettings s;
    s.cellSize = 10;
    s.threads = int(state.range(0));
    s.budget.mode = mode;
    double meanK = 0;
    for (auto _ : state) {
        PackModel pack = bakePack(set, s);
        meanK = eigenpack::meanK(pack);
        benchmark::DoNotOptimize(pack.scores.data());
    }
    state.counters["meanK"] = meanK;
}

void BakeExplainedVariance(benchmark::State& state) {
    bakeWith(state, BudgetMode::ExplainedVariance);
}
void BakeFixedK8(benchmark::State& state) {
    bakeWith(state, BudgetMode::FixedK);
}

// One full 10 x 10 RGBA cell over 900 views: Gram (400 x 400, double) + full eigensolver.
void BlockPca900x400(benchmark::State& state) {
    std::mt19937 rng(3);
    std::normal_distribution<float> n(0.0f, 1.0f);
    std::vector<float> data(900 * 400);
    for (float& f : data)
        f = n(rng);
    for (auto _ : state) {
        BlockPca p = computeBlockPca(data.data(), 900, 400, int(state.range(0)));
        benchmark::DoNotOptimize(p.scores.data());
    }
}

} // namespace

BENCHMARK(BakeExplainedVariance)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BakeFixedK8)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BlockPca900x400)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
