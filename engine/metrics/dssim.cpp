#include "metrics/dssim.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <string>

namespace sc::metrics {
namespace {

constexpr int kWindow = 8;

// Summed-area table with a zero border: s[(y+1)*(W+1) + x+1] = sum over [0..x]x[0..y].
struct Sat {
    int w, h;
    std::vector<double> s;
    Sat(int w_, int h_) : w(w_), h(h_), s(std::size_t(w_ + 1) * (h_ + 1), 0.0) {}
    double& at(int x, int y) { return s[std::size_t(y) * (w + 1) + x]; }
    void build() {
        for (int y = 1; y <= h; ++y)
            for (int x = 1; x <= w; ++x)
                at(x, y) += at(x - 1, y) + at(x, y - 1) - at(x - 1, y - 1);
    }
    double box(int x0, int y0, int x1, int y1) { // sum over [x0, x1) x [y0, y1)
        return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
    }
};

} // namespace

DssimResult dssim(const ImageRGBA& a, const ImageRGBA& b) {
    if (a.width != b.width || a.height != b.height)
        throw Error(ErrorKind::Internal, "dssim: image sizes differ");
    if (a.width < kWindow || a.height < kWindow)
        throw Error(ErrorKind::Internal, "dssim: images must be at least 8x8");
    const int W = int(a.width), H = int(a.height);
    const double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03, N = kWindow * kWindow;
    const int nx = W - kWindow + 1, ny = H - kWindow + 1;
    std::vector<double> windowDssim(std::size_t(nx) * ny, 0.0);
    double ssimSum = 0.0;
    for (int c = 0; c < 3; ++c) {
        Sat sx(W, H), sy(W, H), sxx(W, H), syy(W, H), sxy(W, H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                double p = std::clamp(double(a.at(x, y)[c]), 0.0, 1.0);
                double q = std::clamp(double(b.at(x, y)[c]), 0.0, 1.0);
                sx.at(x + 1, y + 1) = p;
                sy.at(x + 1, y + 1) = q;
                sxx.at(x + 1, y + 1) = p * p;
                syy.at(x + 1, y + 1) = q * q;
                sxy.at(x + 1, y + 1) = p * q;
            }
        for (Sat* s : {&sx, &sy, &sxx, &syy, &sxy})
            s->build();
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                int x1 = x + kWindow, y1 = y + kWindow;
                double mx = sx.box(x, y, x1, y1) / N, my = sy.box(x, y, x1, y1) / N;
                double vx = std::max(0.0, sxx.box(x, y, x1, y1) / N - mx * mx);
                double vy = std::max(0.0, syy.box(x, y, x1, y1) / N - my * my);
                double cxy = sxy.box(x, y, x1, y1) / N - mx * my;
                double ssim =
                    ((2 * mx * my + C1) * (2 * cxy + C2)) / ((mx * mx + my * my + C1) * (vx + vy + C2));
                ssimSum += ssim;
                windowDssim[std::size_t(y) * nx + x] += (1.0 - ssim) / 2.0 / 3.0;
            }
    }
    DssimResult r;
    r.ssim = ssimSum / (3.0 * nx * ny);
    r.dssim = (1.0 - r.ssim) / 2.0;
    r.width = a.width;
    r.height = a.height;
    // Per pixel: mean over the windows covering it.
    Sat cover(nx, ny);
    for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
            cover.at(x + 1, y + 1) = windowDssim[std::size_t(y) * nx + x];
    cover.build();
    r.map.resize(std::size_t(W) * H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            int x0 = std::max(0, x - kWindow + 1), y0 = std::max(0, y - kWindow + 1);
            int x1 = std::min(nx, x + 1), y1 = std::min(ny, y + 1);
            double n = double(x1 - x0) * (y1 - y0);
            r.map[std::size_t(y) * W + x] = float(cover.box(x0, y0, x1, y1) / n);
        }
    return r;
}

ImageRGBA dssimHeatmap(const DssimResult& r, float fullScale) {
    ImageRGBA img(r.width, r.height);
    for (std::size_t i = 0; i < r.map.size(); ++i) {
        float t = std::clamp(r.map[i] / fullScale, 0.0f, 1.0f) * 3.0f;
        img.pixels[i] = glm::vec4(std::min(t, 1.0f), std::clamp(t - 1.0f, 0.0f, 1.0f),
                                  std::clamp(t - 2.0f, 0.0f, 1.0f), 1.0f);
    }
    return img;
}

} // namespace sc::metrics
