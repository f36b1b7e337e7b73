#version 460
#extension GL_GOOGLE_include_directive : require
#include "hud.h"

layout(binding = HUD_BINDING_PANEL) uniform sampler2D panel;
layout(push_constant) uniform PushBlock { HudPush pc; };
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 color;

void main() {
    // Premultiplied: scaling all four channels fades the panel without changing its hue.
    color = texture(panel, uv) * pc.opacity.x;
}
