#include "eigenpack/Metrics.h"

#include "eigenpack/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace eigenpack {
namespace {

void checkSameSize(const ImageRGBA& ref, const ImageRGBA& test, const char* what) {
    if (ref.empty() || test.empty()) {
        throw Error(std::string(what).append(": empty image"));
    }
    if (ref.width != test.width || ref.height != test.height) {
        std::string message(what);
        message.append(": image sizes differ (")
            .append(std::to_string(ref.width))
            .append("x")
            .append(std::to_string(ref.height))
            .append(" vs ")
            .append(std::to_string(test.width))
            .append("x")
            .append(std::to_string(test.height))
            .append(")");
        throw Error(message);
    }
}

// 1-D window weights, summing to 1. The 2-D SSIM window is their outer product, so filtering
// separably (rows, then columns) gives exactly the 2-D weighted sums of Wang et al., eq. (14).
std::vector<double> windowWeights(SsimWindow window) {
    if (window == SsimWindow::Uniform7) {
        return std::vector<double>(7, 1.0 / 7.0);
    }
    // 11 taps, sigma 1.5: radius int(3.5 * 1.5 + 0.5) = 5, as scipy.ndimage builds it for
    // skimage (truncate 3.5) and as MATLAB fspecial('gaussian', 11, 1.5) does for Wang's code.
    constexpr double kSigma = 1.5;
    constexpr int kRadius = 5;
    std::vector<double> weights(2 * kRadius + 1);
    double sum = 0;
    for (int i = -kRadius; i <= kRadius; ++i) {
        double w = std::exp(-0.5 * double(i) * double(i) / (kSigma * kSigma));
        weights[size_t(i + kRadius)] = w;
        sum += w;
    }
    for (double& w : weights) {
        w /= sum;
    }
    return weights;
}

// Weighted sums of `field` over every window that lies wholly inside the image ("valid"
// filtering). Output is (width - n + 1) x (height - n + 1), row-major; output (i, j) is the window
// centred on pixel (i + r, j + r). The SSIM mean only visits these centres, so no border rule is
// needed, and skimage's reflect padding never enters its cropped mean either.
std::vector<double> filterValid(const std::vector<double>& field, int width, int height,
                                const std::vector<double>& weights) {
    const int n = int(weights.size());
    const int outW = width - n + 1;
    const int outH = height - n + 1;
    std::vector<double> rows(size_t(outW) * size_t(height));
    for (int y = 0; y < height; ++y) {
        const double* in = field.data() + size_t(y) * size_t(width);
        double* out = rows.data() + size_t(y) * size_t(outW);
        for (int x = 0; x < outW; ++x) {
            double s = 0;
            for (int k = 0; k < n; ++k) {
                s += weights[size_t(k)] * in[x + k];
            }
            out[x] = s;
        }
    }
    std::vector<double> result(size_t(outW) * size_t(outH), 0.0);
    for (int y = 0; y < outH; ++y) {
        double* out = result.data() + size_t(y) * size_t(outW);
        for (int k = 0; k < n; ++k) {
            const double w = weights[size_t(k)];
            const double* in = rows.data() + size_t(y + k) * size_t(outW);
            for (int x = 0; x < outW; ++x) {
                out[x] += w * in[x];
            }
        }
    }
    return result;
}

// viridis (matplotlib, van der Walt & Smith) sampled at 0, 1/4, 1/2, 3/4, 1.
constexpr std::array<std::array<float, 3>, 5> kViridisStops = {{
    {0.267004f, 0.004874f, 0.329415f},
    {0.229739f, 0.322361f, 0.545706f},
    {0.127568f, 0.566949f, 0.550556f},
    {0.369214f, 0.788888f, 0.382914f},
    {0.993248f, 0.906157f, 0.143936f},
}};

} // namespace

double mse(const ImageRGBA& ref, const ImageRGBA& test, bool includeAlpha) {
    checkSameSize(ref, test, "mse");
    const int channels = includeAlpha ? 4 : 3;
    double sum = 0;
    const size_t n = ref.pixelCount();
    for (size_t p = 0; p < n; ++p) {
        for (int c = 0; c < channels; ++c) {
            double d = double(ref.rgba[p * 4 + size_t(c)]) - double(test.rgba[p * 4 + size_t(c)]);
            sum += d * d;
        }
    }
    return sum / (double(n) * channels);
}

double psnr(const ImageRGBA& ref, const ImageRGBA& test, double peak, bool includeAlpha) {
    if (!(peak > 0)) {
        throw Error("psnr: peak must be > 0, got " + std::to_string(peak));
    }
    double e = mse(ref, test, includeAlpha);
    if (e == 0) {
        return std::numeric_limits<double>::infinity();
    }
    return 10.0 * std::log10(peak * peak / e);
}

std::vector<float> luminance(const ImageRGBA& image) {
    std::vector<float> y(image.pixelCount());
    for (size_t p = 0; p < y.size(); ++p) {
        const float* px = image.rgba.data() + p * 4;
        y[p] = 0.2126f * px[0] + 0.7152f * px[1] + 0.0722f * px[2];
    }
    return y;
}

double ssim(const ImageRGBA& ref, const ImageRGBA& test, SsimWindow window, double dataRange) {
    checkSameSize(ref, test, "ssim");
    if (!(dataRange > 0)) {
        throw Error("ssim: dataRange must be > 0, got " + std::to_string(dataRange));
    }
    const std::vector<double> weights = windowWeights(window);
    const int n = int(weights.size());
    if (ref.width < n || ref.height < n) {
        throw Error("ssim: image " + std::to_string(ref.width) + "x" + std::to_string(ref.height) +
                    " is smaller than the " + std::to_string(n) + "x" + std::to_string(n) + " window");
    }
    const int w = ref.width;
    const int h = ref.height;
    const std::vector<float> yRef = luminance(ref);
    const std::vector<float> yTest = luminance(test);
    const size_t count = yRef.size();
    std::vector<double> a(count), b(count), aa(count), bb(count), ab(count);
    for (size_t p = 0; p < count; ++p) {
        a[p] = yRef[p];
        b[p] = yTest[p];
        aa[p] = a[p] * a[p];
        bb[p] = b[p] * b[p];
        ab[p] = a[p] * b[p];
    }
    const std::vector<double> muA = filterValid(a, w, h, weights);
    const std::vector<double> muB = filterValid(b, w, h, weights);
    const std::vector<double> mAA = filterValid(aa, w, h, weights);
    const std::vector<double> mBB = filterValid(bb, w, h, weights);
    const std::vector<double> mAB = filterValid(ab, w, h, weights);

    // Uniform7 follows skimage's default sample covariance (N / (N - 1)); the Gaussian variant is
    // Wang's weighted population (co)variance, eq. (15)-(16).
    const double covNorm = window == SsimWindow::Uniform7 ? double(n * n) / double(n * n - 1) : 1.0;
    const double c1 = (0.01 * dataRange) * (0.01 * dataRange);
    const double c2 = (0.03 * dataRange) * (0.03 * dataRange);
    double sum = 0;
    for (size_t i = 0; i < muA.size(); ++i) {
        const double ux = muA[i], uy = muB[i];
        const double vx = covNorm * (mAA[i] - ux * ux);
        const double vy = covNorm * (mBB[i] - uy * uy);
        const double vxy = covNorm * (mAB[i] - ux * uy);
        // Eq. (13): ((2 ux uy + C1)(2 sxy + C2)) / ((ux^2 + uy^2 + C1)(sx^2 + sy^2 + C2)).
        sum += ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
    }
    return sum / double(muA.size());
}

ViewMetrics measureView(const ImageRGBA& ref, const ImageRGBA& test) {
    ViewMetrics m;
    m.mse = mse(ref, test);
    m.psnr = m.mse == 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(1.0 / m.mse);
    m.ssim = ssim(ref, test, SsimWindow::Gaussian11);
    m.ssimUniform7 = ssim(ref, test, SsimWindow::Uniform7);
    return m;
}

SetMetrics summarize(std::vector<ViewMetrics> views) {
    if (views.empty()) {
        throw Error("summarize: no views");
    }
    SetMetrics s;
    s.views = std::move(views);
    const double n = double(s.views.size());
    double psnrSum = 0, ssimSum = 0, ssim7Sum = 0, mseSum = 0;
    s.psnrWorst = s.ssimWorst = s.ssimUniform7Worst = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < s.views.size(); ++i) {
        const ViewMetrics& v = s.views[i];
        psnrSum += v.psnr;
        ssimSum += v.ssim;
        ssim7Sum += v.ssimUniform7;
        mseSum += v.mse;
        if (s.worstPsnrView < 0 || v.psnr < s.psnrWorst) {
            s.psnrWorst = v.psnr;
            s.worstPsnrView = int(i);
        }
        if (s.worstSsimView < 0 || v.ssim < s.ssimWorst) {
            s.ssimWorst = v.ssim;
            s.worstSsimView = int(i);
        }
        s.ssimUniform7Worst = std::min(s.ssimUniform7Worst, v.ssimUniform7);
    }
    s.psnrMean = psnrSum / n;
    s.ssimMean = ssimSum / n;
    s.ssimUniform7Mean = ssim7Sum / n;
    const double meanMse = mseSum / n;
    s.psnrOverall = meanMse == 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(1.0 / meanMse);
    return s;
}

std::array<float, 3> heatRamp(float t) {
    if (!(t > 0)) { // also catches NaN
        return kViridisStops[0];
    }
    if (t >= 1) {
        return kViridisStops[4];
    }
    const float s = t * 4.0f;
    const int i = std::min(int(s), 3);
    const float f = s - float(i);
    std::array<float, 3> c{};
    for (int k = 0; k < 3; ++k) {
        c[size_t(k)] =
            kViridisStops[size_t(i)][size_t(k)] * (1 - f) + kViridisStops[size_t(i) + 1][size_t(k)] * f;
    }
    return c;
}

ImageRGBA errorHeatMap(const ImageRGBA& ref, const ImageRGBA& test, float maxError) {
    checkSameSize(ref, test, "errorHeatMap");
    if (!(maxError >= 0)) {
        throw Error("errorHeatMap: maxError must be >= 0 (0 = automatic), got " + std::to_string(maxError));
    }
    const size_t n = ref.pixelCount();
    std::vector<float> error(n);
    for (size_t p = 0; p < n; ++p) {
        double s = 0;
        for (size_t c = 0; c < 3; ++c) {
            double d = double(ref.rgba[p * 4 + c]) - double(test.rgba[p * 4 + c]);
            s += d * d;
        }
        error[p] = float(std::sqrt(s));
    }
    float scale = maxError;
    if (scale == 0) {
        // Nearest-rank 99th percentile: robust to a few outliers that would wash out the ramp.
        std::vector<float> sorted = error;
        auto nth = sorted.begin() + std::ptrdiff_t(double(n - 1) * 0.99);
        std::nth_element(sorted.begin(), nth, sorted.end());
        scale = *nth;
        if (scale == 0) {
            scale = *std::max_element(sorted.begin(), sorted.end());
        }
    }
    ImageRGBA map(ref.width, ref.height);
    for (size_t p = 0; p < n; ++p) {
        const std::array<float, 3> c = heatRamp(scale > 0 ? error[p] / scale : 0.0f);
        map.rgba[p * 4 + 0] = c[0];
        map.rgba[p * 4 + 1] = c[1];
        map.rgba[p * 4 + 2] = c[2];
        map.rgba[p * 4 + 3] = 1.0f;
    }
    return map;
}

} // namespace eigenpack
