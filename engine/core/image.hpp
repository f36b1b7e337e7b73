// A CPU-side RGBA float image: what the GPU passes read back to, what the CPU oracle produces, and
// what the metrics and writers consume.
#pragma once
#include <cstdint>
#include <glm/vec4.hpp>
#include <vector>

namespace sc {

struct ImageRGBA {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::vector<glm::vec4> pixels; // row-major, row 0 at the top

    ImageRGBA() = default;
    ImageRGBA(std::uint32_t w, std::uint32_t h, glm::vec4 fill = glm::vec4(0.0f))
        : width(w), height(h), pixels(std::size_t(w) * h, fill) {}
    glm::vec4& at(std::uint32_t x, std::uint32_t y) { return pixels[std::size_t(y) * width + x]; }
    const glm::vec4& at(std::uint32_t x, std::uint32_t y) const { return pixels[std::size_t(y) * width + x]; }
};

} // namespace sc
