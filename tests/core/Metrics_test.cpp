#include "eigenpack/core/Metrics.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <random>

using namespace eigenpack;

namespace {

// Opaque-ish random image; premultiplied (rgb <= a).
ImageRGBA randomImage(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    ImageRGBA img(w, h);
    for (size_t p = 0; p < img.pixelCount(); ++p) {
        float a = 0.5f + 0.5f * u(rng);
        for (int c = 0; c < 3; ++c)
            img.rgba[p * 4 + size_t(c)] = a * u(rng);
        img.rgba[p * 4 + 3] = a;
    }
    return img;
}

// A smooth structured image: gradients and a sinusoid, grey (R = G = B).
ImageRGBA structuredImage(int w, int h) {
    ImageRGBA img(w, h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float v = 0.3f + 0.25f * std::sin(0.7f * float(x)) * std::cos(0.45f * float(y)) +
                      0.2f * float(x) / float(w);
            float* p = img.pixel(x, y);
            p[0] = p[1] = p[2] = v;
            p[3] = 1.0f;
        }
    }
    return img;
}

ImageRGBA withNoise(const ImageRGBA& img, float sigma, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.0f, sigma);
    ImageRGBA out = img;
    for (size_t p = 0; p < out.pixelCount(); ++p)
        for (int c = 0; c < 3; ++c)
            out.rgba[p * 4 + size_t(c)] += n(rng);
    return out;
}

// SSIM of one window written out in 2-D straight from Wang et al. (2004), eqs. (13)-(16),
// with the window weights given for every pixel of the window.
double windowSsim(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& w,
                  double covNorm) {
    double ux = 0, uy = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        ux += w[i] * x[i];
        uy += w[i] * y[i];
    }
    double sxx = 0, syy = 0, sxy = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        sxx += w[i] * (x[i] - ux) * (x[i] - ux);
        syy += w[i] * (y[i] - uy) * (y[i] - uy);
        sxy += w[i] * (x[i] - ux) * (y[i] - uy);
    }
    sxx *= covNorm;
    syy *= covNorm;
    sxy *= covNorm;
    const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    return (2 * ux * uy + c1) * (2 * sxy + c2) / ((ux * ux + uy * uy + c1) * (sxx + syy + c2));
}

std::vector<double> gaussian2d() {
    std::vector<double> w(121);
    double sum = 0;
    for (int dy = -5; dy <= 5; ++dy)
        for (int dx = -5; dx <= 5; ++dx) {
            double v = std::exp(-(dx * dx + dy * dy) / (2 * 1.5 * 1.5));
            w[size_t((dy + 5) * 11 + dx + 5)] = v;
            sum += v;
        }
    for (double& v : w)
        v /= sum;
    return w;
}

// Luminance as the metric sees it (float, tested on its own in LuminanceUsesRec709Weights).
std::vector<double> lumOf(const ImageRGBA& img) {
    std::vector<float> y = luminance(img);
    return std::vector<double>(y.begin(), y.end());
}

// Mean over all valid windows of the 2-D per-window SSIM (brute force, no separability).
double bruteForceSsim(const ImageRGBA& a, const ImageRGBA& b, int n, const std::vector<double>& w,
                      double covNorm) {
    const std::vector<double> la = lumOf(a), lb = lumOf(b);
    double sum = 0;
    int count = 0;
    for (int y0 = 0; y0 + n <= a.height; ++y0)
        for (int x0 = 0; x0 + n <= a.width; ++x0) {
            std::vector<double> xa, xb;
            for (int dy = 0; dy < n; ++dy)
                for (int dx = 0; dx < n; ++dx) {
                    size_t p = size_t(y0 + dy) * size_t(a.width) + size_t(x0 + dx);
                    xa.push_back(la[p]);
                    xb.push_back(lb[p]);
                }
            sum += windowSsim(xa, xb, w, covNorm);
            ++count;
        }
    return sum / count;
}

template <class F> std::string errorMessage(F&& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "(no Error thrown)";
}

} // namespace

TEST(Metrics, PsnrOfIdenticalImagesIsInfinite) {
    ImageRGBA a = randomImage(16, 12, 1);
    EXPECT_EQ(mse(a, a), 0.0);
    EXPECT_EQ(psnr(a, a), std::numeric_limits<double>::infinity());
    EXPECT_EQ(psnr(a, a, 1.0, true), std::numeric_limits<double>::infinity());
}

TEST(Metrics, PsnrOfKnownNoiseMatchesFormula) {
    // +-1/8 on every RGB channel with random signs: mse = 1/64 exactly (all values dyadic).
    ImageRGBA a(20, 10), b(20, 10);
    std::mt19937 rng(7);
    for (size_t i = 0; i < a.rgba.size(); ++i) {
        a.rgba[i] = 0.5f;
        b.rgba[i] = (i % 4 == 3) ? 0.5f : 0.5f + ((rng() & 1) ? 0.125f : -0.125f);
    }
    EXPECT_DOUBLE_EQ(mse(a, b), 1.0 / 64.0);
    EXPECT_NEAR(psnr(a, b), 10.0 * std::log10(64.0), 1e-12);
    EXPECT_NEAR(psnr(a, b, 2.0), 10.0 * std::log10(4.0 * 64.0), 1e-12);
    // Alpha identical: including it averages in a zero channel (3/4 of the RGB mse).
    EXPECT_DOUBLE_EQ(mse(a, b, true), 3.0 / 4.0 / 64.0);
    EXPECT_NEAR(psnr(a, b, 1.0, true), 10.0 * std::log10(64.0 * 4.0 / 3.0), 1e-12);
}

TEST(Metrics, MseIsSymmetricAndAlphaCountsOnlyWhenAsked) {
    ImageRGBA a = randomImage(9, 7, 2), b = randomImage(9, 7, 3);
    EXPECT_EQ(mse(a, b), mse(b, a));
    EXPECT_EQ(mse(a, b, true), mse(b, a, true));
    ImageRGBA c = a;
    for (size_t p = 0; p < c.pixelCount(); ++p)
        c.rgba[p * 4 + 3] += 0.25f;
    EXPECT_EQ(mse(a, c), 0.0);
    EXPECT_NEAR(mse(a, c, true), 0.0625 / 4.0, 1e-7);
}

TEST(Metrics, SizeMismatchAndBadParametersThrowNamingTheProblem) {
    ImageRGBA a(12, 12), b(12, 13), tiny(8, 8), empty;
    EXPECT_NE(errorMessage([&] { mse(a, b); }).find("sizes differ (12x12 vs 12x13)"), std::string::npos);
    EXPECT_NE(errorMessage([&] { ssim(a, b); }).find("ssim: image sizes differ"), std::string::npos);
    EXPECT_NE(errorMessage([&] { errorHeatMap(a, b); }).find("errorHeatMap: image sizes differ"),
              std::string::npos);
    EXPECT_NE(errorMessage([&] { mse(empty, empty); }).find("empty image"), std::string::npos);
    EXPECT_NE(errorMessage([&] { psnr(a, a, 0.0); }).find("peak must be > 0"), std::string::npos);
    EXPECT_NE(errorMessage([&] { ssim(a, a, SsimWindow::Gaussian11, -1.0); }).find("dataRange must be > 0"),
              std::string::npos);
    EXPECT_NE(errorMessage([&] { ssim(tiny, tiny); }).find("smaller than the 11x11 window"),
              std::string::npos);
    EXPECT_NO_THROW(ssim(tiny, tiny, SsimWindow::Uniform7));
    ImageRGBA six(6, 9);
    EXPECT_NE(errorMessage([&] { ssim(six, six, SsimWindow::Uniform7); }).find("smaller than the 7x7 window"),
              std::string::npos);
    EXPECT_NE(errorMessage([&] { errorHeatMap(a, a, -1.0f); }).find("maxError must be >= 0"),
              std::string::npos);
    EXPECT_NE(errorMessage([] { summarize({}); }).find("no views"), std::string::npos);
}

TEST(Metrics, LuminanceUsesRec709Weights) {
    ImageRGBA img(3, 1);
    img.pixel(0, 0)[0] = 1.0f;
    img.pixel(1, 0)[1] = 1.0f;
    img.pixel(2, 0)[2] = 1.0f;
    std::vector<float> y = luminance(img);
    ASSERT_EQ(y.size(), 3u);
    EXPECT_FLOAT_EQ(y[0], 0.2126f);
    EXPECT_FLOAT_EQ(y[1], 0.7152f);
    EXPECT_FLOAT_EQ(y[2], 0.0722f);
}

TEST(Metrics, SsimOfAnImageWithItselfIsOne) {
    ImageRGBA a = randomImage(23, 17, 4);
    EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
    EXPECT_NEAR(ssim(a, a, SsimWindow::Uniform7), 1.0, 1e-12);
    ImageRGBA flat(12, 12); // zero variance, zero mean: the constants keep it at 1
    EXPECT_NEAR(ssim(flat, flat), 1.0, 1e-12);
}

TEST(Metrics, SsimIsSymmetric) {
    ImageRGBA a = structuredImage(30, 25), b = withNoise(a, 0.05f, 5);
    EXPECT_NEAR(ssim(a, b), ssim(b, a), 1e-14);
    EXPECT_NEAR(ssim(a, b, SsimWindow::Uniform7), ssim(b, a, SsimWindow::Uniform7), 1e-14);
}

TEST(Metrics, SsimDecreasesWithNoise) {
    ImageRGBA a = structuredImage(40, 40);
    for (SsimWindow w : {SsimWindow::Gaussian11, SsimWindow::Uniform7}) {
        double previous = ssim(a, a, w);
        for (float sigma : {0.01f, 0.03f, 0.1f, 0.3f}) {
            double s = ssim(a, withNoise(a, sigma, 6), w);
            EXPECT_LT(s, previous) << "sigma " << sigma;
            previous = s;
        }
        EXPECT_LT(previous, 0.5);
    }
}

TEST(Metrics, SsimSeesBrightnessShiftAndContrastChange) {
    ImageRGBA a = structuredImage(32, 32);
    ImageRGBA brighter = a, flatter = a;
    for (size_t p = 0; p < a.pixelCount(); ++p)
        for (size_t c = 0; c < 3; ++c) {
            brighter.rgba[p * 4 + c] += 0.2f;
            flatter.rgba[p * 4 + c] = 0.5f + 0.3f * (a.rgba[p * 4 + c] - 0.5f);
        }
    EXPECT_LT(ssim(a, brighter), 0.99);
    EXPECT_LT(ssim(a, flatter), 0.99);
    // ...but a pure brightness shift keeps structure and contrast terms at 1: still fairly high.
    EXPECT_GT(ssim(a, brighter), 0.5);
}

TEST(Metrics, Uniform7AndGaussian11DifferOnStructuredImages) {
    ImageRGBA a = structuredImage(40, 36), b = withNoise(a, 0.05f, 8);
    EXPECT_GT(std::abs(ssim(a, b) - ssim(a, b, SsimWindow::Uniform7)), 1e-3);
}

TEST(Metrics, SsimOnOneGaussianWindowEqualsTheClosedForm) {
    ImageRGBA a = randomImage(11, 11, 9), b = withNoise(a, 0.1f, 10);
    double expected = windowSsim(lumOf(a), lumOf(b), gaussian2d(), 1.0);
    EXPECT_NEAR(ssim(a, b), expected, 1e-12);
    EXPECT_LT(expected, 0.99);
}

TEST(Metrics, SsimOnOneUniformWindowUsesTheSampleCovariance) {
    ImageRGBA a = randomImage(7, 7, 11), b = withNoise(a, 0.1f, 12);
    std::vector<double> w(49, 1.0 / 49.0);
    double expected = windowSsim(lumOf(a), lumOf(b), w, 49.0 / 48.0);
    EXPECT_NEAR(ssim(a, b, SsimWindow::Uniform7), expected, 1e-12);
    EXPECT_GT(std::abs(expected - windowSsim(lumOf(a), lumOf(b), w, 1.0)), 1e-6);
}

TEST(Metrics, SeparableSsimEqualsBruteForceOverAllValidWindows) {
    ImageRGBA a = structuredImage(19, 14), b = withNoise(a, 0.07f, 13);
    EXPECT_NEAR(ssim(a, b), bruteForceSsim(a, b, 11, gaussian2d(), 1.0), 1e-12);
    std::vector<double> u(49, 1.0 / 49.0);
    EXPECT_NEAR(ssim(a, b, SsimWindow::Uniform7), bruteForceSsim(a, b, 7, u, 49.0 / 48.0), 1e-12);
}

TEST(Metrics, SsimDataRangeScalesTheConstants) {
    // Scaling both images by s and the data range by s leaves SSIM unchanged.
    ImageRGBA a = structuredImage(20, 20), b = withNoise(a, 0.05f, 14);
    ImageRGBA a2 = a, b2 = b;
    for (float& v : a2.rgba)
        v *= 4.0f;
    for (float& v : b2.rgba)
        v *= 4.0f;
    EXPECT_NEAR(ssim(a2, b2, SsimWindow::Gaussian11, 4.0), ssim(a, b), 1e-9);
    EXPECT_GT(std::abs(ssim(a2, b2) - ssim(a, b)), 1e-6);
}

TEST(Metrics, MeasureViewCombinesTheMetrics) {
    ImageRGBA a = structuredImage(16, 16), b = withNoise(a, 0.05f, 15);
    ViewMetrics m = measureView(a, b);
    EXPECT_DOUBLE_EQ(m.mse, mse(a, b));
    EXPECT_DOUBLE_EQ(m.psnr, psnr(a, b));
    EXPECT_DOUBLE_EQ(m.ssim, ssim(a, b));
    EXPECT_DOUBLE_EQ(m.ssimUniform7, ssim(a, b, SsimWindow::Uniform7));
}

TEST(Metrics, SummarizePicksWorstAndMeans) {
    std::vector<ViewMetrics> v = {
        {30.0, 0.90, 0.91, 1e-3},
        {20.0, 0.95, 0.80, 1e-2},
        {40.0, 0.70, 0.85, 1e-4},
    };
    SetMetrics s = summarize(v);
    ASSERT_EQ(s.views.size(), 3u);
    EXPECT_EQ(s.views[1].psnr, 20.0);
    EXPECT_DOUBLE_EQ(s.psnrMean, 30.0);
    EXPECT_EQ(s.psnrWorst, 20.0);
    EXPECT_EQ(s.worstPsnrView, 1);
    EXPECT_DOUBLE_EQ(s.ssimMean, (0.90 + 0.95 + 0.70) / 3);
    EXPECT_EQ(s.ssimWorst, 0.70);
    EXPECT_EQ(s.worstSsimView, 2);
    EXPECT_DOUBLE_EQ(s.ssimUniform7Mean, (0.91 + 0.80 + 0.85) / 3);
    EXPECT_EQ(s.ssimUniform7Worst, 0.80);
    EXPECT_NEAR(s.psnrOverall, 10.0 * std::log10(3.0 / (1e-3 + 1e-2 + 1e-4)), 1e-12);
}

TEST(Metrics, SummarizeOfIdenticalViewsIsInfinite) {
    SetMetrics s = summarize({{std::numeric_limits<double>::infinity(), 1.0, 1.0, 0.0}});
    EXPECT_EQ(s.psnrOverall, std::numeric_limits<double>::infinity());
    EXPECT_EQ(s.worstPsnrView, 0);
    EXPECT_EQ(s.worstSsimView, 0);
}

TEST(Metrics, HeatRampIsOrderedDarkToBright) {
    double previous = -1;
    for (int i = 0; i <= 20; ++i) {
        std::array<float, 3> c = heatRamp(float(i) / 20.0f);
        double y = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        EXPECT_GT(y, previous) << i;
        previous = y;
        for (float v : c) {
            EXPECT_GE(v, 0.0f);
            EXPECT_LE(v, 1.0f);
        }
    }
    EXPECT_EQ(heatRamp(-1.0f), heatRamp(0.0f));
    EXPECT_EQ(heatRamp(5.0f), heatRamp(1.0f));
    EXPECT_EQ(heatRamp(std::nanf("")), heatRamp(0.0f));
}

TEST(Metrics, HeatMapOfZeroErrorIsTheRampsFirstColour) {
    ImageRGBA a = randomImage(13, 9, 16);
    ImageRGBA map = errorHeatMap(a, a);
    ASSERT_EQ(map.width, 13);
    ASSERT_EQ(map.height, 9);
    std::array<float, 3> c0 = heatRamp(0.0f);
    for (size_t p = 0; p < map.pixelCount(); ++p) {
        EXPECT_EQ(map.rgba[p * 4 + 0], c0[0]);
        EXPECT_EQ(map.rgba[p * 4 + 1], c0[1]);
        EXPECT_EQ(map.rgba[p * 4 + 2], c0[2]);
        EXPECT_EQ(map.rgba[p * 4 + 3], 1.0f);
    }
}

TEST(Metrics, HeatMapScalesByMaxErrorOrThe99thPercentile) {
    // 100 x 1 image, error of pixel i = i / 100 on the red channel.
    ImageRGBA a(100, 1), b(100, 1);
    for (int i = 0; i < 100; ++i)
        b.pixel(i, 0)[0] = float(i) / 100.0f;
    auto colourAt = [](const ImageRGBA& m, int x) {
        const float* p = m.pixel(x, 0);
        return std::array<float, 3>{p[0], p[1], p[2]};
    };
    ImageRGBA fixed = errorHeatMap(a, b, 0.5f);
    EXPECT_EQ(colourAt(fixed, 0), heatRamp(0.0f));
    EXPECT_EQ(colourAt(fixed, 25), heatRamp(0.5f));
    EXPECT_EQ(colourAt(fixed, 50), heatRamp(1.0f));
    EXPECT_EQ(colourAt(fixed, 99), heatRamp(1.0f));
    // Auto: nearest-rank 99th percentile of 0.00..0.99 is element floor(0.99 * 99) = 98.
    ImageRGBA automatic = errorHeatMap(a, b);
    EXPECT_EQ(colourAt(automatic, 98), heatRamp(1.0f));
    EXPECT_EQ(colourAt(automatic, 49), heatRamp(0.49f / 0.98f));
    // Sparse error: percentile is 0, so the maximum scales the ramp and the pixel still shows.
    ImageRGBA c(100, 1), d(100, 1);
    d.pixel(3, 0)[1] = 0.2f;
    ImageRGBA sparse = errorHeatMap(c, d);
    EXPECT_EQ(colourAt(sparse, 3), heatRamp(1.0f));
    EXPECT_EQ(colourAt(sparse, 4), heatRamp(0.0f));
}
