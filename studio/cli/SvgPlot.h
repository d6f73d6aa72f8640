// A small SVG line/scatter plot writer for reports (no plotting library in Debian fits a C++ CLI).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace eigenpack::cli {

struct PlotSeries {
    std::string label;
    std::vector<double> x, y;
    std::vector<std::string> pointLabels; // optional, drawn beside points
};

struct PlotSettings {
    std::string title, xLabel, yLabel;
    bool logX = false;
    int width = 760, height = 480;
};

std::string svgPlot(const PlotSettings& settings, const std::vector<PlotSeries>& series);
void writeSvgPlot(const std::filesystem::path& path, const PlotSettings& settings,
                  const std::vector<PlotSeries>& series); // atomic

} // namespace eigenpack::cli
