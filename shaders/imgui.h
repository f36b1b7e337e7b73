// The control panel's own ImGui renderer (imgui.vert, imgui.frag; present/hud.cpp): ImGui's draw
// lists drawn into the offscreen panel image. Vertices are repacked to floats and indices to 32
// bits, the formats the surface pass already draws with on every driver (notes §17: ImGui's
// Vulkan backend crashed lavapipe at 4-lane vectors).
#ifndef SC_SHADERS_IMGUI_H
#define SC_SHADERS_IMGUI_H
#include "common.h"

#define IMGUI_BINDING_FONT 0 // sampler2D: ImGui's font atlas (RGBA8)

#define IMGUI_ATTRIBUTE_POSITION 0
#define IMGUI_ATTRIBUTE_UV 1
#define IMGUI_ATTRIBUTE_COLOR 2

SC_SHADER_NAMESPACE_BEGIN
struct ImGuiPush {
    vec4 transform; // panel pixels -> NDC: xy scale, zw offset
};
// One vertex as the shaders read it: position in panel pixels, atlas uv, straight-alpha colour.
struct ImGuiVertex {
    vec2 position;
    vec2 uv;
    vec4 color;
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::ImGuiPush) <= SC_MAX_PUSH_CONSTANT_BYTES);
static_assert(sizeof(sc::shader::ImGuiVertex) == 32);
#endif

#endif
