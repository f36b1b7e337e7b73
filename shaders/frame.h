// The per-frame uniform block read by the ray caster and the composite pass. Built on the CPU by
// engine/render/frame_setup.cpp from the stereo rig and the volume pose.
#ifndef SC_SHADERS_FRAME_H
#define SC_SHADERS_FRAME_H
#include "common.h"

// Empty-space skipping: macro cells of SC_CELL_SIZE^3 voxels (the `_skip` pipeline variants).
#define SC_CELL_SIZE 8
// Voxel cubes (volume.glsl, render::packVoxelCubes): texel ((x << SHIFT) | z % RUN, y, z >> SHIFT)
// of the array holds the cube at voxel (x, y, z), a run of RUN = 1 << SHIFT slices side by side.
#define SC_CUBE_RUN_SHIFT 3
// Cuts (render/clipping.hpp): a clip box's six faces and up to six clip planes.
#define SC_MAX_CLIP_PLANES 12

// llvmpipe ends an invocation's loops after 65535 passes in all (LP_MAX_TGSI_LOOP_ITERATIONS,
// gallivm's loop limiter: every pass of every loop), silently. The ray casts count their passes and
// keep every invocation below this budget, which leaves a margin for what the counts bound loosely.
#define SC_LOOP_LIMIT 65535
#define SC_LOOP_BUDGET 60000
// Status bit: an invocation's loops (march, rounds and shading probes) passed SC_LOOP_BUDGET.
#define SC_STATUS_LOOP_LIMIT 1u

SC_SHADER_NAMESPACE_BEGIN

// Eye space: metres, x right, y down, z forward (view direction). A pixel (i, j) of an eye image
// looks along (tx, ty, 1) with tx = tangents.x + (i + 0.5) / width * (tangents.y - tangents.x)
// and ty = tangents.z + (j + 0.5) / height * (tangents.w - tangents.z); the ray parameter t is the
// eye-space depth z, so a sample at t lies at z = t.
struct EyeUniforms {
    mat4 eyeToTexture; // eye space -> volume texture space [0,1]^3
    vec4 tangents;     // left, right, top, bottom tangents (y down: top < bottom)
};

struct FrameUniforms {
    EyeUniforms eyes[2]; // 0: left, 1: right
    vec4 background;     // rgb composited behind the volume; a unused
    // Texel value s (normalised over the data's range) -> TF coordinate x * s + y: the window
    // (level/width) a radiologist sets; identity shows the whole range. z: the volume's slices (its
    // depth in voxels, volume.glsl). w unused (empty-space skipping is a pipeline variant,
    // render::CastVariant, not a uniform).
    vec4 classifyMap;
    vec4 march; // x: near plane h (m), y: step (m), z: ERT opacity, w: opacity-correction exponent
    // Re-projection of a left sample at depth z to the right image row: the right pixel column is
    // floor(i + 0.5 - shift(z)) with shift(z) = reproject.x / z + reproject.y, i the left column.
    vec4 reproject; // x: k*e (px*m), y: k*c (px, principal-point shift), zw unused
    ivec4 size;     // x: width, y: height (per eye), z: layer count L, w: clip planes in use
    // Ray i can only reach right columns [i + window.x, i + window.y] (integers from the frame's depth
    // bounds); in layers mode the rays of columns [window.z, window.w) feed the right eye (guard bands
    // included), those whose rays can meet the box cast (FrameSetup::eyeRects), the others cleared.
    ivec4 window;
    // The part of texture space rays sample (xyz; w unused): [0,1]^3, or the volume's visible content
    // when the first look frames it (render/framing.hpp).
    vec4 boxMin, boxMax;
    // Cuts as half-spaces of texture space: samples p with dot(xyz, p) + w < 0 are cut away. Both
    // eyes sample the same cut volume. The first size.w are in use.
    vec4 clipPlanes[SC_MAX_CLIP_PLANES];
    ivec4 surfaces; // x: 1 when the surface image (mesh.h) holds meshes; yzw unused
    // TF coordinates u in [x, y] are exactly transparent under the TF's linear filter (the run of
    // transparent entries that covers most of [-1, 2], a margin of one entry inside the table;
    // TransferFunction::clearRange): the casts pass such samples without the TF lookup (raycast.comp,
    // passClear). Empty when x > y.
    vec4 tfClear;
};

SC_SHADER_NAMESPACE_END

#ifndef __cplusplus
// Eye-space direction of pixel (i, j) of an eye with frustum tangents `tg` and an image of `size`
// (EyeUniforms' convention; i may lie outside [0, width) for guard-band rays).
vec3 pixelDirection(vec4 tg, ivec2 size, int i, int j) {
    float u = (float(i) + 0.5) / float(size.x);
    float v = (float(j) + 0.5) / float(size.y);
    return vec3(mix(tg.x, tg.y, u), mix(tg.z, tg.w, v), 1.0);
}

// The layer (paper §3.2) of left ray i >= firstRay: i mod L. Guard-band rays have i < 0, and GLSL's %
// (and /) are undefined for negative operands, so i is first raised by a multiple of L that makes it
// non-negative; every operand below is non-negative.
int layerOf(int i, int L, int firstRay) {
    int bias = L * ((max(-firstRay, 0) + L - 1) / L);
    return (i + bias) % L;
}

// The layers of rays i - 1 and i + 1 from ray i's: a CPU device has no vector integer division, and
// the loops that visit ray after ray call layerOf once.
int layerBelow(int layer, int L) {
    return layer == 0 ? L - 1 : layer - 1;
}
int layerAbove(int layer, int L) {
    return layer == L - 1 ? 0 : layer + 1;
}
#endif

#ifdef __cplusplus
static_assert(sizeof(sc::shader::EyeUniforms) == 80, "std140 layout of EyeUniforms");
static_assert(sizeof(sc::shader::FrameUniforms) == 2 * 80 + (10 + SC_MAX_CLIP_PLANES) * 16,
              "std140 layout of FrameUniforms");
#endif

#endif
