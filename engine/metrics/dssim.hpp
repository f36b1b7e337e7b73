// Structural dissimilarity after Wang, Bovik, Sheikh & Simoncelli 2004, as the paper uses it:
// SSIM with K1 = 0.01, K2 = 0.03 and dynamic range 1 over 8x8 windows, per RGB channel (values
// clamped to [0,1]) and averaged; DSSIM = (1 - SSIM) / 2.
//
// Window placement: every 8x8 window that lies fully inside the image (stride 1, uniform weights),
// i.e. (W-7)(H-7) windows. Moments are population moments (normalised by N = 64, not N - 1).
#pragma once
#include "core/image.hpp"
#include <vector>

namespace sc::metrics {

struct DssimResult {
    double ssim = 1.0;
    double dssim = 0.0;
    // Per-pixel DSSIM: each pixel holds the mean DSSIM of the windows that cover it.
    std::uint32_t width = 0, height = 0;
    std::vector<float> map;
};

// Throws an internal error when sizes differ or an image is smaller than 8x8.
DssimResult dssim(const ImageRGBA& a, const ImageRGBA& b);

// Heat map of a DSSIM map: black (0) through red and yellow to white at `fullScale`.
ImageRGBA dssimHeatmap(const DssimResult& r, float fullScale = 0.1f);

} // namespace sc::metrics
