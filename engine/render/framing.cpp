#include "render/framing.hpp"
#include <algorithm>
#include <cmath>
#include <vector>

namespace sc::render {
namespace {

constexpr double kTrim = 0.001;      // share of the visible voxels dropped at each end per axis
constexpr std::uint32_t kMargin = 2; // voxels kept around the trimmed box

// Visible or not per texel value (256 or 65536 entries): the classify mapping and TF lookup of
// ray.glsl, at the table's nearest entry.
std::vector<std::uint8_t> visibleTexels(const Volume& v, const TransferFunction& tf,
                                        const std::optional<glm::dvec2>& window) {
    double scale = 1.0, offset = 0.0;
    if (window) {
        double range = v.valueMax - v.valueMin, lo = (*window)[0] - 0.5 * (*window)[1];
        scale = range / (*window)[1];
        offset = (v.valueMin - lo) / (*window)[1];
    }
    std::size_t levels = v.format == TexelFormat::R8 ? 256 : 65536;
    const auto& table = tf.table();
    float threshold = 0.01f;
    for (const auto& entry : table)
        threshold = std::max(threshold, 0.1f * entry.a);
    std::vector<std::uint8_t> out(levels);
    for (std::size_t t = 0; t < levels; ++t) {
        double x = scale * double(t) / double(levels - 1) + offset;
        x = std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.0;
        // The GPU's linear filter centres entry e at (e + 0.5) / N: the nearest entry of x.
        auto entry = std::min(table.size() - 1, std::size_t(x * double(table.size())));
        out[t] = table[entry].a > threshold;
    }
    return out;
}

} // namespace

std::optional<TextureBox> visibleBounds(const Volume& v, const TransferFunction& tf,
                                        const std::optional<glm::dvec2>& window) {
    std::vector<std::uint8_t> visible = visibleTexels(v, tf, window);
    std::vector<std::uint64_t> perSlice[3] = {std::vector<std::uint64_t>(v.dims.x),
                                              std::vector<std::uint64_t>(v.dims.y),
                                              std::vector<std::uint64_t>(v.dims.z)};
    std::uint64_t total = 0;
    for (std::uint32_t z = 0; z < v.dims.z; ++z)
        for (std::uint32_t y = 0; y < v.dims.y; ++y)
            for (std::uint32_t x = 0; x < v.dims.x; ++x) {
                std::size_t i = v.index(x, y, z);
                if (!visible[v.format == TexelFormat::R8 ? v.texels8[i] : v.texels16[i]]) continue;
                perSlice[0][x]++, perSlice[1][y]++, perSlice[2][z]++;
                ++total;
            }
    if (total < 64) return std::nullopt;
    TextureBox box;
    auto drop = std::uint64_t(kTrim * double(total));
    for (int a = 0; a < 3; ++a) {
        const auto& s = perSlice[a];
        std::uint32_t n = std::uint32_t(s.size()), first = 0, last = n - 1;
        for (std::uint64_t seen = 0; first + 1 < n && (seen += s[first]) <= drop;)
            ++first;
        for (std::uint64_t seen = 0; last > first && (seen += s[last]) <= drop;)
            --last;
        first = first > kMargin ? first - kMargin : 0;
        last = std::min(n - 1, last + kMargin);
        box.lo[a] = float(first) / float(n);
        box.hi[a] = float(last + 1) / float(n);
    }
    return box;
}

} // namespace sc::render
