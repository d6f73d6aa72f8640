// The budgeted bake's planning beside its PCA, on one synthetic view set: 900 views (100 az x 9
// el) of 128 x 128 smooth moving blobs, 5 px cells, RGB (alpha dropped), k_max 48 -- the issue's
// case at a quarter of the pixels (docs/bake-speed.md has the 256^2 runs of `eigenpack bake`).
//   ./build/bench/RateDistortion_bench
// BakePca: the PCA stage (bakePack with k = 48). PlanCostStep: one score step costed (all
// cores). PlanCostBatch: four score steps costed in one batch, as the budget's coarse search
// costs them. PlanBudget: a fresh planner's whole budget at 1/8 of the full pack's bytes -- the
// steps the search costs, the search and the coding (what `eigenpack bake --bytes` runs after
// the PCA). Rebudget: a planner that has planned once, asked for another byte budget (the
// studio's budget slider, before this branch: the coded pack). RebudgetPlan: what the studio now
// answers a re-budget with (the plan and its uncoded pack; the coding follows in the
// background). Serialize: the chosen pack's file. Compare the times in one run.
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/core/StreamingBake.h"

#include <algorithm>
#include <benchmark/benchmark.h>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

using namespace eigenpack;

namespace {

ImageSet blobSet(int size) {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    struct Blob {
        float cx, cy, r, phase, colour[3];
    };
    std::vector<Blob> blobs(12);
    for (Blob& b : blobs)
        b = {u(rng), u(rng), 0.05f + 0.15f * u(rng), 6.28f * u(rng), {u(rng), u(rng), u(rng)}};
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
                        c[i] += w * b.colour[i] * (0.6f + 0.4f * std::sin(3 * az + float(i) + b.phase));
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

BakeSettings settings() {
    BakeSettings s;
    s.cellSize = 5;
    s.dropAlpha = true;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = 48;
    s.budget.maxK = 48;
    return s;
}

const ImageSet& views() {
    static const ImageSet set = blobSet(128);
    return set;
}

const PackModel& full() {
    static const PackModel model = bakePack(views(), settings());
    return model;
}

RdOptions bytesTarget(double fraction) {
    static const double fullBytes = double(serializePack(full()).size());
    RdOptions o;
    o.target = RdTargetKind::Bytes;
    o.bytes = fraction * fullBytes;
    return o;
}

void BakePca(benchmark::State& state) {
    full(); // the views and the full bake outside the timing
    for (auto _ : state) {
        PackModel m = bakePack(views(), settings());
        benchmark::DoNotOptimize(m.scores.data());
    }
    state.counters["scores"] = double(full().scores.size());
}

// The same PCA through the streaming bake over bands copied out of the in-memory views (what
// `eigenpack bake IMAGEDIR` runs, without giving the rows back).
void BakePcaStreamed(benchmark::State& state) {
    const ImageSet& set = views();
    const int w = set.width();
    BandSource source = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& band) {
        for (size_t v = 0; v < set.images.size(); ++v) {
            band[v] = ImageRGBA(w, rowCount);
            std::copy_n(set.images[v].rgba.begin() + ptrdiff_t(size_t(firstRow) * size_t(w) * 4),
                        size_t(rowCount) * size_t(w) * 4, band[v].rgba.begin());
        }
    };
    for (auto _ : state) {
        PackModel m = bakePackStreamed(set.viewSet, w, set.height(), source, settings());
        benchmark::DoNotOptimize(m.scores.data());
    }
}

void PlanCostStep(benchmark::State& state) {
    full();
    for (auto _ : state) {
        const RdPlanner planner(full(), {0.02f});
        benchmark::DoNotOptimize(&planner.problem(0));
    }
}

// The costing pass as a budget runs it: a batch of four score steps (every 8th of the default
// ladder's first 32, the coarse search's first batch) costed in one pass, with their eight
// candidates' problems and hulls. costs_s: RdTimings::costSeconds of the last iteration.
void PlanCostBatch(benchmark::State& state) {
    full();
    const std::vector<float> ladder = rdStepCandidates();
    const std::vector<float> steps = {ladder[0], ladder[8], ladder[16], ladder[24]};
    const RdOptions o = bytesTarget(1.0 / 8); // its full pack's size outside the timing
    RdTimings t;
    for (auto _ : state) {
        const RdPlanner planner(full(), steps);
        const RdPlan p = planner.plan(o);
        t = p.timings;
        benchmark::DoNotOptimize(p.k.data());
    }
    state.counters["costs_s"] = t.costSeconds;
    state.counters["steps"] = t.stepsCosted;
}

void PlanBudget(benchmark::State& state) {
    const RdOptions o = bytesTarget(1.0 / 8);
    RdTimings t;
    for (auto _ : state) {
        const RdPlanner planner(full());
        const RdResult r = planner.pack(o);
        t = r.timings;
        benchmark::DoNotOptimize(r.bytes);
    }
    state.counters["costs_s"] = t.costSeconds;
    state.counters["steps"] = t.stepsCosted;
    state.counters["coding_s"] = t.codingSeconds;
    state.counters["attempts"] = t.codingAttempts;
}

void Rebudget(benchmark::State& state) {
    const RdPlanner planner(full());
    planner.pack(bytesTarget(1.0 / 8));
    int i = 0;
    for (auto _ : state) {
        // Alternate between two new budgets, as a slider does.
        const RdResult r = planner.pack(bytesTarget(++i % 2 ? 1.0 / 7 : 1.0 / 9));
        benchmark::DoNotOptimize(r.bytes);
    }
    state.counters["steps_costed"] = planner.stepsCosted();
}

// The studio's re-budget answer (Analysis.cpp): the plan over the cached hulls and its pack
// (truncated, quantised; not coded), beside the coded pack it estimates. estimate_error: the
// plan's bytes against the coded bytes of the same allocation, relative.
void RebudgetPlan(benchmark::State& state) {
    const RdPlanner planner(full());
    planner.pack(bytesTarget(1.0 / 8));
    int i = 0;
    double plan = 0, model = 0, worst = 0;
    for (auto _ : state) {
        const RdOptions o = bytesTarget(++i % 2 ? 1.0 / 7 : 1.0 / 9);
        const auto t0 = std::chrono::steady_clock::now();
        const RdPlan p = planner.plan(o);
        const auto t1 = std::chrono::steady_clock::now();
        PackModel m = planner.planModel(p);
        const auto t2 = std::chrono::steady_clock::now();
        plan += std::chrono::duration<double>(t1 - t0).count();
        model += std::chrono::duration<double>(t2 - t1).count();
        state.PauseTiming();
        const double coded = double(serializePack(m).size());
        worst = std::max(worst, std::abs(p.predicted.bytes - coded) / coded);
        state.ResumeTiming();
        benchmark::DoNotOptimize(m.scores.data());
    }
    state.counters["plan_s"] = plan / double(state.iterations());
    state.counters["model_s"] = model / double(state.iterations());
    state.counters["estimate_error"] = worst;
}

void Serialize(benchmark::State& state) {
    const RdResult r = RdPlanner(full()).pack(bytesTarget(1.0 / 8));
    for (auto _ : state) {
        std::vector<std::byte> bytes = serializePack(r.pack);
        benchmark::DoNotOptimize(bytes.data());
    }
}

} // namespace

BENCHMARK(BakePca)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BakePcaStreamed)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(PlanCostStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(PlanCostBatch)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(PlanBudget)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(Rebudget)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(4);
BENCHMARK(RebudgetPlan)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(4);
BENCHMARK(Serialize)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK_MAIN();
