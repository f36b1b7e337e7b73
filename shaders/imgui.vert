#version 460
#extension GL_GOOGLE_include_directive : require
#include "imgui.h"

layout(push_constant) uniform PushBlock { ImGuiPush pc; };
layout(location = IMGUI_ATTRIBUTE_POSITION) in vec2 inPosition;
layout(location = IMGUI_ATTRIBUTE_UV) in vec2 inUv;
layout(location = IMGUI_ATTRIBUTE_COLOR) in vec4 inColor;
layout(location = 0) out vec2 uv;
layout(location = 1) out vec4 color;

void main() {
    uv = inUv;
    color = inColor;
    gl_Position = vec4(inPosition * pc.transform.xy + pc.transform.zw, 0.0, 1.0);
}
