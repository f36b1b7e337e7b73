#version 460
#extension GL_GOOGLE_include_directive : require
// One quad from six vertices without a vertex buffer: corner i of the two triangles (0,1,2) (2,1,3).
#include "hud.h"

layout(push_constant) uniform PushBlock { HudPush pc; };
layout(location = 0) out vec2 uv;

void main() {
    const int corner[6] = int[6](0, 1, 2, 2, 1, 3);
    int c = corner[gl_VertexIndex];
    vec2 t = vec2(c & 1, c >> 1);
    uv = t;
    gl_Position = vec4(mix(pc.rect.xy, pc.rect.zw, t), 0.0, 1.0);
}
