// The re-cast list of the hybrid mode: the composite pass (composite.comp, SC_HYBRID) appends the
// right pixels whose re-projected value it cannot vouch for, and sizes the indirect dispatch of the
// right-eye ray caster (raycast.comp, SC_RECAST) that casts exactly those pixels.
#ifndef SC_SHADERS_RECAST_H
#define SC_SHADERS_RECAST_H
#include "common.h"

// Invocations per re-cast workgroup: the ray caster's 8x8 workgroup, one listed pixel each.
#define RECAST_WG 64
// The dispatch spreads over y past this many workgroups in x (the minimum maxComputeWorkGroupCount).
#define RECAST_MAX_GROUPS_X 65535u

SC_SHADER_NAMESPACE_BEGIN
// The buffer begins with a VkDispatchIndirectCommand (groupsX..Z), then the count; the listed pixels
// follow as RecastEntry, at most `capacity` of them (the buffer's binding may not exceed the device's
// maxStorageBufferRange); a doubtful pixel past it sets `overflow`, and the frame is refused
// (Renderer::times). The frame starts it as {0, 1, 1, 0, capacity, 0}. A listed pixel of the right-eye image
// holds the composite's blend in front of `depth` (premultiplied, no background), which the ray
// caster continues from there.
struct RecastHeader {
    uint groupsX, groupsY, groupsZ;
    uint count;    // doubtful pixels (also those past the capacity)
    uint capacity; // entries the list holds
    uint overflow; // 1: a doubtful pixel found no entry
    uint pad0, pad1;
};
struct RecastEntry {
    uint pixel;  // x | y << 16
    float depth; // eye-space depth where the composite's doubt began
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::RecastHeader) == 32, "std430 layout of RecastHeader");
static_assert(sizeof(sc::shader::RecastEntry) == 8, "std430 layout of RecastEntry");
#endif

#endif
