// Minimal SVG line plots for the profiler's figures (no plotting library is packaged for C++ here).
#pragma once
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace sc::io {

struct PlotSeries {
    std::string label;
    std::vector<std::pair<double, double>> points; // (x, y), drawn in order
};

struct Plot {
    std::string title, xLabel, yLabel;
    std::vector<PlotSeries> series;
};

void writeSvgPlot(const std::filesystem::path& path, const Plot& plot);

} // namespace sc::io
