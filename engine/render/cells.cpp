#include "render/cells.hpp"
#include "shaders/raycast.h"
#include <algorithm>
#include <cmath>

namespace sc::render {

CellRanges buildCellRanges(const Volume& v) {
    CellRanges c;
    c.dims = (v.dims + glm::uvec3(SC_CELL_SIZE - 1)) / glm::uvec3(SC_CELL_SIZE);
    std::size_t n = std::size_t(c.dims.x) * c.dims.y * c.dims.z;
    c.lo.assign(n, 1.0f);
    c.hi.assign(n, 0.0f);
    for (std::uint32_t cz = 0; cz < c.dims.z; ++cz)
        for (std::uint32_t cy = 0; cy < c.dims.y; ++cy)
            for (std::uint32_t cx = 0; cx < c.dims.x; ++cx) {
                glm::ivec3 cell(cx, cy, cz), first = cell * int(SC_CELL_SIZE) - 1,
                                             last = first + int(SC_CELL_SIZE) + 1;
                first = glm::max(first, glm::ivec3(0));
                last = glm::min(last, glm::ivec3(v.dims) - 1);
                float lo = 1.0f, hi = 0.0f;
                for (int z = first.z; z <= last.z; ++z)
                    for (int y = first.y; y <= last.y; ++y)
                        for (int x = first.x; x <= last.x; ++x) {
                            float t = v.texel(std::uint32_t(x), std::uint32_t(y), std::uint32_t(z));
                            lo = std::min(lo, t);
                            hi = std::max(hi, t);
                        }
                std::size_t i = (std::size_t(cz) * c.dims.y + cy) * c.dims.x + cx;
                c.lo[i] = lo;
                c.hi[i] = hi;
            }
    return c;
}

std::vector<std::uint8_t> classifyCells(const CellRanges& cells, const TransferFunction& tf, glm::vec2 map) {
    const auto& table = tf.table();
    const int n = int(table.size());
    // visible[i]: entries i-1..i+1 have opacity; a lookup at x blends entries floor(x n - 0.5) and +1.
    std::vector<int> prefix(std::size_t(n) + 1, 0);
    for (int i = 0; i < n; ++i)
        prefix[std::size_t(i) + 1] = prefix[std::size_t(i)] + (table[std::size_t(i)].a > 0.0f ? 1 : 0);
    std::vector<std::uint8_t> out(cells.lo.size(), 0);
    for (std::size_t c = 0; c < cells.lo.size(); ++c) {
        float x0 = map.x * cells.lo[c] + map.y, x1 = map.x * cells.hi[c] + map.y;
        if (x0 > x1) std::swap(x0, x1);
        int i0 = std::clamp(int(std::floor(x0 * float(n) - 0.5f)) - 1, 0, n - 1);
        int i1 = std::clamp(int(std::floor(x1 * float(n) - 0.5f)) + 2, 0, n - 1);
        out[c] = prefix[std::size_t(i1) + 1] - prefix[std::size_t(i0)] > 0 ? 1 : 0;
    }
    return out;
}

} // namespace sc::render
