// The streaming GPU bake (CudaBake.h) against the CPU's bakePackStreamed, as a plain executable
// (the GPU machine may lack GoogleTest): exit 0 on success, 1 on any failure, 77 (CTest's
// SKIP_RETURN_CODE) when there is no CUDA device. Prints one line per case.
//
// Both bakes get the same pixels (CPU-rendered views, uploaded band by band for the GPU), so
// what differs is only the solve (float Gram matrix and subspace iteration on the device,
// double on the CPU). Tolerances:
//   - every block's kind equal, except where the CPU's variance lies within 1e-3 of the
//     constant threshold (none in these cases);
//   - FixedK: k equal (or lower where the CPU's extra eigenvalues are <= 1e-5 of the largest:
//     float noise the GPU counts beyond the rank); ExplainedVariance: k within one of the CPU's on >= 97 % of
//     the Pca blocks;
//   - total energies within 1e-5 relative, means within 1e-5;
//   - kept eigenvalues within 1e-4 of the block's largest, and for components whose eigenvalue
//     is separated from its neighbours by >= 1 % of the largest, the basis rows' dot >= 1 - 1e-3;
//   - the GPU pack's squared reconstruction error over all views equals its discarded energy
//     (the PCA invariant) within 1e-3 of the total energy, and is within 1 % (relative) of the
//     CPU pack's error.
// Then the whole path: the CUDA caster rendering into the bake (images within the caster test's
// tolerance, so only the error figure is compared: within 1 %); a non-finite value names the
// view and pixel; cancel throws "bake cancelled".
#include "PlainTest.h"
#include "eigenpack/core/StreamingBake.h"
#include "eigenpack/cuda/CudaBake.h"
#include "eigenpack/cuda/CudaPca.h"
#include "eigenpack/cuda/CudaRayCaster.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/renderer/Phantom.h"
#include "eigenpack/renderer/RayCaster.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cuda_runtime.h>
#include <string>
#include <vector>

using namespace eigenpack;

namespace {

using test::expect;
using test::failures;

constexpr int kW = 64, kH = 46; // not multiples of the cells: edge blocks of other sizes

struct Scene {
    Volume volume = sheppLoganPhantom(48, 1);
    RayCaster caster{volume, TransferFunction::preset(TfPreset::CtBone), RenderSettings{}};
    ViewSet viewSet;
    std::vector<Camera> cameras;
    ImageSet views;
    Scene() {
        ViewSetSettings vs;
        vs.azimuthCount = 40;
        vs.elevationCount = 3;
        viewSet = ViewSet(vs);
        for (int v = 0; v < viewSet.size(); ++v) {
            cameras.push_back(viewSet[v].camera);
            views.images.push_back(caster.render(cameras.back(), kW, kH));
        }
    }
};

// The CPU-rendered views, band by band, for either bake.
BandSource hostSource(const Scene& scene) {
    return [&scene](int firstRow, int rowCount, std::vector<ImageRGBA>& images) {
        for (size_t v = 0; v < images.size(); ++v) {
            ImageRGBA band(kW, rowCount);
            const ImageRGBA& whole = scene.views.images[v];
            std::copy_n(whole.rgba.begin() + ptrdiff_t(size_t(firstRow) * kW * 4), size_t(rowCount) * kW * 4,
                        band.rgba.begin());
            images[v] = std::move(band);
        }
    };
}

DeviceBandSource deviceSource(const Scene& scene) {
    return [&scene](int firstRow, int rowCount, float* device) {
        const size_t perView = size_t(rowCount) * kW * 4;
        for (size_t v = 0; v < scene.views.images.size(); ++v) {
            const float* src = scene.views.images[v].rgba.data() + size_t(firstRow) * kW * 4;
            if (cudaMemcpy(device + v * perView, src, perView * sizeof(float), cudaMemcpyHostToDevice) !=
                cudaSuccess)
                throw Error("test: cudaMemcpy failed");
        }
    };
}

// Squared reconstruction error of `pack` over all views (RGB only when the bake dropped alpha: its
// discarded energy holds none of the alpha it never stored).
double reconstructionError(const PackModel& pack, const ImageSet& views, bool dropAlpha = false) {
    double e = 0;
    ImageRGBA out;
    for (int v = 0; v < views.size(); ++v) {
        reconstructView(pack, v, out);
        for (size_t i = 0; i < out.rgba.size(); ++i) {
            if (dropAlpha && i % 4 == 3) continue;
            const double d = double(out.rgba[i]) - double(views.images[size_t(v)].rgba[i]);
            e += d * d;
        }
    }
    return e;
}

void compareBakes(const Scene& scene, const BakeSettings& settings, const std::string& label) {
    const PackModel cpu = bakePackStreamed(scene.viewSet, kW, kH, hostSource(scene), settings);
    GpuBakeStats st;
    const PackModel gpu =
        gpuBakePackStreamed(scene.viewSet, kW, kH, deviceSource(scene), settings, {}, {}, &st);
    expect(cpu.blocks.size() == gpu.blocks.size(), label + ": block counts differ");
    if (cpu.blocks.size() != gpu.blocks.size()) return;
    int kindDiff = 0, kDiff = 0, kFar = 0, pca = 0;
    double energy = 0, meanDiff = 0, valueDiff = 0, vectorDiff = 0, total = 0, discarded = 0;
    double noiseEnergy = 0; // the CPU's eigenvalues the GPU's rank cut-off dropped as noise
    for (size_t b = 0; b < cpu.blocks.size(); ++b) {
        const BlockModel &c = cpu.blocks[b], &g = gpu.blocks[b];
        total += c.totalEnergy;
        discarded += g.discardedEnergy;
        if (c.kind != g.kind) {
            ++kindDiff;
            continue;
        }
        if (c.totalEnergy > 0)
            energy = std::max(energy, std::abs(c.totalEnergy - g.totalEnergy) / c.totalEnergy);
        for (size_t i = 0; i < c.mean.size() && i < g.mean.size(); ++i)
            meanDiff = std::max(meanDiff, double(std::abs(c.mean[i] - g.mean[i])));
        if (c.kind != BlockKind::Pca) continue;
        ++pca;
        // A k below the CPU's only where the CPU's extra eigenvalues are float noise (the GPU's
        // rank cut-off is 1e-6 of the largest, the CPU's 1e-14 * size).
        bool noiseOnly = g.k < c.k;
        for (int j = g.k; j < c.k; ++j)
            noiseOnly = noiseOnly && c.eigenvalues[size_t(j)] <= 1e-5 * c.eigenvalues[0];
        if (c.k != g.k && !noiseOnly) ++kDiff;
        if (noiseOnly)
            for (int j = g.k; j < c.k; ++j)
                noiseEnergy += c.eigenvalues[size_t(j)];
        if (std::abs(c.k - g.k) > 1) ++kFar;
        const int k = std::min(c.k, g.k);
        const int values = c.valueCount();
        const double top = c.eigenvalues[0];
        for (int j = 0; j < k; ++j) {
            valueDiff =
                std::max(valueDiff, std::abs(c.eigenvalues[size_t(j)] - g.eigenvalues[size_t(j)]) / top);
            // The last kept component's gap to the first one left out is unknown (the pack does not
            // store it): a close pair there rotates freely, so that row is not compared unless
            // every component was kept. Rows are compared up to sign (a component and its scores
            // may flip together).
            if (j + 1 == c.k && c.k < std::min(values, scene.views.size())) continue;
            const double gapBelow =
                j + 1 < c.k ? c.eigenvalues[size_t(j)] - c.eigenvalues[size_t(j + 1)] : top;
            const double gapAbove = j > 0 ? c.eigenvalues[size_t(j - 1)] - c.eigenvalues[size_t(j)] : top;
            if (std::min(gapBelow, gapAbove) < 0.01 * top) continue;
            double dot = 0;
            for (int i = 0; i < values; ++i)
                dot += double(c.basis[size_t(j) * size_t(values) + size_t(i)]) *
                       double(g.basis[size_t(j) * size_t(values) + size_t(i)]);
            vectorDiff = std::max(vectorDiff, 1.0 - std::abs(dot));
        }
    }
    const double cpuError = reconstructionError(cpu, scene.views, settings.dropAlpha);
    const double gpuError = reconstructionError(gpu, scene.views, settings.dropAlpha);
    std::printf(
        "%s: %zu blocks (%d pca, %d on the GPU, %d on the CPU), kinds differ %d, k differs %d; energy "
        "%.2e, mean %.2e, eigenvalues %.2e, 1 - dot %.2e; error GPU %.6g (discarded %.6g), CPU %.6g; "
        "residual %.2e\n",
        label.c_str(), cpu.blocks.size(), pca, st.gpuBlocks, st.cpuBlocks, kindDiff, kDiff, energy, meanDiff,
        valueDiff, vectorDiff, gpuError, discarded, cpuError, st.maxRelativeResidual);
    expect(kindDiff == 0, label + ": block kinds differ");
    if (settings.budget.mode == BudgetMode::FixedK)
        expect(kDiff == 0, label + ": k differs");
    else
        expect(kFar == 0 && kDiff <= std::max(1, pca * 3 / 100), label + ": k differs too often");
    expect(energy <= 1e-5, label + ": total energy differs by " + std::to_string(energy));
    expect(meanDiff <= 1e-5, label + ": means differ by " + std::to_string(meanDiff));
    expect(valueDiff <= 1e-4, label + ": eigenvalues differ by " + std::to_string(valueDiff));
    expect(vectorDiff <= 1e-3, label + ": basis rows differ, 1 - dot = " + std::to_string(vectorDiff));
    expect(std::abs(gpuError - discarded) <= 1e-3 * total, label + ": GPU error " + std::to_string(gpuError) +
                                                               " is not its discarded energy " +
                                                               std::to_string(discarded));
    // The GPU's error may exceed the CPU's by the energy of the components it cut as noise (2 px
    // blocks at fixed k 12: the CPU exact to 7.7e-10, the GPU 0.0085 below its cut-off).
    expect(std::abs(gpuError - cpuError) <= 0.01 * cpuError + 1.01 * noiseEnergy + 1e-9 * total,
           label + ": GPU error " + std::to_string(gpuError) + " vs CPU " + std::to_string(cpuError));
    expect(st.gpuBlocks + st.cpuBlocks > 0 && st.downloadedBytes > 0, label + ": no blocks solved");
}

// A FixedK over kGpuPcaMaxBlock: every block is baked on the host by the CPU bake's code from its
// values gathered on the device, so the pack equals the CPU bake's bit for bit.
void cpuFallbackIsExact(const Scene& scene) {
    BakeSettings s;
    s.cellSize = 10;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = kGpuPcaMaxBlock + 6;
    const PackModel cpu = bakePackStreamed(scene.viewSet, kW, kH, hostSource(scene), s);
    GpuBakeStats st;
    const PackModel gpu = gpuBakePackStreamed(scene.viewSet, kW, kH, deviceSource(scene), s, {}, {}, &st);
    bool same = cpu.blocks.size() == gpu.blocks.size() && cpu.scores == gpu.scores &&
                cpu.scoreOffset == gpu.scoreOffset && cpu.scoresPerView == gpu.scoresPerView;
    for (size_t b = 0; same && b < cpu.blocks.size(); ++b) {
        const BlockModel &c = cpu.blocks[b], &g = gpu.blocks[b];
        same = c.kind == g.kind && c.k == g.k && c.mean == g.mean && c.basis == g.basis &&
               c.eigenvalues == g.eigenvalues && c.totalEnergy == g.totalEnergy &&
               c.discardedEnergy == g.discardedEnergy;
    }
    std::printf(
        "fixed k %d: %d blocks on the CPU from device-gathered values, %d on the GPU; bit-identical: %s\n",
        s.budget.fixedK, st.cpuBlocks, st.gpuBlocks, same ? "yes" : "no");
    expect(same, "CPU fallback: the pack differs from the CPU bake's");
    expect(st.cpuBlocks > 0, "CPU fallback: no block went to the CPU");
}

void wholeGpuPath(const Scene& scene) {
    BakeSettings s;
    s.cellSize = 8;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = 6;
    CudaRayCaster device(scene.caster);
    const DeviceBandSource render = [&](int firstRow, int rowCount, float* out) {
        device.renderRowsInto(scene.cameras, kW, kH, firstRow, rowCount, out);
    };
    const PackModel gpu = gpuBakePackStreamed(scene.viewSet, kW, kH, render, s);
    const PackModel cpu = bakePackStreamed(scene.viewSet, kW, kH, hostSource(scene), s);
    const double gpuError = reconstructionError(gpu, scene.views),
                 cpuError = reconstructionError(cpu, scene.views);
    std::printf("CUDA caster into the GPU bake: error against the CPU views %.6g, CPU bake %.6g\n", gpuError,
                cpuError);
    expect(std::abs(gpuError - cpuError) <= 0.01 * cpuError,
           "whole GPU path: error " + std::to_string(gpuError) + " vs CPU " + std::to_string(cpuError));
}

void errors(const Scene& scene) {
    BakeSettings s;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = 4;
    const DeviceBandSource good = deviceSource(scene);
    const DeviceBandSource poisoned = [&](int firstRow, int rowCount, float* out) {
        good(firstRow, rowCount, out);
        if (firstRow <= 20 && 20 < firstRow + rowCount) { // view 5, pixel (7, 20), channel 1
            const float nan = std::nanf("");
            const size_t at = (size_t(5) * size_t(rowCount) + size_t(20 - firstRow)) * kW * 4 + 7 * 4 + 1;
            cudaMemcpy(out + at, &nan, sizeof nan, cudaMemcpyHostToDevice);
        }
    };
    try {
        gpuBakePackStreamed(scene.viewSet, kW, kH, poisoned, s);
        expect(false, "a NaN did not throw");
    } catch (const Error& e) {
        const std::string m = e.what();
        std::printf("NaN: %s\n", m.c_str());
        expect(m.find("view 5") != std::string::npos && m.find("(7, 20)") != std::string::npos &&
                   m.find("NaN") != std::string::npos,
               "NaN message: " + m);
    }
    std::atomic<bool> cancel{true};
    BakeProgress progress;
    progress.cancel = &cancel;
    try {
        gpuBakePackStreamed(scene.viewSet, kW, kH, good, s, {}, progress);
        expect(false, "cancel did not throw");
    } catch (const Error& e) {
        expect(std::string(e.what()) == "bake cancelled", std::string("cancel message: ") + e.what());
    }
}

} // namespace

int main() {
    if (CudaRayCaster::deviceCount() == 0) {
        std::printf("SKIP: no CUDA driver or device\n");
        return 77;
    }
    try {
        const Scene scene;
        BakeSettings s;
        s.cellSize = 10;
        s.budget.mode = BudgetMode::FixedK;
        s.budget.fixedK = 8;
        compareBakes(scene, s, "joint RGBA, 10 px, fixed k 8");
        s.budget.fixedK = 48; // the rate-distortion bake's k_max: 56 iteration vectors, over cuSOLVER's 32
        compareBakes(scene, s, "joint RGBA, 10 px, fixed k 48");
        s.cellSize = 6;
        s.channelMode = ChannelMode::PerChannel;
        s.dropAlpha = true;
        s.budget.mode = BudgetMode::ExplainedVariance;
        s.budget.explainedVariance = 0.99;
        s.budget.maxK = 16;
        compareBakes(scene, s, "per channel, alpha dropped, 6 px, explained variance 0.99");
        s = BakeSettings{};
        s.cellSize = 2; // 16 values: fixed k 20 asks more than a block holds
        s.budget.mode = BudgetMode::FixedK;
        s.budget.fixedK = 20;
        compareBakes(scene, s, "joint RGBA, 2 px, fixed k 20 (every component: the CPU's code)");
        s.budget.fixedK = 12; // small blocks on the device: 12 of 16 components, 4 guard vectors
        compareBakes(scene, s, "joint RGBA, 2 px, fixed k 12");
        cpuFallbackIsExact(scene);
        wholeGpuPath(scene);
        errors(scene);
    } catch (const std::exception& e) {
        std::printf("FAIL: exception: %s\n", e.what());
        return 1;
    }
    if (failures) {
        std::printf("%d failure(s)\n", failures);
        return 1;
    }
    std::printf("all GPU bake tests passed\n");
    return 0;
}
