// CUDA backend tests as a plain executable (the GPU machine may lack GoogleTest): exit 0 on
// success, 1 on any failure, 77 (CTest's SKIP_RETURN_CODE) when there is no CUDA device.
#include "../core/PackTestModels.h"
#include "PlainTest.h"
#include "eigenpack/core/CellPca.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/cuda/CudaPca.h"
#include "eigenpack/cuda/CudaReconstructor.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

namespace {

using test::expect;
using test::failures;

// CUDA against the CPU reconstructor: float within (k + 2) * 2^-23 of the value scale, RGBA8
// within one code value.
void reconstructionMatchesCpu(const PackModel& model, StorageType storage, const std::string& label,
                              const CudaReconstructorOptions& options = {}) {
    const RuntimePack rt = buildRuntimePack(model, storage);
    CpuSimdReconstructor cpu(rt, 1, CpuIsa::Scalar);
    CudaReconstructor gpu(rt, options);
    const size_t n = size_t(rt.imageWidth) * size_t(rt.imageHeight) * 4;
    std::vector<float> want(n), got(n, 7.0f);
    std::vector<uint8_t> want8(n), got8(n, 99);
    double worst = 0;
    int worst8 = 0;
    for (int view = 0; view < rt.viewCount; ++view) {
        cpu.reconstruct(view, want.data());
        gpu.reconstruct(view, got.data());
        cpu.reconstructRgba8(view, want8.data());
        gpu.reconstructRgba8(view, got8.data());
        double maxScore = 0;
        for (uint32_t i = 0; i < rt.scoresPerView; ++i)
            maxScore = std::max(maxScore, double(std::abs(rt.viewScores(view)[i])));
        const double scale = 2.0 + 2.0 * maxScore * rt.maxK;
        for (size_t i = 0; i < n; ++i) {
            worst = std::max(worst, std::abs(double(got[i]) - want[i]) / scale);
            worst8 = std::max(worst8, std::abs(int(got8[i]) - int(want8[i])));
        }
    }
    expect(worst <= double(rt.maxK + 2) * std::ldexp(1.0, -23),
           label + ": float differs from the CPU by " + std::to_string(worst));
    expect(worst8 <= 1, label + ": RGBA8 differs from the CPU by " + std::to_string(worst8) + " codes");
}

void testReconstruction() {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (StorageType storage : {StorageType::Float32, StorageType::Float16}) {
            const std::string label = std::string(mode == ChannelMode::JointRgba ? "joint" : "per-channel") +
                                      (storage == StorageType::Float16 ? " fp16" : " fp32");
            reconstructionMatchesCpu(makeTestModel(mode, storage, 21, 3), storage, label + " test model");
            reconstructionMatchesCpu(syntheticPackModel(37, 23, 10, 13, mode, 2, 4), storage,
                                     label + " k=13");
            reconstructionMatchesCpu(syntheticPackModel(41, 29, 20, 25, mode, 2, 6), storage,
                                     label + " k=25");
        }
    // Every tuning option gives the same pixels (each frame twice, so alternateOrder runs both
    // traversal directions; the comparison loop reconstructs float then RGBA8 per view).
    using L = CudaRowLoads;
    for (bool streaming : {false, true})
        for (CudaWorkMapping mapping : {CudaWorkMapping::TileTable, CudaWorkMapping::CtaSearch})
            for (bool alternate : {false, true})
                for (L loads : {L::Full8, L::Predicated8, L::Full16, L::Predicated16})
                    for (int threads : {128, 256}) {
                        const CudaReconstructorOptions options{streaming, mapping, alternate, loads, threads};
                        const char* loadNames[] = {" full8", " pred8", " full16", " pred16"};
                        const std::string label =
                            std::string("options ") + (streaming ? "ldcs" : "ldg") +
                            (mapping == CudaWorkMapping::TileTable ? " tile-table" : " cta-search") +
                            (alternate ? " alternate" : "") + loadNames[int(loads)] + " t" +
                            std::to_string(threads);
                        // 1 px cells per channel: one value per block, so a CTA spans as many blocks
                        // as it has tiles (the search's bound).
                        reconstructionMatchesCpu(
                            syntheticPackModel(19, 13, 1, 1, ChannelMode::PerChannel, 3, 8),
                            StorageType::Float16, label + " 1 px per channel", options);
                        // k = 13 and 25: neither a multiple of 8 nor of 16, so the last batch is partial.
                        reconstructionMatchesCpu(
                            syntheticPackModel(37, 23, 10, 13, ChannelMode::JointRgba, 3, 4),
                            StorageType::Float16, label + " k=13", options);
                        reconstructionMatchesCpu(
                            syntheticPackModel(41, 29, 20, 25, ChannelMode::JointRgba, 2, 6),
                            StorageType::Float16, label + " k=25", options);
                        reconstructionMatchesCpu(
                            makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 21, 3),
                            StorageType::Float32, label + " test model", options);
                    }
    {
        CudaReconstructorOptions badThreads;
        badThreads.threadsPerCta = 200;
        try {
            CudaReconstructor bad(
                buildRuntimePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 2),
                                 StorageType::Float16),
                badThreads);
            expect(false, "threadsPerCta 200 did not throw");
        } catch (const Error& e) {
            expect(std::string(e.what()).find("threadsPerCta must be 128 or 256") != std::string::npos,
                   std::string("message: ") + e.what());
        }
    }
    PackModel uncovered = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 2);
    uncovered.blocks.pop_back();
    uncovered.scoreOffset.pop_back();
    reconstructionMatchesCpu(uncovered, StorageType::Float16, "uncovered pixels");

    const RuntimePack rt = buildRuntimePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 4, 2),
                                            StorageType::Float16);
    CudaReconstructor gpu(rt);
    std::vector<float> out(size_t(rt.imageWidth) * size_t(rt.imageHeight) * 4);
    try {
        gpu.reconstruct(2, out.data());
        expect(false, "view 2 of 2 did not throw");
    } catch (const Error& e) {
        expect(std::string(e.what()).find("view 2 outside [0, 2)") != std::string::npos,
               std::string("message: ") + e.what());
    }
}

// GPU top-k PCA against the CPU's full eigensolver on low-rank + noise blocks with a clear gap.
void testPca() {
    const int blocks = 6, views = 150, values = 64, k = 6;
    std::mt19937 rng(5);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    std::vector<float> data(size_t(blocks) * views * values);
    for (int b = 0; b < blocks; ++b) {
        std::vector<float> p(size_t(10) * values);
        for (float& x : p)
            x = gauss(rng);
        for (int v = 0; v < views; ++v) {
            float w[10];
            for (int r = 0; r < 10; ++r)
                w[r] = gauss(rng) * std::pow(0.6f, float(r));
            for (int i = 0; i < values; ++i) {
                float x = 0.3f + 0.01f * gauss(rng);
                for (int r = 0; r < 10; ++r)
                    x += w[r] * p[size_t(r) * values + i];
                data[(size_t(b) * views + v) * values + i] = x;
            }
        }
    }
    GpuPcaSettings settings;
    settings.k = k;
    settings.guard = 8;
    settings.iterations = 60;
    const GpuPcaResult gpu = gpuBlockPca(data.data(), blocks, views, values, settings);
    expect(gpu.maxRelativeResidual < 1e-4, "PCA residual " + std::to_string(gpu.maxRelativeResidual));
    double worstValue = 0, worstVector = 0, worstMean = 0, worstScore = 0;
    for (int b = 0; b < blocks; ++b) {
        const BlockPca cpu = computeBlockPca(data.data() + size_t(b) * views * values, views, values, k);
        worstValue =
            std::max(worstValue, std::abs(gpu.totalEnergy[size_t(b)] - cpu.totalEnergy) / cpu.totalEnergy);
        for (int i = 0; i < values; ++i)
            worstMean = std::max(worstMean, double(std::abs(gpu.mean[size_t(b) * values + i] - cpu.mean(i))));
        for (int j = 0; j < k; ++j) {
            const double want = cpu.eigenvalues[size_t(j)];
            worstValue = std::max(worstValue,
                                  std::abs(gpu.eigenvalues[size_t(b) * k + j] - want) / cpu.eigenvalues[0]);
            double dot = 0;
            for (int i = 0; i < values; ++i)
                dot += double(gpu.basis[(size_t(b) * k + j) * values + i]) * cpu.basis(j, i);
            worstVector = std::max(worstVector, 1.0 - dot); // same sign rule: dot -> +1
            for (int v = 0; v < views; ++v)
                worstScore =
                    std::max(worstScore, std::abs(double(gpu.scores[(size_t(b) * views + v) * k + j]) -
                                                  cpu.scores(v, j)) /
                                             std::sqrt(cpu.eigenvalues[0]));
        }
    }
    expect(worstValue < 1e-4,
           "eigenvalues / energy differ by " + std::to_string(worstValue) + " of lambda_max");
    expect(worstVector < 1e-4, "basis rows differ: 1 - dot = " + std::to_string(worstVector));
    expect(worstMean < 1e-5, "means differ by " + std::to_string(worstMean));
    expect(worstScore < 1e-3, "scores differ by " + std::to_string(worstScore) + " of sqrt(lambda_max)");

    try {
        GpuPcaSettings bad;
        bad.k = kGpuPcaMaxBlock - 4;
        bad.guard = 8;
        gpuBlockPca(data.data(), blocks, views, values, bad);
        expect(false, "k + guard > kGpuPcaMaxBlock did not throw");
    } catch (const Error& e) {
        expect(std::string(e.what()).find("k + guard") != std::string::npos,
               std::string("message: ") + e.what());
    }
}

} // namespace

int main() {
    if (!cudaAvailable()) {
        std::printf("SKIP: no CUDA driver or device\n");
        return 77;
    }
    try {
        testReconstruction();
        testPca();
    } catch (const std::exception& e) {
        std::printf("FAIL: exception: %s\n", e.what());
        return 1;
    }
    std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "PASSED", failures);
    return failures ? 1 : 0;
}
