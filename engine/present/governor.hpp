// The preview's frame-time governor: from the GPU time of each shown frame it picks the per-eye
// render scale and the step factor of the next, so that a moving view holds a target frame time,
// and a still view is refined back to full quality (docs/hud.md, "Governor").
//
// - Cost model: a frame costs a * (scale / full scale)^2 / stepFactor. Each measured frame gives an
//   estimate of a; the median of the last five drives the choice, so one slow frame (a rebuild, the
//   periodic two-pass measurement) does not move it.
// - Scales come from a ladder: full scale x 2^(-k/8), k = 0.. (each level 16% cheaper), never
//   below a quarter of full scale or 64 pixels a side.
// - Hysteresis: the level changes only when the predicted time leaves [0.8, 1.05] x target, and
//   then to the best level predicted at <= 0.95 x target; a changed level holds at least 4 frames.
// - While the view moves (drag, zoom, keys, auto-rotation, and for 0.5 s after) the step factor is
//   1.5; once it is still, scale and step factor return to full quality, however long that frame
//   takes: nobody waits for a still image.
#pragma once
#include <cstdint>
#include <deque>
#include <string>

namespace sc::present {

struct GovernorOptions {
    double targetMs = 0;    // 0: off (full quality always)
    double fullScale = 1.0; // the preview's --scale: the quality a still view returns to
    std::uint32_t panelWidth = 1080, panelHeight = 1200; // the profile's per-eye size
};

struct Quality {
    double scale = 1.0;      // per-eye size = scale x the profile's size
    double stepFactor = 1.0; // ray step = stepFactor x the volume's reference step
    bool operator==(const Quality&) const = default;
};

class Governor {
  public:
    static constexpr double kMovingStepFactor = 1.5;
    static constexpr double kStillSeconds = 0.5;

    explicit Governor(const GovernorOptions& options);
    bool enabled() const { return options_.targetMs > 0; }
    // The GPU time of a frame rendered at `rendered`, whether the view moved that frame, and the
    // time (seconds, any origin). Returns the quality for the next frame.
    Quality update(double frameMs, const Quality& rendered, bool moving, double nowSeconds);
    Quality quality() const { return current_; }
    Quality full() const { return {options_.fullScale, 1.0}; }
    bool still() const { return still_; }
    std::uint32_t level() const { return level_; }
    std::uint32_t levels() const { return levels_; }
    double scaleAt(std::uint32_t level) const;
    // The predicted time at `level` while moving, from the current estimate (0 before any frame).
    double predictedMs(std::uint32_t level) const;
    // "target 11.1 ms, moving: scale 0.59 (level 4 of 12), step x1.5" for the panel and the summary.
    std::string describe() const;

  private:
    double cost(const Quality& q) const;
    GovernorOptions options_;
    std::uint32_t levels_ = 1, level_ = 0, held_ = 0;
    std::deque<double> estimates_; // a, newest last
    double lastMotion_ = -1e9;
    bool still_ = false;
    Quality current_;
};

} // namespace sc::present
