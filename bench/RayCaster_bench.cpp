// CPU ray caster on `engine` at 512x512, one perspective orbit view (azimuth 30, elevation 20),
// TF opacity 0 up to raw 80 rising to 0.6 at raw 255 per voxel (VTK's anchor, see
// ../shared/guides/anchors.md), step 0.5 voxel, with and without empty-space skipping.
// rays/s counts every primary ray (512 x 512 per frame); samples/s the trilinear samples taken;
// lookups/frame the empty-space-skipping occupancy lookups.
//   ./build/bench/RayCaster_bench [--benchmark_repetitions=5]
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <benchmark/benchmark.h>
#include <cstdio>
#include <exception>
#include <string>

using namespace eigenpack;

namespace {

TransferFunction vtkAnchorTf(const Volume& v) {
    // Raw -> normalised through the load window (explicitly [0, 255] below).
    auto norm = [&v](double raw) { return float((raw - v.window.low) / (v.window.high - v.window.low)); };
    // Opacity per voxel of this 256-voxel-long volume = VTK's unit distance of 1 voxel.
    return TransferFunction({{0.0f, 0.0f, 0.0f, 0.0f, 0.0f},
                             {norm(80), 0.9f, 0.6f, 0.3f, 0.0f},
                             {norm(255), 1.0f, 1.0f, 1.0f, 0.6f}},
                            1.0f / float(v.dims[0]));
}

void renderView(benchmark::State& state, const Volume& volume, const TransferFunction& tf, bool skipping,
                int threads, int brickSize) {
    RenderSettings s;
    s.stepVoxels = 0.5f;
    s.emptySpaceSkipping = skipping;
    s.threads = threads;
    s.brickSize = brickSize;
    RayCaster rc(volume, tf, s);
    Camera cam = orbitCamera(30, 20, volume.boundingRadius(), Projection::Perspective);
    const int size = 512;
    uint64_t rays = 0, samples = 0, lookups = 0;
    for (auto _ : state) {
        RenderStats st;
        ImageRGBA im = rc.render(cam, size, size, &st);
        benchmark::DoNotOptimize(im.rgba.data());
        rays += uint64_t(size) * size;
        samples += st.samples;
        lookups += st.brickLookups;
    }
    state.counters["lookups/frame"] = benchmark::Counter(double(lookups), benchmark::Counter::kAvgIterations);
    state.counters["rays/s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
    state.counters["samples/s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
    state.counters["samples/frame"] = benchmark::Counter(double(samples), benchmark::Counter::kAvgIterations);
    state.counters["emptyBricks"] = rc.emptyBrickFraction();
}

} // namespace

int main(int argc, char** argv) {
    Volume engine, headsq;
    try {
        VolumeLoadOptions opt;
        opt.window = ValueWindow{0.0, 255.0};
        engine = loadVolume(EIGENPACK_SOURCE_DIR "/../shared/volumes/engine/engine.json", opt);
        headsq = loadVolume(EIGENPACK_SOURCE_DIR "/../shared/volumes/headsq_ct/headsq_ct.json");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "RayCaster_bench: cannot load engine: %s\n", e.what());
        return 1;
    }
    for (int threads : {0, 1}) {
        for (bool skipping : {true, false}) {
            std::string name = std::string("RayCaster/engine512/") + (skipping ? "skip" : "noskip") +
                               (threads == 0 ? "/allCores" : "/1thread");
            benchmark::RegisterBenchmark(name.c_str(),
                                         [&engine, skipping, threads](benchmark::State& st) {
                                             renderView(st, engine, vtkAnchorTf(engine), skipping, threads,
                                                        8);
                                         })
                ->Unit(benchmark::kMillisecond)
                ->UseRealTime();
        }
    }
    // Brick size trade-off (finer bricks skip more zero-opacity samples but need more jumps).
    for (int brick : {4, 16}) {
        std::string name = "RayCaster/engine512/skip/1thread/brick" + std::to_string(brick);
        benchmark::RegisterBenchmark(name.c_str(),
                                     [&engine, brick](benchmark::State& st) {
                                         renderView(st, engine, vtkAnchorTf(engine), true, 1, brick);
                                     })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    // headsq_ct with the skin preset (not VTK's TF: for orientation only, same view and step).
    benchmark::RegisterBenchmark("RayCaster/headsq512/ctSkin/skip/allCores",
                                 [&headsq](benchmark::State& st) {
                                     renderView(st, headsq, TransferFunction::preset(TfPreset::CtSkin), true,
                                                0, 8);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    // The float -> int fix in empty-space skipping (docs/reliability.md): real CT data whose empty
    // blocks reach the box faces, one thread so the ratio is the ray caster's own.
    for (TfPreset preset : {TfPreset::CtSkin, TfPreset::CtBone}) {
        std::string name = std::string("RayCaster/headsq512/") + toString(preset) + "/skip/1thread";
        benchmark::RegisterBenchmark(name.c_str(),
                                     [&headsq, preset](benchmark::State& st) {
                                         renderView(st, headsq, TransferFunction::preset(preset), true, 1, 8);
                                     })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
