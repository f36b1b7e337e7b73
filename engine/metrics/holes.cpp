#include "metrics/holes.hpp"
#include "core/error.hpp"
#include <cmath>

namespace sc::metrics {

HoleStats holes(const ImageRGBA& image, const ImageRGBA& reference) {
    if (image.width != reference.width || image.height != reference.height)
        throw Error(ErrorKind::Internal, "holes: the images differ in size");
    HoleStats h;
    std::size_t over25 = 0, over10 = 0;
    for (std::size_t i = 0; i < reference.pixels.size(); ++i) {
        if (!(reference.pixels[i].a > kLitAlpha)) continue;
        ++h.litPixels;
        float worst = 0.0f;
        for (int c = 0; c < 4; ++c) {
            float d = std::abs(image.pixels[i][c] - reference.pixels[i][c]);
            worst = std::isnan(d) ? INFINITY : std::max(worst, d);
        }
        over25 += worst > 0.25f;
        over10 += worst > 0.1f;
    }
    if (h.litPixels) {
        h.over25 = double(over25) / double(h.litPixels);
        h.over10 = double(over10) / double(h.litPixels);
    }
    return h;
}

} // namespace sc::metrics
