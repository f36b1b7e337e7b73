#version 460
#extension GL_GOOGLE_include_directive : require
// Right-eye composite (paper §3.2-3.3): right column c can only be reached by the left rays
// i in [c - window.y, c - window.x]; the right-most of them holds its front-most segment, so the
// entry layer is (c - window.x) mod L and the blend walks i downwards, layer index modulo L.
#include "composite.h"
#include "raycast.h"

layout(local_size_x = COMPOSITE_WG_X, local_size_y = COMPOSITE_WG_Y) in;

layout(std140, binding = COMPOSITE_BINDING_FRAME) uniform FrameBlock { FrameUniforms frame; };
layout(binding = COMPOSITE_BINDING_LAYERS, rgba16f) uniform readonly image2DArray layers;
layout(binding = COMPOSITE_BINDING_IMAGE, rgba16f) uniform writeonly image2D rightImage;
layout(std430, binding = COMPOSITE_BINDING_SPANS) readonly buffer SpanBlock { uint spans[]; };
layout(std430, binding = COMPOSITE_BINDING_ROWS) readonly buffer RowBlock { uint rows[]; };
layout(push_constant) uniform PushBlock { CompositePush pc; };

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= frame.size.x || p.y >= frame.size.y) return;
    // Columns outside the row's data range see only background: no layer holds anything for them.
    int rowBegin = frame.size.x - int(rows[2 * p.y]);
    int rowEnd = int(rows[2 * p.y + 1]);
    if (p.x < rowBegin || p.x >= rowEnd) {
        imageStore(rightImage, p, vec4(frame.background.rgb, 0.0));
        return;
    }
    int L = frame.size.z;
    int first = min(p.x - frame.window.x, frame.window.w - 1); // front-most ray that was cast
    int last = max(p.x - frame.window.y, frame.window.z);
    uint rowBase = uint(p.y) * uint(frame.window.w - frame.window.z) - uint(frame.window.z);
    vec4 acc = vec4(0.0);
    for (int i = first; i >= last; --i) {
        if (pc.useSpans != 0) {
            // Texels outside the span of ray i hold stale data from earlier frames: skip them.
            uint span = spans[rowBase + uint(i)];
            if (p.x < int(span & 0xFFFFu) || p.x > int(span >> 16)) continue;
        }
        int layer = layerOf(i, L, frame.window.z);
        vec4 s = imageLoad(layers, ivec3(p, layer));
        acc += (1.0 - acc.a) * s;
        if (acc.a >= frame.march.z) break;
    }
    vec3 rgb = acc.rgb + (1.0 - acc.a) * frame.background.rgb;
    imageStore(rightImage, p, vec4(rgb, acc.a));
}
