#include "present/governor.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace sc::present {
namespace {

constexpr double kBandLow = 0.8, kBandHigh = 1.05, kAim = 0.95;
constexpr std::uint32_t kHoldFrames = 4;
constexpr std::size_t kEstimates = 5;

} // namespace

Governor::Governor(const GovernorOptions& options) : options_(options), current_{options.fullScale, 1.0} {
    // The smallest scale: a quarter of full scale, and no side under 64 pixels.
    double smallest = std::max({0.25 * options.fullScale, 64.0 / std::max(1u, options.panelWidth),
                                64.0 / std::max(1u, options.panelHeight)});
    while (scaleAt(levels_) >= smallest - 1e-12 && levels_ < 64)
        ++levels_;
}

double Governor::scaleAt(std::uint32_t level) const {
    return options_.fullScale * std::exp2(-double(level) / 8.0);
}

double Governor::cost(const Quality& q) const {
    double s = q.scale / options_.fullScale;
    return s * s / q.stepFactor;
}

double Governor::predictedMs(std::uint32_t level) const {
    if (estimates_.empty()) return 0.0;
    std::vector<double> sorted(estimates_.begin(), estimates_.end());
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
    double a = sorted[sorted.size() / 2];
    return a * cost({scaleAt(level), kMovingStepFactor});
}

Quality Governor::update(double frameMs, const Quality& rendered, bool moving, double now) {
    if (!enabled()) return current_ = full();
    if (std::isfinite(frameMs) && frameMs > 0) {
        estimates_.push_back(frameMs / cost(rendered));
        if (estimates_.size() > kEstimates) estimates_.pop_front();
    }
    if (moving) lastMotion_ = now;
    still_ = now - lastMotion_ > kStillSeconds;
    if (still_) return current_ = full();
    if (held_ > 0) --held_;
    double predicted = predictedMs(level_), target = options_.targetMs;
    bool outside = predicted > kBandHigh * target || predicted < kBandLow * target;
    if (held_ == 0 && predicted > 0 && outside) {
        std::uint32_t best = levels_ - 1; // the cheapest, if none fits
        for (std::uint32_t k = 0; k < levels_; ++k)
            if (predictedMs(k) <= kAim * target) {
                best = k;
                break;
            }
        if (best != level_) level_ = best, held_ = kHoldFrames;
    }
    return current_ = {scaleAt(level_), kMovingStepFactor};
}

std::string Governor::describe() const {
    if (!enabled()) return "off (full quality)";
    char text[160];
    std::snprintf(text, sizeof text, "target %.1f ms, %s: scale %.2f (level %u of %u), step x%.1f",
                  options_.targetMs, still_ ? "still" : "moving", current_.scale, still_ ? 0u : level_,
                  levels_ - 1, current_.stepFactor);
    return text;
}

} // namespace sc::present
