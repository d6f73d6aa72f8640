// PlayerApp::runQuality (--quality DIR): the GPU path's quality on every Nth stored view, against
// the stored renders and against the CPU float reference (PackModel + reconstructFromScores), so
// the cost of a texture format (fp16 / snorm8) and of the RGBA8 target is measured apart from the
// pack's own error. PSNR over RGB, linear premultiplied, peak 1 (the comparison's convention);
// the stored renders are read from their PNGs (sRGB, straight alpha, 8 bit), which caps it near 50 dB.
#include "PlayerApp.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackReader.h"

#include <cmath>
#include <cstdio>
#include <stb_image.h>

namespace eigenpack::desktop {

namespace {

float srgbToLinear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

double psnr(double sumSquared, size_t count) {
    const double mse = sumSquared / double(count);
    return mse > 0 ? 10.0 * std::log10(1.0 / mse) : 99.0;
}

} // namespace

int PlayerApp::runQuality() {
    const PackModel model = readPack(mOptions.pack);
    double glVsStored = 0, floatVsStored = 0, glVsFloat = 0;
    size_t count = 0;
    int views = 0;
    ImageRGBA ref;
    for (int v = 0; v < mPack.viewCount(); v += mOptions.qualityEvery) {
        char name[32];
        std::snprintf(name, sizeof(name), "view_%04d.png", v);
        const std::filesystem::path file = mOptions.quality / name;
        int w = 0, h = 0, n = 0;
        unsigned char* px = stbi_load(file.string().c_str(), &w, &h, &n, 4);
        if (!px) throw Error(file, "cannot read the stored render");
        if (w != mLayout.imageWidth || h != mLayout.imageHeight) {
            stbi_image_free(px);
            throw Error(file, "the stored render's size differs from the pack's");
        }
        mPack.decodeScores(v, mScores);
        mLayout.fillCoefficients(mScores, mCoefficients);
        mGpu->uploadCoefficients(mCoefficients);
        mGpu->reconstruct(mHud.path);
        const std::vector<uint8_t> gpu = mGpu->readOutput();
        reconstructFromScores(model, mScores, ref);
        for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
            const float a = float(px[i * 4 + 3]) / 255.0f;
            for (size_t c = 0; c < 3; ++c) {
                const double stored = double(srgbToLinear(float(px[i * 4 + c]) / 255.0f) * a);
                const double g = double(gpu[i * 4 + c]) / 255.0;
                const double f = double(std::clamp(ref.rgba[i * 4 + c], 0.0f, 1.0f));
                glVsStored += (g - stored) * (g - stored);
                floatVsStored += (f - stored) * (f - stored);
                glVsFloat += (g - f) * (g - f);
            }
        }
        count += size_t(w) * size_t(h) * 3;
        stbi_image_free(px);
        ++views;
    }
    std::printf(
        "{\"pack\": \"%s\", \"format\": \"%s\", \"views\": %d, \"psnrGpuVsStored\": %.3f, "
        "\"psnrFloatVsStored\": %.3f, \"psnrGpuVsFloat\": %.3f, \"gpuBytes\": %zu, \"fileBytes\": %zu}\n",
        mOptions.pack.string().c_str(), mFigures.format, views, psnr(glVsStored, count),
        psnr(floatVsStored, count), psnr(glVsFloat, count), mGpu->gpuBytes(), mPack.fileBytes());
    return 0;
}

} // namespace eigenpack::desktop
