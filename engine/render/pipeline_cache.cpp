#include "render/pipeline_cache.hpp"
#include "shaders/composite.h"
#include "shaders/fused.h"
#include "shaders/hud.h"
#include "shaders/imgui.h"
#include "shaders/mesh.h"
#include "shaders/raycast.h"

namespace sc::render {
namespace {

constexpr SlotBinding kRaycast[] = {
    {RAYCAST_BINDING_FRAME, Slot::Frame},
    {RAYCAST_BINDING_VOLUME, Slot::Volume},
    {RAYCAST_BINDING_TF, Slot::Tf},
    {RAYCAST_BINDING_IMAGE, Slot::Eye},
    {RAYCAST_BINDING_SHADING, Slot::Shading},
    {RAYCAST_BINDING_CELLS, Slot::Cells},
    {RAYCAST_BINDING_STATUS, Slot::Status},
    {RAYCAST_BINDING_SURFACES, Slot::Surfaces},
    {RAYCAST_BINDING_VOLUME_CUBES, Slot::VolumeCubes},
};
constexpr SlotBinding kRaycastLayers[] = {
    {RAYCAST_BINDING_FRAME, Slot::Frame},
    {RAYCAST_BINDING_VOLUME, Slot::Volume},
    {RAYCAST_BINDING_TF, Slot::Tf},
    {RAYCAST_BINDING_IMAGE, Slot::Eye},
    {RAYCAST_BINDING_SHADING, Slot::Shading},
    {RAYCAST_BINDING_CELLS, Slot::Cells},
    {RAYCAST_BINDING_LAYERS, Slot::Layers},
    {RAYCAST_BINDING_OVERLAP, Slot::Overlap},
    {RAYCAST_BINDING_SPANS, Slot::Spans},
    {RAYCAST_BINDING_ROWS, Slot::Rows},
    {RAYCAST_BINDING_STATUS, Slot::Status},
    {RAYCAST_BINDING_SURFACES, Slot::Surfaces},
    {RAYCAST_BINDING_VOLUME_CUBES, Slot::VolumeCubes},
};
constexpr SlotBinding kFused[] = {
    {FUSED_BINDING_FRAME, Slot::Frame},     {FUSED_BINDING_VOLUME, Slot::Volume},
    {FUSED_BINDING_TF, Slot::Tf},           {FUSED_BINDING_LEFT, Slot::Eye},
    {FUSED_BINDING_SHADING, Slot::Shading}, {FUSED_BINDING_CELLS, Slot::Cells},
    {FUSED_BINDING_RIGHT, Slot::Right},     {FUSED_BINDING_SURFACES, Slot::Surfaces},
    {FUSED_BINDING_STATUS, Slot::Status},   {FUSED_BINDING_VOLUME_CUBES, Slot::VolumeCubes},
};
constexpr SlotBinding kComposite[] = {
    {COMPOSITE_BINDING_FRAME, Slot::Frame}, {COMPOSITE_BINDING_LAYERS, Slot::Layers},
    {COMPOSITE_BINDING_IMAGE, Slot::Right}, {COMPOSITE_BINDING_SPANS, Slot::Spans},
    {COMPOSITE_BINDING_ROWS, Slot::Rows},   {COMPOSITE_BINDING_SURFACES, Slot::Surfaces},
};
constexpr SlotBinding kRaycastRecast[] = {
    {RAYCAST_BINDING_FRAME, Slot::Frame},
    {RAYCAST_BINDING_VOLUME, Slot::Volume},
    {RAYCAST_BINDING_TF, Slot::Tf},
    {RAYCAST_BINDING_IMAGE, Slot::Eye},
    {RAYCAST_BINDING_SHADING, Slot::Shading},
    {RAYCAST_BINDING_CELLS, Slot::Cells},
    {RAYCAST_BINDING_STATUS, Slot::Status},
    {RAYCAST_BINDING_RECAST, Slot::Recast},
    {RAYCAST_BINDING_SURFACES, Slot::Surfaces},
    {RAYCAST_BINDING_VOLUME_CUBES, Slot::VolumeCubes},
};
constexpr SlotBinding kCompositeHybrid[] = {
    {COMPOSITE_BINDING_FRAME, Slot::Frame},       {COMPOSITE_BINDING_LAYERS, Slot::Layers},
    {COMPOSITE_BINDING_IMAGE, Slot::Right},       {COMPOSITE_BINDING_SPANS, Slot::Spans},
    {COMPOSITE_BINDING_ROWS, Slot::Rows},         {COMPOSITE_BINDING_RECAST, Slot::Recast},
    {COMPOSITE_BINDING_SURFACES, Slot::Surfaces},
};

constexpr SlotBinding kMesh[] = {
    {MESH_BINDING_VIEW, Slot::MeshView},
    {MESH_BINDING_TEXTURE, Slot::MeshTexture},
};
constexpr SlotBinding kHud[] = {
    {HUD_BINDING_PANEL, Slot::HudPanel},
};
constexpr SlotBinding kImGui[] = {
    {IMGUI_BINDING_FONT, Slot::HudPanel},
};

std::uint32_t pushBytes(Program p) {
    switch (p) {
    case Program::Raycast:
    case Program::RaycastLayers:
    case Program::RaycastRecast:
        return sizeof(shader::RaycastPush);
    case Program::Fused:
    case Program::FusedSubpixel:
        return sizeof(shader::FusedPush);
    case Program::Composite:
    case Program::CompositeHybrid:
        return sizeof(shader::CompositePush);
    case Program::MeshVertex:
    case Program::MeshFragment:
        return sizeof(shader::MeshPush);
    case Program::HudVertex:
    case Program::HudFragment:
        return sizeof(shader::HudPush);
    case Program::ImGuiVertex:
    case Program::ImGuiFragment:
        return sizeof(shader::ImGuiPush);
    }
    return 0;
}

const char* programName(Program p) {
    switch (p) {
    case Program::Raycast:
        return "raycast";
    case Program::RaycastLayers:
        return "raycast-layers";
    case Program::Fused:
        return "fused";
    case Program::FusedSubpixel:
        return "fused-subpixel";
    case Program::Composite:
        return "composite";
    case Program::RaycastRecast:
        return "raycast-recast";
    case Program::CompositeHybrid:
        return "composite-hybrid";
    case Program::MeshVertex:
    case Program::MeshFragment:
        return "mesh";
    case Program::HudVertex:
    case Program::HudFragment:
        return "hud";
    case Program::ImGuiVertex:
    case Program::ImGuiFragment:
        return "imgui";
    }
    return "?";
}

} // namespace

vk::DescriptorType descriptorType(Slot slot) {
    switch (slot) {
    case Slot::Frame:
    case Slot::Shading:
        return vk::DescriptorType::eUniformBuffer;
    case Slot::MeshView:
        return vk::DescriptorType::eUniformBuffer;
    case Slot::Volume:
    case Slot::Tf:
    case Slot::Cells:
    case Slot::MeshTexture:
    case Slot::HudPanel:
        return vk::DescriptorType::eCombinedImageSampler;
    case Slot::Surfaces:
    case Slot::VolumeCubes:
    case Slot::Eye:
    case Slot::Right:
    case Slot::Layers:
    case Slot::Spans:
        return vk::DescriptorType::eStorageImage;
    case Slot::Overlap:
    case Slot::Rows:
    case Slot::Status:
    case Slot::Recast:
        return vk::DescriptorType::eStorageBuffer;
    }
    return vk::DescriptorType::eSampler;
}

std::span<const SlotBinding> programBindings(Program p) {
    switch (p) {
    case Program::Raycast:
        return kRaycast;
    case Program::RaycastLayers:
        return kRaycastLayers;
    case Program::Fused:
    case Program::FusedSubpixel:
        return kFused;
    case Program::Composite:
        return kComposite;
    case Program::RaycastRecast:
        return kRaycastRecast;
    case Program::CompositeHybrid:
        return kCompositeHybrid;
    case Program::MeshVertex:
    case Program::MeshFragment:
        return kMesh;
    case Program::HudVertex:
    case Program::HudFragment:
        return kHud;
    case Program::ImGuiVertex:
    case Program::ImGuiFragment:
        return kImGui;
    }
    return {};
}

std::vector<gpu::Binding> layoutBindings(Program p) {
    std::vector<gpu::Binding> out;
    for (const auto& b : programBindings(p))
        out.push_back({b.binding, descriptorType(b.slot)});
    return out;
}

std::unique_ptr<gpu::PipelineLayout> graphicsLayout(const gpu::Context& ctx, Program p) {
    return std::make_unique<gpu::PipelineLayout>(ctx, programName(p), layoutBindings(p), pushBytes(p),
                                                 vk::ShaderStageFlagBits::eVertex |
                                                     vk::ShaderStageFlagBits::eFragment);
}

PipelineKey castKey(Program program, const CastVariant& v, shader::VolumeLayout volume, int castFlags,
                    const FusedSpec& fused) {
    return {.variant = {program, v.shading, v.skip, volume},
            .directions = v.directions,
            .steps = v.steps,
            .castFlags = castFlags,
            .fused = fused};
}

PipelineCache::PipelineCache(const gpu::Context& ctx) : ctx_(ctx) {}

const gpu::PipelineLayout& PipelineCache::layout(Program program) {
    if (program == Program::FusedSubpixel) program = Program::Fused; // one binding list, one layout
    auto& slot = layouts_[std::size_t(program)];
    if (!slot) {
        slot = std::make_unique<gpu::PipelineLayout>(ctx_, programName(program), layoutBindings(program),
                                                     pushBytes(program));
    }
    return *slot;
}

const gpu::ComputePipeline& PipelineCache::pipeline(const PipelineKey& key) {
    auto it = pipelines_.find(key);
    if (it != pipelines_.end()) return *it->second;
    const shader::EmbeddedShader* shader = shader::findShader(key.variant);
    if (!shader)
        throw Error(ErrorKind::Internal,
                    std::string("no embedded SPIR-V for ") + programName(key.variant.program) + " shading " +
                        std::to_string(key.variant.shading) + (key.variant.skip ? " with skipping" : "") +
                        (key.variant.volume == shader::VolumeLayout::Cubes8    ? " on 8-bit voxel cubes"
                         : key.variant.volume == shader::VolumeLayout::Cubes16 ? " on 16-bit voxel cubes"
                                                                               : ""));
    std::vector<std::int32_t> spec;
    gpu::SubgroupRequest subgroups;
    switch (key.variant.program) {
    case Program::Raycast:
    case Program::RaycastLayers:
    case Program::RaycastRecast:
        spec = {key.directions, key.steps, key.castFlags};
        break;
    case Program::Fused:
    case Program::FusedSubpixel:
        // castFlags: 1 where the fused program counts its loops (llvmpipe).
        spec = {
            key.directions,        key.steps,    key.fused.ring, key.fused.halfSlots, key.fused.workgroupSync,
            key.fused.invocations, key.castFlags};
        subgroups = {.size = std::uint32_t(key.fused.subgroupSize),
                     .fullSubgroups = key.fused.fullSubgroups != 0};
        break;
    case Program::Composite:
    case Program::CompositeHybrid:
        break;
    case Program::MeshVertex:
    case Program::MeshFragment:
    case Program::HudVertex:
    case Program::HudFragment:
    case Program::ImGuiVertex:
    case Program::ImGuiFragment:
        throw Error(ErrorKind::Internal, "the surface pass and the panel are graphics pipelines");
    }
    auto pipeline = std::make_unique<gpu::ComputePipeline>(ctx_, std::string(shader->name), shader->code,
                                                           layout(key.variant.program), spec, subgroups);
    return *pipelines_.emplace(key, std::move(pipeline)).first->second;
}

} // namespace sc::render
