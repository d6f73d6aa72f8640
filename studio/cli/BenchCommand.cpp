// eigenpack bench: reconstruction frame rates per backend against the measured memory read
// bandwidth, and the bake's PCA stage against a measured GEMM rate, in one run. Synthetic
// packs (random orthonormal bases; no bake needed) so any size can be measured; --json prints
// one JSON object per line.
#include "Commands.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/core/SpeedBench.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/RuntimePack.h"
#ifdef EIGENPACK_HAVE_OPENCL
#include "eigenpack/opencl/OpenClReconstructor.h"
#endif
#ifdef EIGENPACK_HAVE_CUDA
#include "eigenpack/cuda/CudaReconstructor.h"
#endif

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

namespace eigenpack::cli {

namespace {

struct BenchOptions {
    int width = 720, height = 720, cell = 10, k = 13, views = 16, threads = 0;
    std::vector<std::string> storages{"fp16", "fp32"};
    std::vector<std::string> outputs{"rgba8", "float"};
    std::vector<std::string> backends{"cpu", "opencl"};
    std::string channelMode = "joint-rgba";
    double seconds = 1.0;
    int bandwidthMb = 1024;
    bool json = false;
    bool bake = false;
    int bakeViews = 900, bakeCells = 48, bakeRank = 60;
    double bakeVariance = 0; // 0: fixed k (--k), else explained-variance budget with max k 64
};

void emit(const BenchOptions& o, const SpeedResult& r) {
    std::printf("%s\n", o.json ? speedJson(r).c_str() : speedLine(r).c_str());
    std::fflush(stdout);
}

std::vector<std::unique_ptr<ReconstructionBackend>> makeBackends(const BenchOptions& o,
                                                                 const RuntimePack& pack) {
    std::vector<std::unique_ptr<ReconstructionBackend>> all;
    for (const std::string& b : o.backends) {
        if (b == "cpu") {
            all.push_back(std::make_unique<CpuSimdReconstructor>(pack, o.threads));
        } else if (b == "cpu-avx2" || b == "cpu-scalar") {
            const CpuIsa isa = b == "cpu-avx2" ? CpuIsa::Avx2 : CpuIsa::Scalar;
            if (cpuIsaSupported(isa))
                all.push_back(std::make_unique<CpuSimdReconstructor>(pack, o.threads, isa));
        } else if (b == "opencl") {
#ifdef EIGENPACK_HAVE_OPENCL
            if (openClAvailable())
                all.push_back(std::make_unique<OpenClReconstructor>(pack));
            else
                std::fprintf(stderr, "bench: no OpenCL device, skipping opencl\n");
#else
            std::fprintf(stderr, "bench: built without OpenCL, skipping opencl\n");
#endif
        } else if (b == "cuda") {
#ifdef EIGENPACK_HAVE_CUDA
            if (cudaAvailable())
                all.push_back(std::make_unique<CudaReconstructor>(pack));
            else
                std::fprintf(stderr, "bench: no CUDA device, skipping cuda\n");
#else
            std::fprintf(stderr, "bench: built without CUDA, skipping cuda (see cuda_bench)\n");
#endif
        } else {
            throw Error("bench: unknown backend '" + b + "' (cpu, cpu-avx2, cpu-scalar, opencl, cuda)");
        }
    }
    return all;
}

// Synthetic views for the bake: per cell a random low-rank signal (bakeRank components with
// decaying weights) plus a little noise, opaque, so every cell is a real Pca block.
ImageSet syntheticViews(const BenchOptions& o, int width, int height) {
    ImageSet set;
    ViewSetSettings vs;
    vs.azimuthCount = o.bakeViews;
    vs.elevationCount = 1;
    set.viewSet = ViewSet(vs);
    std::mt19937 rng(3);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    const int pixels = width * height;
    Eigen::MatrixXf patterns(o.bakeRank, pixels * 4), weights(o.bakeViews, o.bakeRank);
    for (Eigen::Index i = 0; i < patterns.size(); ++i)
        patterns.data()[i] = 0.02f * gauss(rng);
    for (int v = 0; v < o.bakeViews; ++v)
        for (int r = 0; r < o.bakeRank; ++r)
            weights(v, r) = gauss(rng) / float(1 + r);
    for (int v = 0; v < o.bakeViews; ++v) {
        ImageRGBA img(width, height);
        Eigen::Map<Eigen::RowVectorXf>(img.rgba.data(), pixels * 4) = weights.row(v) * patterns;
        for (size_t i = 0; i < img.rgba.size(); ++i)
            img.rgba[i] = i % 4 == 3 ? 1.0f : 0.5f + img.rgba[i] + 0.001f * gauss(rng);
        set.images.push_back(std::move(img));
    }
    return set;
}

// Dense double GEMM rate with every thread multiplying its own values x views by views x values
// product (the Gram's shape), as the bake's cells do.
double measureGemmRate(int threads, int views, int values) {
    const int n = parallelThreads(threads);
    double best = 0;
    for (int rep = 0; rep < 3; ++rep) {
        const int perThread = 6;
        const auto start = std::chrono::steady_clock::now();
        parallelFor(
            size_t(n),
            [&](size_t, int) {
                Eigen::MatrixXd x = Eigen::MatrixXd::Random(views, values), g(values, values);
                for (int i = 0; i < perThread; ++i)
                    g.noalias() = x.transpose() * x;
                if (g(0, 0) == 12345.0) std::fputs("", stderr);
            },
            n);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        best = std::max(best, 2.0 * views * double(values) * values * perThread * n / s);
    }
    return best;
}

void benchBake(const BenchOptions& o) {
    // A strip of bakeCells cells, then scaled to the whole headline image.
    const int columns = std::max(1, std::min(o.bakeCells, 72));
    const int rows = std::max(1, (o.bakeCells + columns - 1) / columns);
    const int width = columns * o.cell, height = rows * o.cell;
    const ImageSet set = syntheticViews(o, width, height);
    BakeSettings settings;
    settings.cellSize = o.cell;
    settings.threads = o.threads;
    if (o.bakeVariance > 0) {
        settings.budget.mode = BudgetMode::ExplainedVariance;
        settings.budget.explainedVariance = o.bakeVariance;
        settings.budget.maxK = 64;
    } else {
        settings.budget.mode = BudgetMode::FixedK;
        settings.budget.fixedK = o.k;
    }
    const auto start = std::chrono::steady_clock::now();
    const PackModel model = bakePack(set, settings);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int cells = columns * rows;
    const int values = o.cell * o.cell * 4;
    const double gramFlops =
        double(cells) * o.bakeViews * double(values) * double(values); // symmetric: n^2 v
    const double gemm = measureGemmRate(o.threads, o.bakeViews, values);
    const double meanK = eigenpack::meanK(model);
    const int fullCells = ((o.width + o.cell - 1) / o.cell) * ((o.height + o.cell - 1) / o.cell);
    nlohmann::ordered_json j;
    j["backend"] = "bake-cpu";
    j["views"] = o.bakeViews;
    j["cell"] = o.cell;
    j["cells"] = cells;
    j["mean_k"] = meanK;
    j["seconds"] = seconds;
    j["ms_per_cell"] = 1e3 * seconds / cells;
    j["projected_seconds"] = seconds / cells * fullCells;
    j["projected_for"] = std::to_string(o.width) + "x" + std::to_string(o.height);
    j["gram_gflops"] = gramFlops / seconds / 1e9;
    j["gemm_gflops"] = gemm / 1e9;
    j["gemm_fraction"] = gramFlops / seconds / gemm;
    if (o.json) {
        std::printf("%s\n", j.dump().c_str());
    } else {
        std::printf("bake-cpu       %d views, %d cells of %d px, mean k %.1f: %.2f s (%.2f ms/cell) -> %.1f "
                    "s for %dx%d; "
                    "Gram %.1f GFLOP/s (%.0f %% of a %.1f GFLOP/s double GEMM)\n",
                    o.bakeViews, cells, o.cell, meanK, seconds, 1e3 * seconds / cells,
                    seconds / cells * fullCells, o.width, o.height, gramFlops / seconds / 1e9,
                    100 * gramFlops / seconds / gemm, gemm / 1e9);
    }
    std::fflush(stdout);
}

void runBench(const BenchOptions& o) {
    const double bandwidth = measureReadBandwidth(o.threads, size_t(o.bandwidthMb) << 20);
    if (o.json) {
        nlohmann::ordered_json j;
        j["backend"] = "memory-read";
        j["threads"] = parallelThreads(o.threads);
        j["bytes"] = size_t(o.bandwidthMb) << 20;
        j["read_bandwidth_gbs"] = bandwidth / 1e9;
        std::printf("%s\n", j.dump().c_str());
    } else {
        std::printf("memory read    %.1f GB/s (%d MiB buffer, %u threads, best of 5)\n", bandwidth / 1e9,
                    o.bandwidthMb, unsigned(parallelThreads(o.threads)));
    }
    const ChannelMode mode =
        o.channelMode == "per-channel" ? ChannelMode::PerChannel : ChannelMode::JointRgba;
    const PackModel model = syntheticPackModel(o.width, o.height, o.cell, o.k, mode, o.views);
    for (const std::string& storage : o.storages) {
        const RuntimePack pack =
            buildRuntimePack(model, storage == "fp32" ? StorageType::Float32 : StorageType::Float16);
        auto backends = makeBackends(o, pack);
        for (auto& backend : backends)
            for (const std::string& output : o.outputs) {
                // The machine is shared: re-measure the bandwidth next to each case and keep the
                // best of the two (a conservative fraction), plus a re-read of a buffer the size
                // of one frame's bytes (the same last-level-cache effects as the reconstruction).
                double near = 0, sameSize = 0;
#ifdef EIGENPACK_HAVE_CUDA
                if (backend->name() == "cuda") near = cudaReadBandwidth(size_t(4) << 30); // device memory
#endif
                if (near == 0) {
                    near =
                        std::max(bandwidth, measureReadBandwidth(o.threads, size_t(o.bandwidthMb) << 20, 3));
                    sameSize = measureReadBandwidth(o.threads, pack.bytesPerFrame(), 10);
                }
                SpeedResult r = benchBackend(*backend, pack,
                                             output == "float" ? OutputFormat::Float32 : OutputFormat::Rgba8,
                                             near, o.seconds);
                r.sameSizeBandwidth = sameSize;
                emit(o, r);
            }
    }
    if (o.bake) benchBake(o);
}

} // namespace

void addBenchCommand(CLI::App& app) {
    auto o = std::make_shared<BenchOptions>();
    CLI::App* cmd = app.add_subcommand(
        "bench", "Reconstruction FPS per backend and bake speed against measured machine rates");
    cmd->add_option("--width", o->width, "View width (px)")
        ->capture_default_str()
        ->check(CLI::Range(1, 65535));
    cmd->add_option("--height", o->height, "View height (px)")
        ->capture_default_str()
        ->check(CLI::Range(1, 65535));
    cmd->add_option("--cell", o->cell, "Cell size (px)")->capture_default_str()->check(CLI::Range(1, 256));
    cmd->add_option("--k", o->k, "Components per cell")->capture_default_str()->check(CLI::Range(0, 1024));
    cmd->add_option("--views", o->views, "Views with scores (frames cycle through them)")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    cmd->add_option("--channel-mode", o->channelMode, "joint-rgba or per-channel")
        ->check(CLI::IsMember({"joint-rgba", "per-channel"}))
        ->capture_default_str();
    cmd->add_option("--storage", o->storages, "Basis storage: fp16, fp32")
        ->check(CLI::IsMember({"fp16", "fp32"}))
        ->capture_default_str();
    cmd->add_option("--output", o->outputs, "Output: rgba8 (linear unorm), float")
        ->check(CLI::IsMember({"rgba8", "float"}))
        ->capture_default_str();
    cmd->add_option("--backends", o->backends, "cpu, cpu-avx2, cpu-scalar, opencl, cuda")
        ->capture_default_str();
    cmd->add_option("--threads", o->threads, "CPU threads (0: all cores)")
        ->capture_default_str()
        ->check(CLI::Range(0, 1024));
    cmd->add_option("--seconds", o->seconds, "Minimum timing per case (s)")->capture_default_str();
    cmd->add_option("--bandwidth-mib", o->bandwidthMb, "Buffer for the read-bandwidth measurement (MiB)")
        ->capture_default_str()
        ->check(CLI::Range(16, 1 << 16));
    cmd->add_flag("--json", o->json, "One JSON object per line");
    cmd->add_flag("--bake", o->bake, "Also time the bake's PCA stage on synthetic views");
    cmd->add_option("--bake-views", o->bakeViews, "Views for the bake benchmark")
        ->capture_default_str()
        ->check(CLI::Range(2, 100000));
    cmd->add_option("--bake-cells", o->bakeCells, "Cells baked (the time is projected to the full image)")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000000));
    cmd->add_option("--bake-variance", o->bakeVariance, "Bake budget: explained variance (0: fixed k = --k)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1.0));
    cmd->add_option("--bake-rank", o->bakeRank, "Rank of the synthetic bake signal")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    cmd->callback([o] { runBench(*o); });
}

} // namespace eigenpack::cli
