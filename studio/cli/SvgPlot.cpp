#include "SvgPlot.h"

#include "eigenpack/core/AtomicFile.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace eigenpack::cli {

namespace {

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                          "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#000000"};

std::string escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        if (c == '<')
            out += "&lt;";
        else if (c == '>')
            out += "&gt;";
        else if (c == '&')
            out += "&amp;";
        else
            out += c;
    }
    return out;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

// "Nice" tick values covering [lo, hi].
std::vector<double> linearTicks(double lo, double hi) {
    double span = hi - lo;
    if (span <= 0) return {lo};
    double step = std::pow(10.0, std::floor(std::log10(span / 5)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (span / (step * m) <= 7) {
            step *= m;
            break;
        }
    std::vector<double> t;
    for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step)
        t.push_back(v);
    return t;
}

} // namespace

std::string svgPlot(const PlotSettings& s, const std::vector<PlotSeries>& series) {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    auto tx = [&](double x) { return s.logX ? std::log10(std::max(x, 1e-300)) : x; };
    for (const auto& ser : series)
        for (size_t i = 0; i < ser.x.size(); ++i) {
            if (!std::isfinite(ser.y[i]) || !std::isfinite(ser.x[i])) continue;
            x0 = std::min(x0, tx(ser.x[i]));
            x1 = std::max(x1, tx(ser.x[i]));
            y0 = std::min(y0, ser.y[i]);
            y1 = std::max(y1, ser.y[i]);
        }
    if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
    if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
    double padX = 0.04 * (x1 - x0), padY = 0.06 * (y1 - y0);
    x0 -= padX, x1 += padX, y0 -= padY, y1 += padY;

    const double left = 70, right = 190, top = 40, bottom = 55;
    double pw = s.width - left - right, ph = s.height - top - bottom;
    auto px = [&](double x) { return left + (tx(x) - x0) / (x1 - x0) * pw; };
    auto pxT = [&](double t) { return left + (t - x0) / (x1 - x0) * pw; };
    auto py = [&](double y) { return top + (1 - (y - y0) / (y1 - y0)) * ph; };

    std::string o;
    o += "<svg xmlns='http://www.w3.org/2000/svg' width='" + std::to_string(s.width) + "' height='" +
         std::to_string(s.height) + "' font-family='sans-serif' font-size='12'>\n";
    o += "<rect width='100%' height='100%' fill='white'/>\n";
    o += "<text x='" + fmt("%.1f", left + pw / 2) + "' y='22' text-anchor='middle' font-size='15'>" +
         escape(s.title) + "</text>\n";
    // Grid and ticks.
    std::vector<double> xt;
    if (s.logX) {
        for (double e = std::floor(x0); e <= std::ceil(x1); ++e)
            for (double m : {1.0, 2.0, 5.0}) {
                double t = e + std::log10(m);
                if (t >= x0 && t <= x1) xt.push_back(t);
            }
    } else {
        xt = linearTicks(x0, x1);
    }
    for (double t : xt) {
        double X = pxT(t);
        double value = s.logX ? std::pow(10.0, t) : t;
        std::string label = std::abs(value) >= 1e6   ? fmt("%.3g", value / 1e6) + "M"
                            : std::abs(value) >= 1e3 ? fmt("%.3g", value / 1e3) + "k"
                                                     : fmt("%.3g", value);
        o += "<line x1='" + fmt("%.1f", X) + "' x2='" + fmt("%.1f", X) + "' y1='" + fmt("%.1f", top) +
             "' y2='" + fmt("%.1f", top + ph) + "' stroke='#e5e5e5'/>\n";
        o += "<text x='" + fmt("%.1f", X) + "' y='" + fmt("%.1f", top + ph + 16) + "' text-anchor='middle'>" +
             label + "</text>\n";
    }
    for (double t : linearTicks(y0, y1)) {
        double Y = py(t);
        o += "<line x1='" + fmt("%.1f", left) + "' x2='" + fmt("%.1f", left + pw) + "' y1='" +
             fmt("%.1f", Y) + "' y2='" + fmt("%.1f", Y) + "' stroke='#e5e5e5'/>\n";
        o += "<text x='" + fmt("%.1f", left - 6) + "' y='" + fmt("%.1f", Y + 4) + "' text-anchor='end'>" +
             fmt("%.4g", t) + "</text>\n";
    }
    o += "<rect x='" + fmt("%.1f", left) + "' y='" + fmt("%.1f", top) + "' width='" + fmt("%.1f", pw) +
         "' height='" + fmt("%.1f", ph) + "' fill='none' stroke='#444'/>\n";
    o += "<text x='" + fmt("%.1f", left + pw / 2) + "' y='" + fmt("%.1f", double(s.height) - 12) +
         "' text-anchor='middle'>" + escape(s.xLabel) + "</text>\n";
    o += "<text transform='translate(18," + fmt("%.1f", top + ph / 2) +
         ") rotate(-90)' text-anchor='middle'>" + escape(s.yLabel) + "</text>\n";

    for (size_t si = 0; si < series.size(); ++si) {
        const auto& ser = series[si];
        const char* c = kColours[si % (sizeof kColours / sizeof *kColours)];
        std::string path;
        for (size_t i = 0; i < ser.x.size(); ++i) {
            if (!std::isfinite(ser.y[i])) continue;
            path += (path.empty() ? "M" : " L") + fmt("%.1f", px(ser.x[i])) + "," + fmt("%.1f", py(ser.y[i]));
        }
        o += "<path d='" + path + "' fill='none' stroke='" + c + "' stroke-width='1.6'/>\n";
        for (size_t i = 0; i < ser.x.size(); ++i) {
            if (!std::isfinite(ser.y[i])) continue;
            o += "<circle cx='" + fmt("%.1f", px(ser.x[i])) + "' cy='" + fmt("%.1f", py(ser.y[i])) +
                 "' r='3' fill='" + c + "'/>\n";
            if (i < ser.pointLabels.size() && !ser.pointLabels[i].empty())
                o += "<text x='" + fmt("%.1f", px(ser.x[i]) + 5) + "' y='" + fmt("%.1f", py(ser.y[i]) - 5) +
                     "' font-size='9' fill='" + c + "'>" + escape(ser.pointLabels[i]) + "</text>\n";
        }
        double ly = top + 14 + 18 * double(si);
        o += "<line x1='" + fmt("%.1f", left + pw + 14) + "' x2='" + fmt("%.1f", left + pw + 34) + "' y1='" +
             fmt("%.1f", ly - 4) + "' y2='" + fmt("%.1f", ly - 4) + "' stroke='" + c +
             "' stroke-width='2'/>\n";
        o += "<text x='" + fmt("%.1f", left + pw + 40) + "' y='" + fmt("%.1f", ly) + "'>" +
             escape(ser.label) + "</text>\n";
    }
    o += "</svg>\n";
    return o;
}

void writeSvgPlot(const std::filesystem::path& path, const PlotSettings& settings,
                  const std::vector<PlotSeries>& series) {
    writeFileAtomic(path, svgPlot(settings, series));
}

} // namespace eigenpack::cli
