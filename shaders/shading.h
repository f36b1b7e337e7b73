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
