// Cuts into the volume: a clip box and clip planes, given in the volume's physical frame
// (Volume::indexToPhysical: the file's own space, mm for medical files) and applied to the samples
// of every ray, so both eyes, every mode and the CPU oracle cut the same volume.
#pragma once
#include "volume/volume.hpp"
#include <glm/vec4.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sc::render {

inline constexpr std::size_t kMaxClipPlanes = 6; // --clip-plane, besides the box's six

struct ClipBox {
    glm::dvec3 lo{0.0}, hi{0.0};
};

struct ClipOptions {
    std::optional<ClipBox> box;
    // Each keeps the half-space a x + b y + c z + d >= 0 of the physical frame.
    std::vector<glm::dvec4> planes;
    bool meshes = false; // --clip-meshes: cut the surfaces too
    bool enabled = true; // the preview's toggle: geometry kept, cuts off

    bool any() const { return enabled && (box || !planes.empty()); }
};

// "X0,Y0,Z0,X1,Y1,Z1" and "A,B,C,D"; input errors naming the option on malformed text, non-finite
// numbers, an empty box or a plane without a normal.
ClipBox parseClipBox(const std::string& text);
glm::dvec4 parseClipPlane(const std::string& text);
// Checks the plane count (at most kMaxClipPlanes).
void validateClip(const ClipOptions& clip);

// The cuts as half-spaces of volume texture space (xyz . p + w >= 0, xyz of unit length): the box's
// six faces first, then the planes. Empty when no cut is enabled.
std::vector<glm::vec4> clipPlanesInTexture(const Volume& volume, const ClipOptions& clip);

// The plane that moves and tilts in the preview: the last --clip-plane, moved along its normal by
// `offset` (physical units) and tilted by `tiltDeg` about the axes perpendicular to it.
glm::dvec4 movedPlane(glm::dvec4 plane, double offset, glm::dvec2 tiltDeg);

} // namespace sc::render
