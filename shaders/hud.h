// Control panel composite (hud.vert, hud.frag): the panel, drawn once by Dear ImGui into an
// offscreen RGBA8 image, is drawn into each eye's half of the swapchain image as one textured quad
// at that eye's position for the panel's depth (present/hud.cpp, docs/hud.md). The panel image holds
// premultiplied colour (ImGui blends SRC_ALPHA over a transparent clear), so the quad blends with
// ONE, ONE_MINUS_SRC_ALPHA.
#ifndef SC_SHADERS_HUD_H
#define SC_SHADERS_HUD_H
#include "common.h"

#define HUD_BINDING_PANEL 0 // sampler2D: the panel image

SC_SHADER_NAMESPACE_BEGIN
struct HudPush {
    vec4 rect;    // the quad in the target's normalised device coordinates: x0, y0, x1, y1
    vec4 opacity; // x: the panel's opacity (1: as drawn); yzw unused
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::HudPush) == 32);
static_assert(sizeof(sc::shader::HudPush) <= SC_MAX_PUSH_CONSTANT_BYTES);
#endif

#endif
