// Surface pass (mesh.vert, mesh.frag): glTF meshes rasterized into both eyes at once (multiview,
// gl_ViewIndex = eye) into one RGBA32F image array the ray casters read: rgb the lit surface colour,
// a the eye-space depth z of the nearest surface (SC_NO_SURFACE where there is none). Rays stop
// there and composite over the colour (docs/method.md, "Surfaces").
#ifndef SC_SHADERS_MESH_H
#define SC_SHADERS_MESH_H
#include "frame.h"

#define MESH_BINDING_VIEW 0    // uniform MeshUniforms
#define MESH_BINDING_TEXTURE 1 // sampler2D: base colour (a white texel for materials without one)

// Eye depth stored where no surface was drawn: beyond any ray.
#define SC_NO_SURFACE 3.0e38

// Vertex attributes (engine/mesh/mesh.hpp Vertex: position, normal, uv; 32 bytes).
#define MESH_ATTRIBUTE_POSITION 0
#define MESH_ATTRIBUTE_NORMAL 1
#define MESH_ATTRIBUTE_UV 2

SC_SHADER_NAMESPACE_BEGIN
struct MeshUniforms {
    mat4 physicalToClip[2]; // the volume's physical frame -> each eye's clip space
    mat4 physicalToEye[2];  // -> eye space (x right, y down, z forward; metres)
    mat4 physicalToTexture; // -> volume texture space, where the cuts are given
    vec4 clipPlanes[SC_MAX_CLIP_PLANES];
    ivec4 clip; // x: cut planes applied to surfaces (--clip-meshes), else 0
};

struct MeshPush {
    vec4 baseColor; // the material's factor (linear RGBA)
    vec4 alpha;     // x: MASK cutoff, or -1 (opaque and BLEND: every fragment kept); y: the eye when
                    // each eye is drawn on its own (no multiview), else 0; zw unused
};
SC_SHADER_NAMESPACE_END

#ifndef __cplusplus
// The lit colour of a surface fragment: two-sided Lambert under a headlight, a small specular
// highlight. The CPU oracle (render/cpu_oracle.cpp) evaluates the same expression.
vec3 litSurface(vec3 color, vec3 eyeNormal, vec3 eyePosition) {
    vec3 v = normalize(-eyePosition);
    float len = length(eyeNormal);
    vec3 n = len > 1e-20 ? eyeNormal / len : v;
    float diffuse = abs(dot(n, v));
    return color * (0.3 + 0.7 * diffuse) + vec3(0.15 * pow(diffuse, 40.0));
}
#endif

#ifdef __cplusplus
static_assert(sizeof(sc::shader::MeshUniforms) == 5 * 64 + (SC_MAX_CLIP_PLANES + 1) * 16);
static_assert(sizeof(sc::shader::MeshPush) <= SC_MAX_PUSH_CONSTANT_BYTES);
#endif

#endif
