// Decode cost per frame of pack v2's quantised, rANS-coded scores (ScoreCoding.h): one view's
// scores, as a player decodes them every frame. Scores are Laplacian with an eigen-like spectrum:
// slot j (component j % 20 of its block) has scale 0.5 * 0.8^(j % 20), step 0.02.
// BM_DecodeOneView is the player's ScoreDecoder; BM_DecodeOneViewReference decodes the same
// streams with the generic RansReader / ContextTracker of RansCore.h (per-class vectors, the loop
// the decoder had until 2026-12-18), so the ratio of the two is measured in one run.
//   ./build/bench/ScoreDecode_bench
#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/player/RansCore.h"

#include <benchmark/benchmark.h>
#include <cmath>
#include <cstdlib>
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
// The generic decode: what ScoreDecoder::decodeView computes, through RansCore.h's reader.
class ReferenceDecoder {
  public:
    explicit ReferenceDecoder(const CodedScores& c)
        : mC(c), mLookup(c.classFreq.size()), mEntries(c.classFreq.size()) {
        for (size_t k = 0; k < c.classFreq.size(); ++k)
            if (!c.classFreq[k].empty()) rans::buildDecodeTables(c.classFreq[k], mLookup[k], mEntries[k]);
    }
    void decodeView(uint32_t view, std::vector<float>& out) const {
        rans::RansReader in(mC.streams.data() + mC.viewOffset[view],
                            mC.streams.data() + mC.viewOffset[view + 1]);
        rans::ContextTracker ctx;
        for (uint32_t j = 0; j < mC.scoresPerView; ++j) {
            const size_t k = rans::modelOf(mC, j, ctx);
            int64_t q = 0;
            if (!in.value(mLookup[k], mEntries[k], q)) std::abort();
            ctx.push(q);
            out[j] = float(double(q) * mC.step);
        }
        if (!in.finished()) std::abort();
    }

  private:
    struct Entry {
        uint16_t start = 0, freq = 0;
    };
    const CodedScores& mC;
    std::vector<std::vector<uint8_t>> mLookup;
    std::vector<std::vector<Entry>> mEntries;
};

void BM_DecodeOneViewReference(benchmark::State& state) {
    const uint32_t slots = uint32_t(state.range(0)), views = 16;
    const CodedScores coded = makeCoded(views, slots);
    const ReferenceDecoder reference(coded);
    const ScoreDecoder decoder(coded);
    std::vector<float> out(slots), check(slots);
    for (uint32_t v = 0; v < views; ++v) { // both decoders give the same scores
        reference.decodeView(v, out);
        decoder.decodeView(v, check);
        if (out != check) std::abort();
    }
    uint32_t v = 0;
    for (auto _ : state) {
        reference.decodeView(v, out);
        benchmark::DoNotOptimize(out.data());
        v = (v + 1) % views;
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * slots);
}

// 256^2 view, 5 px cells: 2704 blocks; ~10 components each -> ~27k scores per view. 720^2, 10 px
// cells, k = 13 (the players' headline case): 5184 blocks x 13 = 67,392; 720^2, 5 px, ~10 each:
// 207,360 (the player decodes one view on every view change: target <= 1 ms at 720^2).
BENCHMARK(BM_DecodeOneView)->Arg(27000)->Arg(67392)->Arg(100000)->Arg(207360)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DecodeOneViewReference)->Arg(67392)->Unit(benchmark::kMicrosecond);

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
