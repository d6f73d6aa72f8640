// The GPU ray caster's benchmark and the bake with the views rendered on the device (plain
// executable: the GPU machine builds core + renderer + pipeline only). One JSON object per line.
//   raycast_cuda_bench render [--phantom N | --volume FILE] [--views V] [--width W] [--height H]
//                             [--tf PRESET] [--shading 0|1] [--cpu-views C]
//       V views (an orbit of 100 azimuths x rows of elevations, as the projects' view sets) at
//       W x H rendered on the device in batches, images left on the device (kernel time) and
//       copied back (the bake's path); C of them on the CPU caster (all cores) for the ratio.
//   raycast_cuda_bench bake PROJECT [--volume FILE] [--device gpu|cuda|cpu] [--bytes N] [-o PACK]
//       The project's bake, then the budget and the pack written. gpu: the whole bake on the
//       device (bakeProjectOnGpu: the CUDA caster renders each band into the GPU bake, which
//       gathers, classifies and solves the blocks there; only per-block results reach the host).
//       cuda / cpu: the streaming bake of `eigenpack bake PROJECT --render-stream` (bands of rows
//       of all views copied to the host into the CPU PCA, render and PCA overlapped), the bands
//       rendered by the CUDA caster or the CPU caster. --volume replaces the project's volume path
//       (the GPU machine has no ../shared). Prints the stage times and the float pack's error
//       against the rendered views (sum of the discarded energies: exact for a PCA pack).
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/StreamingBake.h"
#ifdef EIGENPACK_HAVE_GPU_BAKE // the CMake target's; not in scripts/raycast-emulated.sh's build
#include "eigenpack/cuda/BakeProjectCuda.h"
#endif
#include "eigenpack/cuda/CudaRayCaster.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/Phantom.h"
#include "eigenpack/renderer/RayCaster.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

using namespace eigenpack;

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --name value pairs after the positional arguments.
std::map<std::string, std::string> options(int argc, char** argv, int first) {
    std::map<std::string, std::string> o;
    for (int i = first; i < argc; ++i) {
        if (std::strncmp(argv[i], "-", 1) != 0 || i + 1 >= argc)
            throw Error(std::string("raycast_cuda_bench: unexpected argument ") + argv[i]);
        o[argv[i]] = argv[i + 1];
        ++i;
    }
    return o;
}

std::string get(const std::map<std::string, std::string>& o, const std::string& key,
                const std::string& fallback) {
    auto it = o.find(key);
    return it == o.end() ? fallback : it->second;
}

int renderBench(const std::map<std::string, std::string>& o) {
    const int views = std::stoi(get(o, "--views", "900")), width = std::stoi(get(o, "--width", "720")),
              height = std::stoi(get(o, "--height", "720")), cpuViews = std::stoi(get(o, "--cpu-views", "8"));
    const std::string volumeFile = get(o, "--volume", "");
    const int phantom = std::stoi(get(o, "--phantom", "256"));
    const auto tLoad = std::chrono::steady_clock::now();
    const Volume volume = volumeFile.empty() ? sheppLoganPhantom(phantom, 1) : loadVolume(volumeFile);
    const double loadSeconds = secondsSince(tLoad);
    const auto preset = tfPresetFromName(get(o, "--tf", "ct-bone"));
    if (!preset) throw Error("raycast_cuda_bench: unknown --tf");
    RenderSettings settings;
    settings.shading = get(o, "--shading", "1") == "1";
    const RayCaster cpu(volume, TransferFunction::preset(*preset), settings);
    // The projects' view sets: 100 azimuths per elevation row, rows from -80 to 80 degrees.
    std::vector<Camera> cams;
    const int rows = std::max(1, (views + 99) / 100);
    for (int i = 0; i < views; ++i) {
        const int row = i / 100, az = i % 100;
        const float el = rows == 1 ? 0.0f : -80.0f + 160.0f * float(row) / float(rows - 1);
        cams.push_back(
            orbitCamera(3.6f * float(az), el, volume.boundingRadius() / 1.4f, Projection::Perspective));
    }
    const auto tSetup = std::chrono::steady_clock::now();
    CudaRayCaster gpu(cpu);
    const double setupSeconds = secondsSince(tSetup);
    const std::vector<Camera> warmUp(cams.begin(),
                                     cams.begin() + ptrdiff_t(std::min<size_t>(cams.size(), 4)));
    gpu.renderRowsOnDevice(warmUp, width, height, 0, height); // warm-up: module load, first allocation
    CudaRenderStats device;
    const auto tDevice = std::chrono::steady_clock::now();
    gpu.renderRowsOnDevice(cams, width, height, 0, height, &device);
    const double deviceWall = secondsSince(tDevice);
    {
        nlohmann::ordered_json first;
        first["bench"] = "raycast-device";
        first["device"] = CudaRayCaster::deviceName();
        first["views"] = views;
        first["width"] = width;
        first["height"] = height;
        first["gpu_kernel_s"] = device.kernelSeconds;
        first["gpu_wall_s"] = deviceWall;
        std::printf("%s\n", first.dump().c_str()); // before the slower parts, in case a timeout cuts them
        std::fflush(stdout);
    }
    // Copied back band by band as the bake takes them (10-row bands of all views).
    CudaRenderStats banded;
    std::vector<ImageRGBA> band;
    const auto tBands = std::chrono::steady_clock::now();
    for (int y = 0; y < height; y += 10)
        gpu.renderRows(cams, width, height, y, std::min(10, height - y), band, &banded);
    const double bandsWall = secondsSince(tBands);
    // The CPU caster on all cores for a few of the same views.
    RenderStats cpuStats;
    double cpuSeconds = 0;
    const int cpuCount = std::min(cpuViews, views);
    for (int i = 0; i < cpuCount; ++i) {
        RenderStats s;
        cpu.render(cams[size_t(i) * size_t(views) / size_t(std::max(1, cpuCount))], width, height, &s);
        cpuSeconds += s.seconds;
        cpuStats.samples += s.samples;
    }
    nlohmann::ordered_json j;
    j["bench"] = "raycast";
    j["device"] = CudaRayCaster::deviceName();
    j["volume"] = volumeFile.empty() ? "shepp_logan " + std::to_string(phantom) + "^3" : volumeFile;
    j["dims"] = {volume.dims[0], volume.dims[1], volume.dims[2]};
    j["views"] = views;
    j["width"] = width;
    j["height"] = height;
    j["shading"] = settings.shading;
    j["empty_brick_fraction"] = cpu.emptyBrickFraction();
    j["load_s"] = loadSeconds;
    j["upload_s"] = setupSeconds;
    j["gpu_kernel_s"] = device.kernelSeconds;
    j["gpu_wall_s"] = deviceWall;
    j["gpu_launches"] = device.launches;
    j["gpu_rays"] = device.rays;
    j["gpu_samples"] = device.samples;
    j["gpu_gsamples_per_s"] = double(device.samples) / device.kernelSeconds / 1e9;
    j["gpu_bands_wall_s"] = bandsWall;
    j["gpu_bands_kernel_s"] = banded.kernelSeconds;
    j["gpu_bands_copy_s"] = banded.copySeconds;
    j["cpu_threads"] = std::thread::hardware_concurrency();
    j["cpu_views"] = cpuCount;
    j["cpu_s"] = cpuSeconds;
    j["cpu_s_per_view"] = cpuCount ? cpuSeconds / cpuCount : 0.0;
    j["cpu_s_all_views_extrapolated"] = cpuCount ? cpuSeconds / cpuCount * views : 0.0;
    j["gpu_speedup_kernel_vs_cpu"] = cpuCount ? (cpuSeconds / cpuCount * views) / device.kernelSeconds : 0.0;
    std::printf("%s\n", j.dump().c_str());
    return 0;
}

int bakeBench(const std::string& projectFile, const std::map<std::string, std::string>& o) {
    const auto t0 = std::chrono::steady_clock::now();
    Project project = loadProject(projectFile);
    const std::string volumeFile = get(o, "--volume", "");
    if (!volumeFile.empty()) project.volume.path = std::filesystem::absolute(volumeFile);
    const std::string device = get(o, "--device", "cuda");
    if (device != "gpu" && device != "cuda" && device != "cpu")
        throw Error("raycast_cuda_bench: --device is gpu, cuda or cpu");
    if (project.bake.separateAlpha)
        throw Error(std::filesystem::path(projectFile),
                    "raycast_cuda_bench: bake.alpha separate is not benchmarked (keep or drop)");
    BakeRequest request = bakeRequest(project);
    const double bytes = std::stod(get(o, "--bytes", "0"));
    if (bytes > 0) {
        request.rd.mode = RdBudgetMode::Bytes;
        request.rd.bytes = bytes;
    }
    const Volume volume = loadProjectVolume(project);
    const double loadSeconds = secondsSince(t0);
    const ViewSet viewSet = projectViewSet(project, volume);
    const RayCaster caster(volume, project.transferFunction, project.render);
    const int w = project.imageWidth, h = project.imageHeight;
    std::vector<Camera> cams;
    for (int v = 0; v < viewSet.size(); ++v)
        cams.push_back(viewSet[v].camera);
    std::unique_ptr<CudaRayCaster> gpu;
    if (device == "cuda") gpu = std::make_unique<CudaRayCaster>(caster);
#ifdef EIGENPACK_HAVE_GPU_BAKE
    GpuBakeStats gb;
#else
    if (device == "gpu") throw Error("raycast_cuda_bench: built without the GPU bake (--device gpu)");
    struct {
        int bands = 0, gpuBlocks = 0, cpuBlocks = 0;
        double produceSeconds = 0, gatherSeconds = 0, pcaSeconds = 0, hostSeconds = 0,
               maxRelativeResidual = 0;
        size_t deviceBandBytes = 0, downloadedBytes = 0;
    } gb;
#endif
    CudaRenderStats gs;
    RenderStats cs;
    // The source runs on the streaming bake's producer thread, one band of all views at a time.
    BandSource source = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& images) {
        if (gpu) {
            gpu->renderRows(cams, w, h, firstRow, rowCount, images, &gs);
            return;
        }
        for (int v = 0; v < viewSet.size(); ++v) {
            RenderStats s;
            images[size_t(v)] = caster.renderRows(cams[size_t(v)], w, h, firstRow, rowCount, &s);
            cs.samples += s.samples;
            cs.seconds += s.seconds;
        }
    };
    StreamingBakeStats st;
    const auto tPca = std::chrono::steady_clock::now();
    // Progress on stderr (blocks baked, seconds): a run cut by a timeout still tells its pace.
    BakeProgress progress;
    int lastTenth = -1;
    progress.report = [&](const char* stage, int done, int total) {
        const int tenth = total > 0 ? done * 10 / total : 10;
        if (tenth == lastTenth) return;
        lastTenth = tenth;
        std::fprintf(stderr, "%s %s %d/%d at %.1f s\n", device.c_str(), stage, done, total, secondsSince(t0));
    };
    PackModel full;
#ifdef EIGENPACK_HAVE_GPU_BAKE
    if (device == "gpu") {
        BakeRequest noBudget = request; // the planner timed apart, as below
        noBudget.rd = {};
        noBudget.bake = fullBakeSettings(request);
        full = bakeProjectOnGpu(project, volume, noBudget, {}, progress, &gb, &gs).pack;
    } else
#endif
    {
        full = bakePackStreamed(viewSet, w, h, source, fullBakeSettings(request), {}, progress, &st);
    }
    const double streamSeconds = secondsSince(tPca);
    double discarded = 0, total = 0;
    for (const BlockModel& b : full.blocks) {
        discarded += b.discardedEnergy;
        total += b.totalEnergy;
    }
    const double values = double(full.viewCount()) * w * h * 4;
    const auto tPlan = std::chrono::steady_clock::now();
    BakedPack baked = applyBudget(std::move(full), request);
    const double planSeconds = secondsSince(tPlan);
    const auto tWrite = std::chrono::steady_clock::now();
    const std::vector<std::byte> file = baked.rd ? std::move(baked.file) : serializePack(baked.pack);
    const std::string out = get(o, "-o", "");
    if (!out.empty()) writeFileAtomic(out, file);
    const double writeSeconds = secondsSince(tWrite);
    nlohmann::ordered_json j;
    j["bench"] = "bake";
    j["project"] = project.name;
    j["device"] = device;
    j["render_device"] = device != "cpu" ? CudaRayCaster::deviceName() : "cpu";
    j["cpu_threads"] = std::thread::hardware_concurrency();
    j["views"] = viewSet.size();
    j["width"] = w;
    j["height"] = h;
    j["cell"] = project.bake.cellSize;
    j["rd"] = baked.rd;
    j["load_s"] = loadSeconds;
    j["render_pca_s"] = streamSeconds; // render and PCA (overlapped in the streaming bake)
    j["render_s"] = device == "gpu" ? gb.produceSeconds : st.produceSeconds;
    j["render_kernel_s"] = gs.kernelSeconds;
    j["render_copy_s"] = gs.copySeconds;
    if (device == "gpu") {
        j["gather_s"] = gb.gatherSeconds;
        j["pca_s"] = gb.pcaSeconds;
        j["host_blocks_s"] = gb.hostSeconds;
        j["gpu_blocks"] = gb.gpuBlocks;
        j["cpu_blocks"] = gb.cpuBlocks;
        j["device_band_bytes"] = gb.deviceBandBytes;
        j["downloaded_bytes"] = gb.downloadedBytes;
        j["max_relative_residual"] = gb.maxRelativeResidual;
    } else {
        j["pca_s"] = st.bakeSeconds;
        j["pca_wait_s"] = st.waitSeconds;
    }
    // Before the budget: the baked components' error against the rendered views.
    j["full_retained_energy"] = total > 0 ? 1.0 - discarded / total : 1.0;
    j["full_psnr_db"] = discarded > 0 ? 10.0 * std::log10(values / discarded) : 999.0;
    j["plan_s"] = planSeconds;
    j["write_s"] = writeSeconds;
    j["total_s"] = secondsSince(t0);
    j["pack_bytes"] = file.size();
    j["bands"] = device == "gpu" ? gb.bands : st.bands;
    if (baked.rd) j["predicted_psnr_db"] = baked.predicted.psnr;
    std::printf("%s\n", j.dump().c_str());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        if (argc >= 2 && std::strcmp(argv[1], "render") == 0) {
            if (CudaRayCaster::deviceCount() == 0) {
                std::printf("{\"bench\":\"raycast\",\"skipped\":\"no CUDA device\"}\n");
                return 77;
            }
            return renderBench(options(argc, argv, 2));
        }
        if (argc >= 3 && std::strcmp(argv[1], "bake") == 0) return bakeBench(argv[2], options(argc, argv, 3));
        std::fprintf(stderr, "usage: raycast_cuda_bench render [options] | bake PROJECT [options]\n");
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "raycast_cuda_bench: %s\n", e.what());
        return 1;
    }
}
