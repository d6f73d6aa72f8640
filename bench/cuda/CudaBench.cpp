// CUDA benchmark (plain executable; the GPU machine builds core only): one JSON object per
// line, the `eigenpack bench --json` schema. The device read bandwidth is measured in the same
// run; the bake's PCA stage on synthetic device-made data for the headline case.
// usage: cuda_bench [--quick]     headline cases, tuning variants, GPU PCA
//        cuda_bench --sweep W H   fp16 -> RGBA8 frames/s for cells 5/10/20/30 x k 1..32 at W x H,
//                                 for `eigenpack report --speed --cuda-fps FILE`
#include "eigenpack/core/SpeedBench.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/cuda/CudaPca.h"
#include "eigenpack/cuda/CudaReconstructor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/RuntimePack.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>

using namespace eigenpack;

int main(int argc, char** argv) {
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    const bool sweep = argc > 3 && std::strcmp(argv[1], "--sweep") == 0;
    if (!cudaAvailable()) {
        std::printf("{\"backend\":\"cuda\",\"skipped\":\"no CUDA device\"}\n");
        return 77;
    }
    try {
        const double bandwidth = cudaReadBandwidth(size_t(4) << 30);
        {
            nlohmann::ordered_json j;
            j["backend"] = "cuda-read";
            j["bytes"] = size_t(4) << 30;
            j["read_bandwidth_gbs"] = bandwidth / 1e9;
            j["device"] = cudaDeviceName();
            std::printf("%s\n", j.dump().c_str());
        }
        if (sweep) {
            const int width = std::atoi(argv[2]), height = std::atoi(argv[3]);
            if (width < 1 || height < 1 || width > 65535 || height > 65535)
                throw Error("cuda_bench: --sweep needs a width and height in [1, 65535]");
            for (int cell : {5, 10, 20, 30})
                for (int k : {1, 2, 4, 8, 13, 16, 32}) {
                    const PackModel model =
                        syntheticPackModel(width, height, cell, k, ChannelMode::JointRgba, 16);
                    const RuntimePack pack = buildRuntimePack(model, StorageType::Float16);
                    CudaReconstructor gpu(pack);
                    const SpeedResult r = benchBackend(gpu, pack, OutputFormat::Rgba8, bandwidth, 0.3);
                    std::printf("%s\n", speedJson(r).c_str());
                    std::fflush(stdout);
                }
            return 0;
        }
        struct Case {
            int cell, k;
        };
        for (Case c : {Case{10, 13}, Case{20, 25}, Case{5, 4}}) {
            const PackModel model = syntheticPackModel(720, 720, c.cell, c.k, ChannelMode::JointRgba, 16);
            for (StorageType storage : {StorageType::Float16, StorageType::Float32}) {
                const RuntimePack pack = buildRuntimePack(model, storage);
                // The same-size re-read: what the memory system gives a buffer of one frame's bytes
                // (part of it may stay in L2 between repeats), for comparison with the DRAM rate.
                const double sameSize = cudaReadBandwidth(pack.bytesPerFrame());
                CudaReconstructor gpu(pack);
                for (OutputFormat format : {OutputFormat::Rgba8, OutputFormat::Float32}) {
                    SpeedResult r = benchBackend(gpu, pack, format, bandwidth, quick ? 0.2 : 1.0);
                    r.sameSizeBandwidth = sameSize;
                    std::printf("%s\n", speedJson(r).c_str());
                    std::fflush(stdout);
                }
                // The tuning knobs on the headline case (the defaults are the measured best).
                if (c.cell == 10 && storage == StorageType::Float16) {
                    struct Variant {
                        const char* name;
                        CudaReconstructorOptions options;
                    };
                    using M = CudaWorkMapping;
                    using L = CudaRowLoads;
                    // {streamingLoads, mapping, alternateOrder, rowLoads, threadsPerCta}; "cuda"
                    // above is the default, tiletable-ldcs-pred8-t128.
                    const Variant variants[] = {
                        {"cuda-v2-search-ldcs-full8-t256", {true, M::CtaSearch, false, L::Full8, 256}},
                        {"cuda-tiletable-ldcs-full8-t256", {true, M::TileTable, false, L::Full8, 256}},
                        {"cuda-tiletable-ldg-pred8-t128", {false, M::TileTable, false, L::Predicated8, 128}},
                        {"cuda-tiletable-ldcs-pred8-t256", {true, M::TileTable, false, L::Predicated8, 256}},
                        {"cuda-tiletable-ldcs-pred16-t128",
                         {true, M::TileTable, false, L::Predicated16, 128}},
                        {"cuda-search-ldcs-pred8-t128", {true, M::CtaSearch, false, L::Predicated8, 128}},
                        {"cuda-tiletable-ldcs-pred8-t128-alternate",
                         {true, M::TileTable, true, L::Predicated8, 128}},
                    };
                    for (const Variant& variant : variants) {
                        try { // a variant that fails (a CUDA error) is reported and the run goes on: device
                              // time is scarce
                            CudaReconstructor tuned(pack, variant.options);
                            SpeedResult r =
                                benchBackend(tuned, pack, OutputFormat::Rgba8, bandwidth, quick ? 0.2 : 1.0);
                            r.backend = variant.name;
                            r.sameSizeBandwidth = sameSize;
                            std::printf("%s\n", speedJson(r).c_str());
                        } catch (const Error& e) {
                            nlohmann::ordered_json j;
                            j["backend"] = variant.name;
                            j["error"] = e.what();
                            std::printf("%s\n", j.dump().c_str());
                        }
                        std::fflush(stdout);
                    }
                }
            }
        }
        GpuPcaSettings settings;
        settings.k = 13;
        settings.guard = 8;
        for (int iterations : {20, 40}) {
            settings.iterations = iterations;
            const GpuPcaResult r = gpuSyntheticBlockPca(quick ? 512 : 5184, 900, 400, 60, settings);
            nlohmann::ordered_json j;
            j["backend"] = "bake-cuda";
            j["blocks"] = r.blocks;
            j["views"] = r.views;
            j["values"] = r.values;
            j["k"] = r.k;
            j["iterations"] = iterations;
            j["make_data_seconds"] = r.uploadSeconds;
            j["gram_seconds"] = r.gramSeconds;
            j["eigen_seconds"] = r.eigenSeconds;
            j["download_seconds"] = r.downloadSeconds;
            j["pca_seconds"] = r.gramSeconds + r.eigenSeconds;
            j["gram_tflops"] = 2.0 * r.blocks * double(r.views) * r.values * r.values / r.gramSeconds / 1e12;
            j["max_relative_residual"] = r.maxRelativeResidual;
            std::printf("%s\n", j.dump().c_str());
            std::fflush(stdout);
        }
    } catch (const std::exception& e) {
        std::printf("{\"error\":\"%s\"}\n", e.what());
        return 1;
    }
    return 0;
}
