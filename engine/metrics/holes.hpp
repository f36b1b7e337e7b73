// The fidelity figure DSSIM hides: of the reference's lit pixels (those the volume covers), the
// share that the image gets wrong by more than a threshold in any channel (holes behind opaque
// structures, dark bands). DSSIM averages them away over 8x8 windows; a viewer sees them.
#pragma once
#include "core/image.hpp"

namespace sc::metrics {

// A pixel of the reference is lit when its alpha exceeds this (the volume covers it visibly).
inline constexpr float kLitAlpha = 1.0f / 64.0f;

struct HoleStats {
    std::size_t litPixels = 0;
    double over25 = 0; // share of lit pixels off by more than 0.25 in R, G, B or A
    double over10 = 0; // ... by more than 0.1
};

// Throws an internal error when the sizes differ. A NaN channel counts as off.
HoleStats holes(const ImageRGBA& image, const ImageRGBA& reference);

} // namespace sc::metrics
