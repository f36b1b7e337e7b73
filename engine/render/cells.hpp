// Empty-space skipping: a min-max grid of macro cells (SC_CELL_SIZE^3 voxels plus a one-voxel
// apron, because trilinear samples near a cell's faces read its neighbours' voxels), built once per
// volume, and an occupancy grid re-classified whenever the transfer function or the window changes.
#pragma once
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"
#include <glm/vec2.hpp>
#include <vector>

namespace sc::render {

struct CellRanges {
    glm::uvec3 dims{0};
    std::vector<float> lo, hi; // normalised texel range per cell
};

CellRanges buildCellRanges(const Volume& volume);

// 1 where a sample in the cell can have non-zero opacity under `tf` seen through `classifyMap`
// (TF coordinate = map.x * texel + map.y), 0 where every sample is transparent. Conservative: one
// TF entry of margin on each side covers the linear lookup and rounding.
std::vector<std::uint8_t> classifyCells(const CellRanges& cells, const TransferFunction& tf,
                                        glm::vec2 classifyMap);

} // namespace sc::render
