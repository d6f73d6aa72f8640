// Decode cost per frame of pack v2's quantised, rANS-coded scores (ScoreCoding.h): one view's
// scores, as a player decodes them every frame. Scores are Laplacian with an eigen-like spectrum:
// slot j (component j % 20 of its block) has scale 0.5 * 0.8^(j % 20), step 0.02.
//   ./build/bench/ScoreDecode_bench
#include "eigenpack/core/ScoreCoding.h"

#include <benchmark/benchmark.h>
#include <cmath>
#include <random>

using namespace eigenpack;

namespace {

CodedScores makeCoded(uint32_t views, uint32_t slots) {
    std::mt19937 rng(1);
    std::exponential_distribution<float> expo(1.0f);
    std::bernoulli_distribution sign(0.5);
    std::vector<float> s(size_t(views) * slots);
    for (uint32_t v = 0; v < views; ++v)
        for (uint32_t j = 0; j < slots; ++j)
            s[size_t(v) * slots + j] =
                (sign(rng) ? 1.0f : -1.0f) * expo(rng) * 0.5f * std::pow(0.8f, float(j % 20));
    return encodeScores(s, views, slots, 0.02f);
}

void BM_DecodeOneView(benchmark::State& state) {
    const uint32_t slots = uint32_t(state.range(0)), views = 16;
    const CodedScores coded = makeCoded(views, slots);
    const ScoreDecoder decoder(coded);
    std::vector<float> out(slots);
    uint32_t v = 0;
    for (auto _ : state) {
        decoder.decodeView(v, out);
        benchmark::DoNotOptimize(out.data());
        v = (v + 1) % views;
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * slots);
    state.counters["bits/score"] = 8.0 * double(coded.streams.size()) / (double(views) * slots);
}
// 256^2 view, 5 px cells: 2704 blocks; ~10 components each -> ~27k scores per view. 720^2, 10 px
// cells, k = 13 (the players' headline case): 5184 blocks x 13 = 67,392; 720^2, 5 px, ~10 each:
// 207,360 (the player decodes one view on every view change: target <= 1 ms at 720^2).
BENCHMARK(BM_DecodeOneView)->Arg(27000)->Arg(67392)->Arg(100000)->Arg(207360)->Unit(benchmark::kMicrosecond);

void BM_EncodeAllViews(benchmark::State& state) {
    const uint32_t slots = 27000, views = uint32_t(state.range(0));
    std::mt19937 rng(2);
    std::normal_distribution<float> n(0.0f, 0.3f);
    std::vector<float> s(size_t(views) * slots);
    for (float& x : s)
        x = n(rng);
    for (auto _ : state)
        benchmark::DoNotOptimize(encodeScores(s, views, slots, 0.02f).streams.size());
    state.SetItemsProcessed(int64_t(state.iterations()) * views * slots);
}
BENCHMARK(BM_EncodeAllViews)->Arg(100)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
