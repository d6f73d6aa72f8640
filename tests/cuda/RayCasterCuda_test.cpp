// The CUDA ray caster against the CPU one, as a plain executable (the GPU machine may lack
// GoogleTest): exit 0 on success, 1 on any failure, 77 (CTest's SKIP_RETURN_CODE) when there
// is no CUDA device. Prints one line per case with the measured differences.
//
// Tolerance (per image set, premultiplied RGBA values in [0, 1]):
//   - PSNR of the GPU images against the CPU images >= 60 dB (mean squared difference <= 1e-6);
//   - at least 99.9 % of the values within 1/1024 of the CPU's;
//   - every value within 0.1 (a ray's colour can move by one LUT entry or, with early
//     termination, by the one sample the CPU took or skipped past alpha 0.995);
//   - samples taken within 0.5 % of the CPU's count (the CPU marching with the same marchRay:
//     RenderSettings::referenceMarch), rays that hit the box equal.
// Exact invariants, as on the CPU: empty-space skipping on or off gives bit-identical GPU
// images, a band of rows is bit-identical to those rows of the whole render, and batches of
// any size give the same images.
#include "PlainTest.h"
#include "eigenpack/cuda/CudaRayCaster.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/Phantom.h"
#include "eigenpack/renderer/RayCaster.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace eigenpack;

namespace {

using test::expect;
using test::failures;

std::vector<Camera> cameras(const Volume& volume, Projection projection) {
    std::vector<Camera> out;
    for (int i = 0; i < 7; ++i)
        out.push_back(
            orbitCamera(float(i) * 51.0f, -60.0f + float(i) * 20.0f, volume.boundingRadius(), projection));
    return out;
}

struct Difference {
    double mse = 0, maxAbs = 0, withinShare = 0;
};

Difference compare(const std::vector<ImageRGBA>& a, const std::vector<ImageRGBA>& b) {
    Difference d;
    double sum = 0;
    size_t n = 0, within = 0;
    for (size_t i = 0; i < a.size(); ++i)
        for (size_t j = 0; j < a[i].rgba.size(); ++j) {
            const double e = std::abs(double(a[i].rgba[j]) - double(b[i].rgba[j]));
            sum += e * e;
            d.maxAbs = std::max(d.maxAbs, e);
            within += e <= 1.0 / 1024.0 ? 1 : 0;
            ++n;
        }
    d.mse = n ? sum / double(n) : 0;
    d.withinShare = n ? double(within) / double(n) : 1;
    return d;
}

bool identical(const std::vector<ImageRGBA>& a, const std::vector<ImageRGBA>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i].width != b[i].width || a[i].height != b[i].height || a[i].rgba != b[i].rgba) return false;
    return true;
}

void gpuMatchesCpu(const Volume& volume, const TransferFunction& tf, const RenderSettings& settings,
                   Projection projection, const std::string& label) {
    constexpr int kW = 160, kH = 120;
    // The CPU marches with marchRay, the code the kernel runs (its own vectorised loop gives the
    // same images bit for bit, tests/renderer/RayCaster_test.cpp, from a few more samples).
    RenderSettings reference = settings;
    reference.referenceMarch = true;
    const RayCaster cpu(volume, tf, reference);
    CudaRayCaster gpu(cpu, 3); // batches of 3: 7 views take three launches
    const std::vector<Camera> cams = cameras(volume, projection);
    std::vector<ImageRGBA> want;
    RenderStats cpuTotal;
    for (const Camera& c : cams) {
        RenderStats s;
        want.push_back(cpu.render(c, kW, kH, &s));
        cpuTotal.rays += s.rays;
        cpuTotal.samples += s.samples;
    }
    std::vector<ImageRGBA> got;
    CudaRenderStats gs;
    gpu.renderRows(cams, kW, kH, 0, kH, got, &gs);
    const Difference d = compare(got, want);
    const double psnr = d.mse > 0 ? 10.0 * std::log10(1.0 / d.mse) : 999.0;
    const double sampleRatio = cpuTotal.samples ? double(gs.samples) / double(cpuTotal.samples) : 1.0;
    std::printf(
        "%-34s psnr %7.2f dB  max |d| %.3g  within 1/1024 %.5f  samples gpu/cpu %.5f  rays %llu/%llu  "
        "launches %d\n",
        label.c_str(), psnr, d.maxAbs, d.withinShare, sampleRatio, (unsigned long long)gs.rays,
        (unsigned long long)cpuTotal.rays, gs.launches);
    expect(psnr >= 60.0, label + ": PSNR against the CPU " + std::to_string(psnr) + " dB < 60");
    expect(d.withinShare >= 0.999,
           label + ": only " + std::to_string(d.withinShare) + " of values within 1/1024");
    expect(d.maxAbs <= 0.1, label + ": a value differs by " + std::to_string(d.maxAbs));
    expect(std::abs(sampleRatio - 1.0) <= 0.005,
           label + ": samples gpu / cpu " + std::to_string(sampleRatio));
    expect(gs.rays == cpuTotal.rays, label + ": rays that hit the box differ");
    expect(gs.launches == 3,
           label + ": " + std::to_string(gs.launches) + " launches for 7 views in batches of 3");

    // Skipping off: bit-identical on the GPU too (skipped bricks add exactly nothing).
    RenderSettings noSkip = settings;
    noSkip.emptySpaceSkipping = false;
    const RayCaster cpuNoSkip(volume, tf, noSkip);
    CudaRayCaster gpuNoSkip(cpuNoSkip);
    std::vector<ImageRGBA> plain;
    CudaRenderStats ps;
    gpuNoSkip.renderRows(cams, kW, kH, 0, kH, plain, &ps);
    expect(identical(plain, got), label + ": skipping on / off differ on the GPU");
    if (settings.emptySpaceSkipping)
        std::printf("%-34s skipping saves %.1f %% of the samples on the GPU\n", "",
                    100.0 * (1.0 - double(gs.samples) / double(std::max<uint64_t>(1, ps.samples))));

    // A band is those rows of the whole render; one batch of all views gives the same images.
    std::vector<ImageRGBA> band;
    gpu.renderRows(cams, kW, kH, 37, 23, band);
    bool rowsMatch = true;
    for (size_t v = 0; v < cams.size(); ++v)
        for (int y = 0; y < 23; ++y)
            rowsMatch = rowsMatch && std::equal(band[v].pixel(0, y), band[v].pixel(0, y) + kW * 4,
                                                got[v].pixel(0, 37 + y));
    expect(rowsMatch, label + ": a band differs from those rows of the whole render");
    CudaRayCaster oneBatch(cpu);
    std::vector<ImageRGBA> all;
    oneBatch.renderRows(cams, kW, kH, 0, kH, all);
    expect(identical(all, got), label + ": the batch size changes the images");
}

} // namespace

int main() {
    if (CudaRayCaster::deviceCount() == 0) {
        std::printf("no CUDA device: skipped\n");
        return 77;
    }
    std::printf("device: %s\n", CudaRayCaster::deviceName().c_str());
    try {
        const Volume phantom = sheppLoganPhantom(96, 2);
        for (TfPreset preset : {TfPreset::CtSkin, TfPreset::CtBone, TfPreset::Ramp}) {
            const TransferFunction tf = TransferFunction::preset(preset);
            RenderSettings s;
            gpuMatchesCpu(phantom, tf, s, Projection::Perspective, std::string(toString(preset)) + " plain");
            s.shading = true;
            gpuMatchesCpu(phantom, tf, s, Projection::Perspective, std::string(toString(preset)) + " shaded");
            s.jitter = true;
            s.stepVoxels = 0.7f;
            gpuMatchesCpu(phantom, tf, s, Projection::Orthographic,
                          std::string(toString(preset)) + " shaded jitter ortho");
            s.earlyTermination = false;
            s.brickSize = 4;
            gpuMatchesCpu(phantom, tf, s, Projection::Perspective,
                          std::string(toString(preset)) + " no early termination b4");
        }
        // An anisotropic volume with non-unit spacing (toVoxel differs per axis).
        Volume slab = sheppLoganPhantom(40, 1);
        slab.spacing[2] = 2.5f;
        RenderSettings s;
        s.shading = true;
        gpuMatchesCpu(slab, TransferFunction::preset(TfPreset::CtBone), s, Projection::Perspective,
                      "anisotropic spacing");
    } catch (const std::exception& e) {
        std::printf("FAIL: %s\n", e.what());
        return 1;
    }
    if (failures)
        std::printf("%d failure(s)\n", failures);
    else
        std::printf("all CUDA ray-caster checks passed\n");
    return failures ? 1 : 0;
}
