// The quality-against-bytes chart's data (see QualityChart.h).
#include "QualityChart.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace eigenpack::studio {

QualityChart buildQualityChart(const QualityChartInput& in) {
    QualityChart c;
    const double views = double(std::max(1, in.projectViews));
    if (in.codecViews > 0) c.codecScale = views / double(in.codecViews);
    if (in.analysedViews > 0) c.packScale = views / double(in.analysedViews);
    for (const ComparePoint& p : in.codecs)
        c.points.push_back(
            {ChartSeries::Codec, p.method + " " + p.params, double(p.bytes) * c.codecScale, p.psnrDb});
    for (const auto& s : in.sweep) {
        c.points.push_back({ChartSeries::SweepPredicted, s.label, s.bytes * c.packScale, s.predictedPsnr});
        c.points.push_back({ChartSeries::SweepMeasured, s.label, s.bytes * c.packScale, s.measuredPsnr});
    }
    for (const ComparePoint& p : in.csv)
        c.points.push_back({ChartSeries::Csv, p.method + " " + p.params, double(p.bytes), p.psnrDb});
    if (in.current.bytes > 0) {
        c.haveCurrent = true;
        c.current = {ChartSeries::Current, in.current.label, in.current.bytes * c.packScale,
                     in.current.measuredPsnr};
        c.points.push_back(c.current);
    }

    std::string note;
    if (in.codecViews > 0 && in.codecViews != in.projectViews) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "codecs measured on %d of %d views, bytes x %.2f", in.codecViews,
                      in.projectViews, c.codecScale);
        note = buf;
    }
    if (in.analysedViews > 0 && in.analysedViews != in.projectViews) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "pack on %d of %d views, bytes x %.2f (approximate)", in.analysedViews,
                      in.projectViews, c.packScale);
        note.append(note.empty() ? "" : "; ").append(buf);
    }
    c.note = note;

    double bMin = 1e300, bMax = 0, pMin = 1e300, pMax = -1e300;
    for (const ChartPoint& p : c.points) {
        if (p.bytes > 0) {
            bMin = std::min(bMin, p.bytes);
            bMax = std::max(bMax, p.bytes);
        }
        if (std::isfinite(p.psnr)) {
            pMin = std::min(pMin, p.psnr);
            pMax = std::max(pMax, p.psnr);
        }
    }
    if (bMin > bMax) bMin = 1e3, bMax = 1e8;
    if (pMin > pMax) pMin = 20, pMax = 50;
    c.logBytesMin = std::log10(bMin) - 0.05;
    c.logBytesMax = std::log10(std::max(bMax, bMin * 1.0001)) + 0.05;
    c.psnrMin = std::floor(pMin / 5) * 5;
    c.psnrMax = std::ceil((pMax + 1) / 5) * 5;
    return c;
}

double chartFractionX(const QualityChart& c, double bytes) {
    return (std::log10(std::max(1.0, bytes)) - c.logBytesMin) / std::max(1e-9, c.logBytesMax - c.logBytesMin);
}

double chartFractionY(const QualityChart& c, double psnr) {
    const double y = std::isfinite(psnr) ? psnr : c.psnrMax;
    return (y - c.psnrMin) / std::max(1e-9, c.psnrMax - c.psnrMin);
}

std::vector<int> spreadViews(int views, int count) {
    std::vector<int> out;
    if (views <= 0 || count <= 0) return out;
    const int n = std::min(views, count);
    for (int i = 0; i < n; ++i)
        out.push_back(int((long long)i * views / n));
    return out;
}

std::vector<ComparePoint> parseCompareCsv(const std::string& text, const std::filesystem::path& file) {
    std::istringstream in(text);
    std::string line;
    int lineNo = 0;
    std::vector<ComparePoint> out;
    size_t columns = 5;
    auto fail = [&](const std::string& what) {
        throw Error(file, "line " + std::to_string(lineNo) + ": " + what);
    };
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (lineNo == 1) {
            // Older files have the first five columns only.
            if (line == "method,params,bytes,psnr_db,ssim")
                columns = 5;
            else if (line == "method,params,bytes,psnr_db,ssim,player_bytes,access_frames")
                columns = 7;
            else
                fail("not a compare.csv header (expected 'method,params,bytes,psnr_db,ssim[,player_bytes,"
                     "access_frames]', got '" +
                     line + "')");
            continue;
        }
        if (line.empty()) continue;
        std::vector<std::string> f;
        std::stringstream fields(line);
        for (std::string s; std::getline(fields, s, ',');)
            f.push_back(s);
        if (f.size() != columns)
            fail("expected " + std::to_string(columns) + " comma-separated fields, got " +
                 std::to_string(f.size()));
        ComparePoint p;
        p.method = f[0];
        p.params = f[1];
        try {
            size_t used = 0;
            const unsigned long long bytes = std::stoull(f[2], &used);
            if (used != f[2].size()) throw std::invalid_argument("bytes");
            p.bytes = bytes;
            p.psnrDb = f[3] == "inf" ? INFINITY : std::stod(f[3], &used);
            if (f[3] != "inf" && used != f[3].size()) throw std::invalid_argument("psnr");
            p.ssim = std::stod(f[4], &used);
            if (used != f[4].size()) throw std::invalid_argument("ssim");
            if (columns == 7) {
                p.playerBytes = std::stoull(f[5], &used);
                if (used != f[5].size()) throw std::invalid_argument("player_bytes");
                p.accessFrames = std::stoi(f[6], &used);
                if (used != f[6].size()) throw std::invalid_argument("access_frames");
            }
        } catch (const std::logic_error&) {
            fail("bad number in '" + line + "' (bytes, psnr_db, ssim, player_bytes, access_frames)");
        }
        if (p.bytes == 0) fail("bytes must be > 0");
        out.push_back(p);
    }
    if (lineNo == 0) throw Error(file, "empty compare.csv");
    return out;
}

std::vector<ComparePoint> loadCompareCsv(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(file, "cannot open compare.csv");
    std::stringstream s;
    s << in.rdbuf();
    return parseCompareCsv(s.str(), file);
}

} // namespace eigenpack::studio
