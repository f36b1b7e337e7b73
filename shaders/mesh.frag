#version 460
#extension GL_GOOGLE_include_directive : require
#include "mesh.h"

layout(std140, binding = MESH_BINDING_VIEW) uniform MeshBlock { MeshUniforms mesh; };
layout(binding = MESH_BINDING_TEXTURE) uniform sampler2D baseColorTex;
layout(push_constant) uniform PushBlock { MeshPush pc; };
layout(location = 0) in vec3 eyePosition;
layout(location = 1) in vec3 eyeNormal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec3 texturePosition;
layout(location = 0) out vec4 surface; // rgb: lit colour, a: eye depth z

void main() {
    vec4 color = pc.baseColor * texture(baseColorTex, uv);
    if (pc.alpha.x >= 0.0 && color.a < pc.alpha.x) discard;
    for (int c = 0; c < mesh.clip.x; ++c)
        if (dot(mesh.clipPlanes[c].xyz, texturePosition) + mesh.clipPlanes[c].w < 0.0) discard;
    surface = vec4(litSurface(color.rgb, eyeNormal, eyePosition), eyePosition.z);
}
