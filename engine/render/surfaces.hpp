// The surface pass (issue 13): glTF meshes uploaded once, drawn by a graphics pipeline into both
// eyes at once (multiview) into StereoTargets::surfaces, which every ray caster and the composite
// read: rays stop at their eye's surface and composite over its colour (docs/method.md, "Surfaces").
#pragma once
#include "mesh/mesh.hpp"
#include "shaders/mesh.h"
#include "vk/pipeline.hpp"
#include <memory>
#include <span>
#include <vector>

namespace sc::render {

class SurfaceScene {
  public:
    SurfaceScene(const gpu::Context& ctx, std::vector<mesh::Mesh> meshes);
    SurfaceScene(const SurfaceScene&) = delete;
    SurfaceScene& operator=(const SurfaceScene&) = delete;

    const std::vector<mesh::Mesh>& meshes() const { return meshes_; }
    std::size_t triangles() const;
    std::uint64_t memoryBytes() const;

    // Draws every mesh for both eyes into `surfaces` (RGBA32F, 2 layers) with `depth` (D32, 2 layers),
    // leaving `surfaces` in GENERAL, visible to compute reads.
    // eyeViews, depthViews: one 2D view of each eye's layer, for drawing the eyes one by one.
    void record(vk::CommandBuffer cmd, const shader::MeshUniforms& view, gpu::Image& surfaces,
                gpu::Image& depth, std::span<const vk::raii::ImageView> eyeViews,
                std::span<const vk::raii::ImageView> depthViews);
    bool multiview() const { return multiview_; }

  private:
    struct Uploaded {
        gpu::Buffer vertices, indices;
        std::vector<gpu::Image> textures;
        std::vector<vk::DescriptorSet> sets; // per material
    };
    void drawMeshes(vk::CommandBuffer cmd, float eye);
    const gpu::Context& ctx_;
    std::vector<mesh::Mesh> meshes_;
    bool multiview_ = true;
    gpu::Buffer view_;
    gpu::Image white_; // the texture of materials without one
    vk::raii::Sampler sampler_{nullptr};
    std::unique_ptr<gpu::PipelineLayout> layout_;
    std::unique_ptr<gpu::GraphicsPipeline> pipeline_;
    std::unique_ptr<gpu::DescriptorPool> pool_;
    std::vector<Uploaded> uploaded_;
};

} // namespace sc::render
