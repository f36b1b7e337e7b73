#version 460
#extension GL_GOOGLE_include_directive : require
#include "imgui.h"

layout(binding = IMGUI_BINDING_FONT) uniform sampler2D font;
// Declared in both stages, as the layout pushes to both (lavapipe, notes §16).
layout(push_constant) uniform PushBlock { ImGuiPush pc; };
layout(location = 0) in vec2 uv;
layout(location = 1) in vec4 color;
layout(location = 0) out vec4 outColor;

void main() {
    outColor = color * texture(font, uv);
}
