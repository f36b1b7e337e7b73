// Framing by content: the box of the voxels a transfer function makes visible, so that the first
// look shows the anatomy, not the scanner's air and table around it. makeFrame poses that box where
// the volume's box would be and rays sample only inside it.
#pragma once
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <optional>

namespace sc::render {

// An axis-aligned box in volume texture space ([0,1]^3 is the whole volume).
struct TextureBox {
    glm::vec3 lo{0.0f}, hi{1.0f};
};

// A voxel is visible when its TF opacity under `window` (the classify mapping of frame.h) exceeds a
// tenth of the TF's largest opacity (and 1% per reference step): faint haze, such as the bone
// preset's soft tissue or a CT table, does not set the frame. Along each axis the box drops the first and
// last 0.1% of the visible voxels (stray noise and the CT table's edge would otherwise set it) and keeps a
// margin of two voxels. Nothing when fewer than 64 voxels are visible.
std::optional<TextureBox> visibleBounds(const Volume& volume, const TransferFunction& tf,
                                        const std::optional<glm::dvec2>& window);

// Share of the narrowest half field of view (in tangent) that the front face of the cube inscribed
// in the content's bounding sphere fills by default: 1, the view's edge. The sphere never exceeds the
// rig's (radius r, touching the near plane), which is the limit in the 110-degree profiles.
inline constexpr double kContentViewShare = 1.0;

} // namespace sc::render
