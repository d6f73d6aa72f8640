// CPU ray caster on `engine` at 512x512, one perspective orbit view (azimuth 30, elevation 20),
// TF opacity 0 up to raw 80 rising to 0.6 at raw 255 per voxel (VTK's anchor, see
// ../shared/guides/anchors.md), step 0.5 voxel, with and without empty-space skipping.
// rays/s counts every primary ray (512 x 512 per frame); samples/s the trilinear samples taken;
// lookups/frame the empty-space-skipping occupancy lookups.
// RayCaster/engine512/vtkOrbit/*: the 36 views of bench/vtk_compare.py with VTK's own camera
// (ResetCamera framing, see vtkOrbitCameras), one iteration = one orbit; frameMsMedian is the
// median time of one view over all views rendered, as the script takes VTK's.
//   ./build/bench/RayCaster_bench [--benchmark_repetitions=5]
//   [--cameras=FILE]   the vtkOrbit views from FILE instead: one camera per line,
//                      "eye.xyz target.xyz up.xyz fovYDeg" in our world units (vtk_compare.py writes it)
//   [--dump-view=FILE] writes view 0 of the vtkOrbit case as an 8-bit binary PPM (RGB over black)
// The context names the march's span path this build compiled ("march": scalar, avx2 or avx512;
// renderer/src/RayMarchPaths.h): -march=native picks it, -mno-avx512f gives the AVX2 one.
#include "../renderer/src/RayMarchPaths.h"
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <algorithm>
#include <benchmark/benchmark.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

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

// The camera of VTK's orbit in bench/vtk_compare.py, in our world units. VTK places point i of an
// axis at i * spacing, so its bounds are (dims - 1) * spacing; our voxel centre i sits at
// (i + 0.5 - dims / 2) * spacing / M (M = the longest side dims * spacing), the same affine map
// for every axis. ResetCamera looks down -z at the bounds' centre from the distance at which their
// bounding sphere fills the 30 degree view angle (r / sin 15 degrees, no margin). Elevation(20)
// with OrthogonalizeViewUp tilts the view up to (0, cos 20, -sin 20), and each Azimuth(10) turns
// the camera about that tilted up vector: a great circle through 20 degrees elevation at azimuth 0
// (0 degrees at azimuth 90, -20 at 180), not a circle of latitude. View k is azimuth 10 (k + 1).
std::vector<Camera> vtkOrbitCameras(const Volume& v, int views) {
    constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
    double m = 0, d2 = 0;
    for (int k = 0; k < 3; ++k) {
        m = std::max(m, double(v.dims[k]) * double(v.spacing[k]));
        const double e = double(v.dims[k] - 1) * double(v.spacing[k]);
        d2 += e * e;
    }
    const double radius = 0.5 * std::sqrt(d2) / m;
    const double distance = radius / std::sin(15.0 * kDegToRad);
    const double el = 20.0 * kDegToRad;
    std::vector<Camera> cams;
    for (int k = 0; k < views; ++k) {
        const double az = 10.0 * double(k + 1) * kDegToRad;
        // cos(az) * (0, sin el, cos el) + sin(az) * (up x that) with up x that = (1, 0, 0).
        Camera c;
        c.eye = {float(distance * std::sin(az)), float(distance * std::cos(az) * std::sin(el)),
                 float(distance * std::cos(az) * std::cos(el))};
        c.target = {0, 0, 0};
        c.up = {0.0f, float(std::cos(el)), float(-std::sin(el))};
        c.projection = Projection::Perspective;
        c.fovYDeg = 30.0f;
        cams.push_back(c);
    }
    return cams;
}

std::vector<Camera> readCameras(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open the camera file");
    std::vector<Camera> cams;
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        Camera c;
        c.projection = Projection::Perspective;
        if (!(ls >> c.eye.x >> c.eye.y >> c.eye.z >> c.target.x >> c.target.y >> c.target.z >> c.up.x >>
              c.up.y >> c.up.z >> c.fovYDeg))
            throw std::runtime_error(path + ": line " + std::to_string(lineNo) +
                                     ": expected 10 numbers (eye, target, up, fovYDeg)");
        cams.push_back(c);
    }
    if (cams.empty()) throw std::runtime_error(path + ": no cameras");
    return cams;
}

void writePpm(const std::string& path, const ImageRGBA& im) {
    std::vector<unsigned char> bytes;
    std::string header = "P6\n" + std::to_string(im.width) + " " + std::to_string(im.height) + "\n255\n";
    bytes.assign(header.begin(), header.end());
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x)
            for (int c = 0; c < 3; ++c)
                bytes.push_back((unsigned char)(std::clamp(im.pixel(x, y)[c], 0.0f, 1.0f) * 255.0f + 0.5f));
    std::string tmp = path + ".tmp";
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    out.close();
    if (!out || std::rename(tmp.c_str(), path.c_str()) != 0)
        throw std::runtime_error(path + ": cannot write the view");
}

// Pixels whose 8-bit RGB (over black) is not zero: the volume's coverage, counted as for VTK's image.
uint64_t coveredPixels(const ImageRGBA& im) {
    uint64_t n = 0;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
            const float* p = im.pixel(x, y);
            if (p[0] * 255.0f + 0.5f >= 1.0f || p[1] * 255.0f + 0.5f >= 1.0f || p[2] * 255.0f + 0.5f >= 1.0f)
                ++n;
        }
    return n;
}

void renderOrbit(benchmark::State& state, const Volume& volume, const TransferFunction& tf,
                 const std::vector<Camera>& cams, bool skipping, int threads, const std::string& dumpPath) {
    RenderSettings s;
    s.stepVoxels = 0.5f;
    s.emptySpaceSkipping = skipping;
    s.threads = threads;
    RayCaster rc(volume, tf, s);
    const int size = 512;
    std::vector<double> frameMs;
    uint64_t samples = 0, hits = 0, covered = 0, frames = 0;
    for (auto _ : state) {
        for (const Camera& cam : cams) {
            RenderStats st;
            auto t0 = std::chrono::steady_clock::now();
            ImageRGBA im = rc.render(cam, size, size, &st);
            frameMs.push_back(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            benchmark::DoNotOptimize(im.rgba.data());
            samples += st.samples;
            hits += st.rays;
            ++frames;
            state.PauseTiming();
            covered += coveredPixels(im);
            if (frames == 1 && !dumpPath.empty()) writePpm(dumpPath, im);
            state.ResumeTiming();
        }
    }
    std::nth_element(frameMs.begin(), frameMs.begin() + ptrdiff_t(frameMs.size() / 2), frameMs.end());
    double median = frameMs[frameMs.size() / 2];
    if (frameMs.size() % 2 == 0)
        median = 0.5 * (median +
                        *std::max_element(frameMs.begin(), frameMs.begin() + ptrdiff_t(frameMs.size() / 2)));
    const double f = double(std::max<uint64_t>(frames, 1));
    state.counters["frameMsMedian"] = median;
    state.counters["views"] = double(cams.size());
    state.counters["samples/frame"] = double(samples) / f;
    state.counters["boxRays/frame"] = double(hits) / f;
    state.counters["coveredPixels/frame"] = double(covered) / f;
}

} // namespace

int main(int argc, char** argv) {
    // Our own flags first: Google Benchmark rejects what it does not know.
    std::string camerasPath, dumpPath;
    int kept = 1;
    for (int i = 1; i < argc; ++i) {
        if (std::strncmp(argv[i], "--cameras=", 10) == 0)
            camerasPath = argv[i] + 10;
        else if (std::strncmp(argv[i], "--dump-view=", 12) == 0)
            dumpPath = argv[i] + 12;
        else
            argv[kept++] = argv[i];
    }
    argc = kept;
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
    std::vector<Camera> orbit;
    try {
        orbit = camerasPath.empty() ? vtkOrbitCameras(engine, 36) : readCameras(camerasPath);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "RayCaster_bench: %s\n", e.what());
        return 1;
    }
    for (int threads : {0, 1}) {
        std::string name =
            std::string("RayCaster/engine512/vtkOrbit/skip") + (threads == 0 ? "/allCores" : "/1thread");
        benchmark::RegisterBenchmark(name.c_str(),
                                     [&engine, &orbit, threads, dumpPath](benchmark::State& st) {
                                         renderOrbit(st, engine, vtkAnchorTf(engine), orbit, true, threads,
                                                     dumpPath);
                                     })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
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
    benchmark::AddCustomContext("march", detail::marchPathName(detail::marchPathUsed()));
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
