// The compute pipelines of every program, created on first use and kept for the life of the context
// (as Granite's Device keeps its programs): renderers of any size, layer count or volume share them.
// A pipeline is found by a typed key: the embedded SPIR-V variant (program, shading, skipping) and
// the specialization constants; one PipelineLayout per program serves all its variants, so their
// descriptor sets are interchangeable.
#pragma once
#include "render/shading.hpp"
#include "shaders/spirv.hpp"
#include "vk/pipeline.hpp"
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <span>

namespace sc::render {

using shader::Program;

// The resource a binding of a program's set refers to; its descriptor type follows from it.
enum class Slot {
    Frame,       // uniform FrameUniforms
    Shading,     // uniform ShadingUniforms
    Volume,      // sampler3D, linear (the 3D texture, or a stand-in)
    VolumeCubes, // storage image array rg32ui / rgba32ui: the voxel cubes, or a stand-in (VolumeScene)
    Tf,          // sampler1D, linear
    Cells,       // usampler3D, nearest
    Eye,         // storage image: the eye the program casts (left, the two-pass or the re-cast right eye)
    Right,       // storage image: the right eye a stereo program writes (its mode's own image)
    Layers,      // storage image array: re-projection layers
    Overlap,     // storage buffer: overlapping-write counter
    Spans,       // storage image r32ui: span records
    Rows,        // storage buffer: row records
    Status,      // storage buffer: SC_STATUS_* bits of a pass (frame.h), fused loop counts (fused.h)
    Recast,      // storage buffer: the hybrid mode's re-cast list (recast.h), also its indirect dispatch
    Surfaces,    // storage image array: both eyes' surface colour and depth (mesh.h)
    MeshView,    // uniform MeshUniforms (the surface pass)
    MeshTexture, // sampler2D: a material's base colour (the surface pass)
    HudPanel,    // sampler2D: the preview's control panel or ImGui's font atlas (present/hud.cpp)
};
vk::DescriptorType descriptorType(Slot slot);

struct SlotBinding {
    std::uint32_t binding; // the *_BINDING_* number of the program's header
    Slot slot;
};

// The one binding list of each program: it builds the set layout and drives the descriptor writes.
std::span<const SlotBinding> programBindings(Program program);
// The set-layout bindings of that list.
std::vector<gpu::Binding> layoutBindings(Program program);
// The layout of a graphics program (the surface pass, the panel's composite and ImGui renderer):
// its bindings and push constants seen by both the vertex and the fragment stage.
std::unique_ptr<gpu::PipelineLayout> graphicsLayout(const gpu::Context& ctx, Program program);

// A fused pipeline's workgroup: its specialization constants (fused.h) and the subgroup size it
// requires (render/stereo_targets.hpp, fusedRingFor, chooses them for the device).
struct FusedSpec {
    int ring = 0, halfSlots = 0; // FUSED_SPEC_RING, FUSED_SPEC_HALF_SLOTS
    int workgroupSync = 0;       // FUSED_SPEC_WORKGROUP_SYNC
    int invocations = 0;         // FUSED_SPEC_INVOCATIONS
    int subgroupSize = 0, fullSubgroups = 0;
    auto operator<=>(const FusedSpec&) const = default;
};

struct PipelineKey {
    shader::Variant variant;
    int directions = 1, steps = 0; // random shading: shading.glsl constant_id 0 and 1
    int castFlags = 0; // ray casts: RAYCAST_SPEC_FLAGS (RAYCAST_FLAG_*); fused: FUSED_SPEC_COUNT_LOOPS
    FusedSpec fused;
    auto operator<=>(const PipelineKey&) const = default;
};

// The key of a ray-cast program for a frame's variant and the scene's volume layout
// (VolumeScene::volumeLayout): the ray casts add their flags, fused programs their workgroup.
PipelineKey castKey(Program program, const CastVariant& variant, shader::VolumeLayout volume,
                    int castFlags = 0, const FusedSpec& fused = {});

class PipelineCache {
  public:
    explicit PipelineCache(const gpu::Context& ctx);
    PipelineCache(const PipelineCache&) = delete;
    PipelineCache& operator=(const PipelineCache&) = delete;

    const gpu::PipelineLayout& layout(Program program);
    const gpu::ComputePipeline& pipeline(const PipelineKey& key);
    // Pipelines created so far (each key once).
    std::size_t pipelinesCreated() const { return pipelines_.size(); }

  private:
    const gpu::Context& ctx_;
    std::array<std::unique_ptr<gpu::PipelineLayout>, shader::kProgramCount> layouts_;
    std::map<PipelineKey, std::unique_ptr<gpu::ComputePipeline>> pipelines_;
};

} // namespace sc::render
