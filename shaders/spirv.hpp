// SPIR-V of every pipeline variant, compiled at build time and embedded (shaders/CMakeLists.txt
// generates the table). A variant is looked up by a typed key: the program and the compile-time
// switches its defines set; the file names of the variants exist in CMake alone.
#pragma once
#include <compare>
#include <cstdint>
#include <span>
#include <string_view>

namespace sc::shader {

// One GLSL source with one set of defines per value.
enum class Program : std::uint8_t {
    Raycast,         // raycast.comp, SC_REPROJECT=0: one eye (the two-pass baseline)
    RaycastLayers,   // raycast.comp, SC_REPROJECT=1: left eye + segments into the layer array
    Fused,           // fused.comp, SC_SUBPIXEL=0
    FusedSubpixel,   // fused.comp, SC_SUBPIXEL=1 (never with skipping)
    Composite,       // composite.comp, SC_HYBRID=0
    RaycastRecast,   // raycast.comp, SC_RECAST=1: the right-eye pixels of the hybrid re-cast list
    CompositeHybrid, // composite.comp, SC_HYBRID=1: also lists the pixels to re-cast
    MeshVertex,      // mesh.vert: the surface pass (a graphics pipeline, render/surfaces.cpp)
    MeshFragment,    // mesh.frag
    HudVertex,       // hud.vert: the preview's control panel composited into each eye (present/hud.cpp)
    HudFragment,     // hud.frag
    ImGuiVertex,     // imgui.vert: the panel's ImGui draw lists into the panel image
    ImGuiFragment,   // imgui.frag
};
inline constexpr int kProgramCount = 13;

// The volume's layout as the ray casts read it (volume.glsl, SC_PACKED_VOLUME 0, 1, 2): a 3D texture,
// or on a CPU device an 8- or 16-bit volume packed as an array of voxel cubes.
enum class VolumeLayout { Texture3D, Cubes8, Cubes16 };

// What the compiled code depends on: SC_SHADING (SHADING_* of shading.h), SC_SKIP and, for the ray
// casts, SC_PACKED_VOLUME (the volume's layout).
struct Variant {
    Program program = Program::Raycast;
    int shading = 0;
    bool skip = false;
    VolumeLayout volume = VolumeLayout::Texture3D;
    auto operator<=>(const Variant&) const = default;
};

struct EmbeddedShader {
    Variant variant;
    std::string_view name; // the build's file name, for debug names and messages
    std::span<const std::uint32_t> code;
};

// Every embedded variant.
std::span<const EmbeddedShader> embeddedShaders();

// The variant's entry, or nullptr when it was not built.
const EmbeddedShader* findShader(const Variant& variant);

} // namespace sc::shader
