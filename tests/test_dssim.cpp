// DSSIM against a naive implementation of Wang et al.'s formula and hand-computed cases.
#include "core/error.hpp"
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include <cmath>
#include <gtest/gtest.h>
#include <random>

namespace sc::metrics {
namespace {

ImageRGBA randomImage(std::uint32_t w, std::uint32_t h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    ImageRGBA img(w, h);
    for (auto& p : img.pixels)
        p = glm::vec4(u(rng), u(rng), u(rng), 1.0f);
    return img;
}

// Straight from the definition: every 8x8 window, population moments, per channel, averaged.
double naiveSsim(const ImageRGBA& a, const ImageRGBA& b) {
    const double C1 = 1e-4, C2 = 9e-4;
    double sum = 0;
    int n = 0;
    for (int c = 0; c < 3; ++c)
        for (std::uint32_t y = 0; y + 8 <= a.height; ++y)
            for (std::uint32_t x = 0; x + 8 <= a.width; ++x) {
                double mx = 0, my = 0;
                for (int dy = 0; dy < 8; ++dy)
                    for (int dx = 0; dx < 8; ++dx) {
                        mx += a.at(x + dx, y + dy)[c] / 64.0;
                        my += b.at(x + dx, y + dy)[c] / 64.0;
                    }
                double vx = 0, vy = 0, cxy = 0;
                for (int dy = 0; dy < 8; ++dy)
                    for (int dx = 0; dx < 8; ++dx) {
                        double p = a.at(x + dx, y + dy)[c] - mx, q = b.at(x + dx, y + dy)[c] - my;
                        vx += p * p / 64.0;
                        vy += q * q / 64.0;
                        cxy += p * q / 64.0;
                    }
                sum += ((2 * mx * my + C1) * (2 * cxy + C2)) / ((mx * mx + my * my + C1) * (vx + vy + C2));
                ++n;
            }
    return sum / n;
}

TEST(Dssim, IdenticalImagesAreZero) {
    ImageRGBA a = randomImage(32, 24, 1);
    auto r = dssim(a, a);
    EXPECT_NEAR(r.dssim, 0.0, 1e-12);
    EXPECT_NEAR(r.ssim, 1.0, 1e-12);
}

TEST(Dssim, ConstantImagesByHand) {
    ImageRGBA a(16, 16, glm::vec4(0.5f, 0.5f, 0.5f, 1.0f)), b(16, 16, glm::vec4(0.6f, 0.6f, 0.6f, 1.0f));
    double mx = 0.5, my = double(0.6f);
    double ssim = (2 * mx * my + 1e-4) / (mx * mx + my * my + 1e-4); // variances and covariance are 0
    auto r = dssim(a, b);
    EXPECT_NEAR(r.ssim, ssim, 1e-9);
    EXPECT_NEAR(r.dssim, (1 - ssim) / 2, 1e-9);
}

TEST(Dssim, MatchesNaiveDefinition) {
    ImageRGBA a = randomImage(21, 13, 2), b = a;
    std::mt19937 rng(3);
    std::normal_distribution<float> n(0.0f, 0.05f);
    for (auto& p : b.pixels)
        for (int c = 0; c < 3; ++c)
            p[c] = std::clamp(p[c] + n(rng), 0.0f, 1.0f);
    auto r = dssim(a, b);
    EXPECT_NEAR(r.ssim, naiveSsim(a, b), 1e-9);
    EXPECT_GT(r.dssim, 0.001);
    EXPECT_NEAR(dssim(b, a).dssim, r.dssim, 1e-12) << "symmetric";
    ASSERT_EQ(r.map.size(), std::size_t(21 * 13));
    double mapMean = 0;
    for (float v : r.map) {
        EXPECT_GE(v, 0.0f);
        mapMean += v / r.map.size();
    }
    EXPECT_GT(mapMean, 0.0);
    auto heat = dssimHeatmap(r);
    EXPECT_EQ(heat.width, 21u);
}

TEST(Dssim, DifferenceIsLocalisedInTheMap) {
    ImageRGBA a(64, 64, glm::vec4(0.3f)), b = a;
    for (int y = 40; y < 48; ++y)
        for (int x = 40; x < 48; ++x)
            b.at(x, y) = glm::vec4(0.9f);
    auto r = dssim(a, b);
    EXPECT_GT(r.map[44 * 64 + 44], 0.05f);
    EXPECT_EQ(r.map[5 * 64 + 5], 0.0f);
}

} // namespace
} // namespace sc::metrics

namespace {

// The holes figure by hand: 8 lit reference pixels; two off by 0.3 (green), one by 0.15 (alpha), one
// NaN; an unlit pixel off by 0.9 does not count.
TEST(Holes, CountsLitPixelsOffByAThreshold) {
    sc::ImageRGBA ref(4, 4), img(4, 4);
    for (std::uint32_t y = 0; y < 2; ++y)
        for (std::uint32_t x = 0; x < 4; ++x)
            ref.at(x, y) = img.at(x, y) = glm::vec4(0.5f, 0.5f, 0.5f, 1.0f);
    img.at(0, 0).g += 0.3f;
    img.at(1, 0).g -= 0.3f;
    img.at(2, 0).a -= 0.15f;
    img.at(3, 1).r = NAN;
    img.at(0, 3) = glm::vec4(0.9f);
    auto h = sc::metrics::holes(img, ref);
    EXPECT_EQ(h.litPixels, 8u);
    EXPECT_DOUBLE_EQ(h.over25, 3.0 / 8.0);
    EXPECT_DOUBLE_EQ(h.over10, 4.0 / 8.0);
    EXPECT_DOUBLE_EQ(sc::metrics::holes(ref, ref).over10, 0.0);
    EXPECT_THROW(sc::metrics::holes(sc::ImageRGBA(2, 2), ref), sc::Error);
}

} // namespace
