// Sample shading (paper §4.1, Fig. 9) shared by the ray-cast variants and mirrored by the CPU oracle.
// Every direction and offset is precomputed on the CPU in volume texture space, so the shader adds
// offsets and never transforms; directions are fixed in head space with a fixed seed, so both eyes
// (and the re-projected right eye) see the same lighting.
#ifndef SC_SHADERS_SHADING_H
#define SC_SHADERS_SHADING_H
#include "common.h"

#define SHADING_NONE 0   // transfer function only
#define SHADING_PHONG 1  // gradient (6 central-difference samples), Blinn-Phong, head-fixed light
#define SHADING_SHADOW 2 // 24 samples towards a parallel light
#define SHADING_AO 3     // 14 samples on a sphere around the sample
#define SHADING_RANDOM 4 // N random directions x up to 4 steps, light colour = |direction|
// Pipeline variant only (the uniform block says SHADING_RANDOM): random directions with 0 steps, one
// unoccluded light; compiled without the probe loops, which cost llvmpipe 20% even when skipped.
#define SHADING_RANDOM_UNOCCLUDED 5

#define SHADING_MAX_DIRECTIONS 16
#define SHADING_SHADOW_SAMPLES 24
#define SHADING_AO_SAMPLES 14

// Probes per pass of a blocked probe loop (fused.comp's SC_PROBE_BLOCKS, shading.glsl): a shadow
// ray's 24 steps as 6 passes of 4, AO's 14 offsets as 7 of 2, a random direction's steps in one.
#define SC_SHADOW_BLOCK 4
#define SC_AO_BLOCK 2
#ifdef __cplusplus
static_assert(SHADING_SHADOW_SAMPLES % SC_SHADOW_BLOCK == 0 && SHADING_AO_SAMPLES % SC_AO_BLOCK == 0,
              "blocked probe loops (and their pass counts) take whole blocks");
#endif

// Loop passes one shaded sample's probe loops cost llvmpipe, whose loop limiter counts every pass of
// every loop, the one that leaves it included, and runs a loop once even when no lane enters it
// (docs/notes.md §13, §20): SC_PROBE_PASSES where some lane of the subgroup shades the sample,
// SC_PROBE_IDLE_PASSES where none does. Random directions: the direction loop's passes and, unless
// blocked, in each the step loop's, one in the pass that leaves. `model` is the pipeline variant's.
#define SC_PROBE_PASSES(model, directions, steps, blocked)                                                   \
    ((model) == SHADING_SHADOW ? SHADING_SHADOW_SAMPLES / ((blocked) ? SC_SHADOW_BLOCK : 1) + 1              \
     : (model) == SHADING_AO   ? SHADING_AO_SAMPLES / ((blocked) ? SC_AO_BLOCK : 1) + 1                      \
     : (model) == SHADING_RANDOM && (steps) > 0                                                              \
         ? ((blocked) ? (directions) + 1 : (directions) * ((steps) + 2) + 2)                                 \
         : 0)
#define SC_PROBE_IDLE_PASSES(model, steps, blocked)                                                          \
    ((model) == SHADING_SHADOW || (model) == SHADING_AO ? 1                                                  \
     : (model) == SHADING_RANDOM && (steps) > 0         ? ((blocked) ? 1 : 2)                                \
                                                        : 0)

SC_SHADER_NAMESPACE_BEGIN
struct ShadingUniforms {
    ivec4 model;         // x: SHADING_*, y: direction count, z: steps per direction, w: unused
    vec4 light;          // xyz: one shadow step towards the light (texture space), w: unused
    vec4 phong;          // x: ambient, y: diffuse, z: specular, w: shininess
    vec4 probe;          // x: opacity-correction exponent of probe steps, yzw: unused
    vec4 gradientDelta;  // xyz: central-difference offsets (one voxel per axis, texture space)
    mat4 gradientToHead; // texture-space gradient -> head-space normal direction
    vec4 lightHead;      // xyz: direction to the light (head space, unit); w unused
    vec4 halfHead;       // xyz: Blinn half vector for the head's view direction; w unused
    vec4 offsets[SHADING_MAX_DIRECTIONS]; // AO (first 14) or random directions: one step, texture space
    vec4 colors[SHADING_MAX_DIRECTIONS];  // random directions: light colour (rgb)
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::ShadingUniforms) == 16 * 7 + 64 + 2 * 16 * SHADING_MAX_DIRECTIONS,
              "std140 layout of ShadingUniforms");
#endif

#endif
