#include "io/svg_plot.hpp"
#include "core/error.hpp"
#include "io/output_batch.hpp"
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace sc::io {
namespace {

// "Nice" tick step for a range split into about n intervals.
double niceStep(double range, int n) {
    double raw = range / n, mag = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (raw <= m * mag) return m * mag;
    return 10.0 * mag;
}

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s)
        o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
    return o;
}

const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                         "#9467bd", "#8c564b", "#e377c2", "#17becf"};

} // namespace

void writeSvgPlot(const std::filesystem::path& path, const Plot& plot) {
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& s : plot.series)
        for (auto [x, y] : s.points) {
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (x1 - x0 < 1e-12) x1 = x0 + 1;
    if (y1 - y0 < 1e-12) y1 = y0 + 1;
    double xs = niceStep(x1 - x0, 6), ys = niceStep(y1 - y0, 6);
    x0 = std::floor(x0 / xs) * xs, x1 = std::ceil(x1 / xs) * xs;
    y0 = std::floor(y0 / ys) * ys, y1 = std::ceil(y1 / ys) * ys;
    const double W = 700, H = 420, L = 70, R = 230, T = 40, B = 55;
    auto px = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
    auto py = [&](double y) { return H - B - (y - y0) / (y1 - y0) * (H - T - B); };
    std::ostringstream o;
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
      << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' fill='white'/>\n";
    o << "<text x='" << W / 2 - R / 2 << "' y='22' text-anchor='middle' font-size='14'>" << esc(plot.title)
      << "</text>\n";
    for (double x = x0; x <= x1 + xs * 1e-6; x += xs) {
        o << "<line x1='" << px(x) << "' y1='" << T << "' x2='" << px(x) << "' y2='" << H - B
          << "' stroke='#ddd'/>";
        o << "<text x='" << px(x) << "' y='" << H - B + 16 << "' text-anchor='middle'>" << x << "</text>\n";
    }
    for (double y = y0; y <= y1 + ys * 1e-6; y += ys) {
        o << "<line x1='" << L << "' y1='" << py(y) << "' x2='" << W - R << "' y2='" << py(y)
          << "' stroke='#ddd'/>";
        o << "<text x='" << L - 6 << "' y='" << py(y) + 4 << "' text-anchor='end'>" << y << "</text>\n";
    }
    o << "<rect x='" << L << "' y='" << T << "' width='" << W - L - R << "' height='" << H - T - B
      << "' fill='none' stroke='black'/>\n";
    o << "<text x='" << (L + W - R) / 2 << "' y='" << H - 15 << "' text-anchor='middle'>" << esc(plot.xLabel)
      << "</text>\n";
    o << "<text x='18' y='" << (T + H - B) / 2 << "' text-anchor='middle' transform='rotate(-90 18 "
      << (T + H - B) / 2 << ")'>" << esc(plot.yLabel) << "</text>\n";
    for (std::size_t i = 0; i < plot.series.size(); ++i) {
        const auto& s = plot.series[i];
        const char* c = kColors[i % 8];
        o << "<polyline fill='none' stroke='" << c << "' stroke-width='2' points='";
        for (auto [x, y] : s.points)
            o << px(x) << "," << py(y) << " ";
        o << "'/>\n";
        for (auto [x, y] : s.points)
            o << "<circle cx='" << px(x) << "' cy='" << py(y) << "' r='3' fill='" << c << "'/>";
        double ly = T + 10 + 18 * double(i);
        o << "\n<line x1='" << W - R + 12 << "' y1='" << ly << "' x2='" << W - R + 32 << "' y2='" << ly
          << "' stroke='" << c << "' stroke-width='2'/><text x='" << W - R + 38 << "' y='" << ly + 4 << "'>"
          << esc(s.label) << "</text>\n";
    }
    o << "</svg>\n";
    writeFileAtomically(path, o.str());
}

} // namespace sc::io
