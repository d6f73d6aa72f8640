// The data of the studio's quality-against-bytes chart (docs/compression.md, "Comparison"):
// codec baselines (CodecBaselines.h) measured on the analysis' views, the pack's budget sweep
// (predicted and measured), points loaded from a compare.csv written by `eigenpack report
// --compare`, and the current setting. Everything here is plain data and arithmetic so it is
// tested without a window; QualityChartPanel draws it. PSNR is on RGB (peak 1) throughout.
#pragma once

#include "eigenpack/io/CodecBaselines.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace eigenpack::studio {

enum class ChartSeries { Codec, SweepPredicted, SweepMeasured, Csv, Current };

struct ChartPoint {
    ChartSeries series = ChartSeries::Codec;
    std::string label; // "astc 8x8 medium", "jpeg q92", "<= 2.00 MB", ...
    double bytes = 0;  // whole view set
    double psnr = 0;   // dB, RGB; +inf = lossless
};

// What the chart is built from.
struct QualityChartInput {
    std::vector<ComparePoint> codecs; // measured on codecViews of the analysed views
    int codecViews = 0;               // views the codecs ran on (0: no codec points yet)
    int projectViews = 0;             // views of the project's whole view set
    struct Sweep {
        double bytes = 0, predictedPsnr = 0, measuredPsnr = 0;
        std::string label;
    };
    std::vector<Sweep> sweep;      // the pack's budget sweep, bytes for the analysed view set
    Sweep current;                 // the current setting (bytes = 0: none)
    int analysedViews = 0;         // views the sweep / current bytes are for
    std::vector<ComparePoint> csv; // loaded compare.csv (already for its own whole set), may be empty
};

struct QualityChart {
    std::vector<ChartPoint> points; // every series, current last
    bool haveCurrent = false;
    ChartPoint current;
    double codecScale = 1; // projectViews / codecViews applied to codec bytes
    double packScale = 1;  // projectViews / analysedViews applied to sweep / current bytes (approximate)
    std::string note;      // says what was scaled, "" when nothing
    // Axes: log10 bytes and PSNR (dB, lossless drawn at psnrMax), with a margin, PSNR on 5 dB steps.
    double logBytesMin = 0, logBytesMax = 1, psnrMin = 0, psnrMax = 60;
};

// Builds the points, applies the scales and sets the axes over every finite point.
QualityChart buildQualityChart(const QualityChartInput& in);

// Maps a point into [0, 1] x [0, 1] of the plot (x: log bytes, y: PSNR up; +inf PSNR -> 1).
// Values outside the axes land outside [0, 1].
double chartFractionX(const QualityChart& chart, double bytes);
double chartFractionY(const QualityChart& chart, double psnr);

// The views the codecs run on: `count` indices spread evenly over `views` (all when count >= views).
std::vector<int> spreadViews(int views, int count);

// Parses compare.csv ("method,params,bytes,psnr_db,ssim" then one row per point, compareCsv's
// format). Throws Error naming the file and the line for a bad header or row.
std::vector<ComparePoint> parseCompareCsv(const std::string& text, const std::filesystem::path& file);
std::vector<ComparePoint> loadCompareCsv(const std::filesystem::path& file); // throws Error naming the file

} // namespace eigenpack::studio
