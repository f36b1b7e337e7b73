#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_multiview : require
// Both eyes in one pass: view i of the multiview render is eye i (or one pass per eye, MeshPush).
#include "mesh.h"

layout(std140, binding = MESH_BINDING_VIEW) uniform MeshBlock { MeshUniforms mesh; };
// Declared here too, though only alpha.y is read: lavapipe (Mesa 22.3) corrupted its heap when push
// constants were pushed to a vertex stage that declared none (at 4-lane vectors, notes §16).
layout(push_constant) uniform PushBlock { MeshPush pc; };
layout(location = MESH_ATTRIBUTE_POSITION) in vec3 inPosition;
layout(location = MESH_ATTRIBUTE_NORMAL) in vec3 inNormal;
layout(location = MESH_ATTRIBUTE_UV) in vec2 inUv;
layout(location = 0) out vec3 eyePosition;
layout(location = 1) out vec3 eyeNormal;
layout(location = 2) out vec2 uv;
layout(location = 3) out vec3 texturePosition;

void main() {
    vec4 p = vec4(inPosition, 1.0);
    int eye = int(gl_ViewIndex) + int(pc.alpha.y); // gl_ViewIndex is 0 without multiview
    eyePosition = (mesh.physicalToEye[eye] * p).xyz;
    // physicalToEye is a rotation and a uniform scale (render/frame_setup.cpp): normals transform
    // with its linear part, up to length.
    eyeNormal = mat3(mesh.physicalToEye[eye]) * inNormal;
    uv = inUv;
    texturePosition = (mesh.physicalToTexture * p).xyz;
    gl_Position = mesh.physicalToClip[eye] * p;
}
