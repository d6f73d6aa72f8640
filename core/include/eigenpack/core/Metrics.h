// Image quality metrics between a reference view and its reconstruction: MSE, PSNR, SSIM, and an
// error heat map for display. Pure functions; no state, no ownership beyond the returned values.
//
// Images are premultiplied RGBA float (Image.h), nominally in [0, 1]. Unless stated otherwise the
// metrics work on RGB composited over black, which for premultiplied pixels is simply the stored
// RGB. Values are used as given: nothing is clamped to [0, 1] first. Every function throws
// eigenpack::Error when the two images differ in size or are empty.
#pragma once

#include "eigenpack/player/Image.h"

#include <array>
#include <span>
#include <vector>

namespace eigenpack {

// Mean squared error over all pixels and the RGB channels (RGBA when includeAlpha), i.e. the sum of
// squared channel differences divided by pixelCount * channels. Symmetric in ref and test.
double mse(const ImageRGBA& ref, const ImageRGBA& test, bool includeAlpha = false);

// Peak signal-to-noise ratio in dB: 10 log10(peak^2 / mse). +infinity when the images are
// identical (mse == 0). No clamping of the inputs. Throws Error for peak <= 0.
double psnr(const ImageRGBA& ref, const ImageRGBA& test, double peak = 1.0, bool includeAlpha = false);

enum class SsimWindow {
    // Wang et al. 2004 ("Image quality assessment: from error visibility to structural
    // similarity"): 11x11 Gaussian, sigma 1.5, normalised to sum 1; weighted population
    // (co)variances; K1 0.01, K2 0.03; the SSIM map is averaged over the valid region only (pixels
    // whose whole window lies inside the image, i.e. cropped by 5 px), without the later
    // automatic downsampling of ssim.m. Equals skimage structural_similarity(gaussian_weights=True,
    // sigma=1.5, use_sample_covariance=False). Needs images of at least 11x11.
    Gaussian11,
    // scikit-image's default structural_similarity: 7x7 uniform window, sample (co)variances
    // (factor N/(N-1), N = 49), same K1, K2; the map is averaged over the image cropped by 3 px
    // (skimage's crop by (win-1)/2). Needs images of at least 7x7.
    Uniform7,
};

// Mean SSIM on the luminance (see luminance()) of the premultiplied RGB. dataRange is L in
// C1 = (K1 L)^2, C2 = (K2 L)^2. Luminance rather than per-channel SSIM because the views are
// judged as grey-level structure by the eye and that is how the thesis reports SSIM. Symmetric;
// 1 for identical images. Throws Error for too small images or dataRange <= 0.
double ssim(const ImageRGBA& ref, const ImageRGBA& test, SsimWindow window = SsimWindow::Gaussian11,
            double dataRange = 1.0);

// Rec. 709 / sRGB-primaries relative luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of the stored
// (premultiplied, i.e. composited over black) RGB, one float per pixel, row-major. Applied to the
// values as stored (no linearisation: the renderer's output is treated as linear).
std::vector<float> luminance(const ImageRGBA& image);

// Metrics of one view; ssim is the Gaussian11 (Wang) variant, ssimUniform7 the skimage default.
struct ViewMetrics {
    double psnr = 0;         // dB, peak 1, RGB
    double ssim = 0;         // SsimWindow::Gaussian11
    double ssimUniform7 = 0; // SsimWindow::Uniform7
    double mse = 0;          // RGB
};

// Which SSIMs measureView computes (the others read 0): the comparison tables report only Wang's,
// the studio's live sweeps only PSNR, and SSIM costs far more than MSE.
enum class SsimSet { None, Gaussian11, Both };

// All metrics of one view with the defaults above (psnr peak 1, ssim data range 1).
ViewMetrics measureView(const ImageRGBA& ref, const ImageRGBA& test, SsimSet ssims = SsimSet::Both);

// THE set PSNR of every figure over a view set (docs/metrics.md): 10 log10(1 / the mean of the
// views' RGB MSE), peak 1 -- the PSNR of the whole set taken as one image (views of equal size).
// +infinity when every view is exact. Throws Error when viewMse is empty.
double setPsnr(std::span<const double> viewMse);

// Summary over a view set. Means are arithmetic means of the per-view values (psnrMean is +inf as
// soon as one view is identical; use psnrOverall for a robust figure). Worst = minimum; the worst
// view indices refer to views[] (first one on ties; worstSsimView uses the Gaussian11 ssim).
struct SetMetrics {
    std::vector<ViewMetrics> views;
    double psnrMean = 0, psnrWorst = 0;
    double ssimMean = 0, ssimWorst = 0;
    double ssimUniform7Mean = 0, ssimUniform7Worst = 0;
    int worstPsnrView = -1, worstSsimView = -1;
    // setPsnr over the views: the set PSNR that info, eval, report, compare and the studio show.
    double psnrOverall = 0;
};

// Throws Error when views is empty.
SetMetrics summarize(std::vector<ViewMetrics> views);

// Colour ramp of the heat map, t in [0, 1] (clamped): piecewise linear through five key colours
// sampled from viridis (dark violet at 0, yellow at 1); perceptually ordered and colour-blind safe.
std::array<float, 3> heatRamp(float t);

// Per-pixel error image for display: e = |ref.rgb - test.rgb| (Euclidean length of the RGB
// difference), mapped through heatRamp(e / maxError); alpha 1 (opaque, so premultiplied = straight).
// maxError 0 = automatic: the 99th percentile of e (or the maximum when that percentile is 0, so
// sparse errors still show). Zero error maps to heatRamp(0). Throws Error for maxError < 0.
ImageRGBA errorHeatMap(const ImageRGBA& ref, const ImageRGBA& test, float maxError = 0);

} // namespace eigenpack
