#include "eigenpack/core/Metrics.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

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

// Rec. 709 luma weights on one premultiplied pixel (float, as luminance() returns it).
float lumaOf(const float* px) {
    return 0.2126f * px[0] + 0.7152f * px[1] + 0.0722f * px[2];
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
        y[p] = lumaOf(image.rgba.data() + p * 4);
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
    // Uniform7 follows skimage's default sample covariance (N / (N - 1)); the Gaussian variant is
    // Wang's weighted population (co)variance, eq. (15)-(16).
    const double covNorm = window == SsimWindow::Uniform7 ? double(n * n) / double(n * n - 1) : 1.0;
    const double c1 = (0.01 * dataRange) * (0.01 * dataRange);
    const double c2 = (0.03 * dataRange) * (0.03 * dataRange);

    // Separable "valid" filtering of the five fields x, y, x^2, y^2, xy (double): each image row
    // is filtered horizontally into a ring of the last n rows, and every time n rows are there,
    // the vertical pass gives one row of window sums centred on pixels (r..w-1-r, y - r). Only
    // windows wholly inside the image are visited, so no border rule is needed (skimage's reflect
    // padding never reaches its cropped mean either). Streaming keeps the working set to
    // 5 * n rows, which matters more than the arithmetic for view-sized images.
    constexpr int kFields = 5;
    const int outW = w - n + 1;
    const size_t ringRow = size_t(outW);
    std::vector<double> ring(size_t(kFields) * size_t(n) * ringRow);
    std::vector<double> field(size_t(kFields) * size_t(w));
    std::vector<double> col(size_t(kFields) * ringRow);
    auto ringAt = [&](int f, int row) {
        return ring.data() + (size_t(f) * size_t(n) + size_t(row % n)) * ringRow;
    };
    double sum = 0;
    for (int y = 0; y < h; ++y) {
        double* fx = field.data();
        double* fy = fx + w;
        double* fxx = fy + w;
        double* fyy = fxx + w;
        double* fxy = fyy + w;
        for (int x = 0; x < w; ++x) {
            const double a = lumaOf(ref.pixel(x, y));
            const double b = lumaOf(test.pixel(x, y));
            fx[x] = a;
            fy[x] = b;
            fxx[x] = a * a;
            fyy[x] = b * b;
            fxy[x] = a * b;
        }
        for (int f = 0; f < kFields; ++f) {
            const double* in = field.data() + size_t(f) * size_t(w);
            double* out = ringAt(f, y);
            std::fill(out, out + outW, 0.0);
            for (int k = 0; k < n; ++k) { // tap-outer: contiguous inner loop vectorises
                const double wk = weights[size_t(k)];
                for (int x = 0; x < outW; ++x) {
                    out[x] += wk * in[x + k];
                }
            }
        }
        if (y < n - 1) {
            continue;
        }
        const int top = y - n + 1;
        std::fill(col.begin(), col.end(), 0.0);
        for (int f = 0; f < kFields; ++f) {
            double* out = col.data() + size_t(f) * ringRow;
            for (int k = 0; k < n; ++k) {
                const double wk = weights[size_t(k)];
                const double* in = ringAt(f, top + k);
                for (int x = 0; x < outW; ++x) {
                    out[x] += wk * in[x];
                }
            }
        }
        const double* mx = col.data();
        const double* my = mx + ringRow;
        const double* mxx = my + ringRow;
        const double* myy = mxx + ringRow;
        const double* mxy = myy + ringRow;
        for (int x = 0; x < outW; ++x) {
            const double ux = mx[x], uy = my[x];
            const double vx = covNorm * (mxx[x] - ux * ux);
            const double vy = covNorm * (myy[x] - uy * uy);
            const double vxy = covNorm * (mxy[x] - ux * uy);
            // Eq. (13): ((2 ux uy + C1)(2 sxy + C2)) / ((ux^2 + uy^2 + C1)(sx^2 + sy^2 + C2)).
            sum += ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
        }
    }
    return sum / (double(outW) * double(h - n + 1));
}

ViewMetrics measureView(const ImageRGBA& ref, const ImageRGBA& test, SsimSet ssims) {
    ViewMetrics m;
    m.mse = mse(ref, test);
    m.psnr = setPsnr(std::span<const double>(&m.mse, 1));
    m.ssim = ssims != SsimSet::None ? ssim(ref, test, SsimWindow::Gaussian11) : 0.0;
    m.ssimUniform7 = ssims == SsimSet::Both ? ssim(ref, test, SsimWindow::Uniform7) : 0.0;
    return m;
}

double setPsnr(std::span<const double> viewMse) {
    if (viewMse.empty()) throw Error("set PSNR: no views");
    double sum = 0;
    for (double m : viewMse)
        sum += m;
    const double meanMse = sum / double(viewMse.size());
    return meanMse == 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(1.0 / meanMse);
}

SetMetrics summarize(std::vector<ViewMetrics> views) {
    if (views.empty()) {
        throw Error("summarize: no views");
    }
    SetMetrics s;
    s.views = std::move(views);
    const double n = double(s.views.size());
    double psnrSum = 0, ssimSum = 0, ssim7Sum = 0;
    std::vector<double> mses;
    s.psnrWorst = s.ssimWorst = s.ssimUniform7Worst = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < s.views.size(); ++i) {
        const ViewMetrics& v = s.views[i];
        psnrSum += v.psnr;
        ssimSum += v.ssim;
        ssim7Sum += v.ssimUniform7;
        mses.push_back(v.mse);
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
    s.psnrOverall = setPsnr(mses);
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
