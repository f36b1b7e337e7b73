#include "render/surfaces.hpp"
#include "core/debug.hpp"
#include "render/pipeline_cache.hpp"
#include "shaders/spirv.hpp"
#include "vk/sync.hpp"

namespace sc::render {

SurfaceScene::SurfaceScene(const gpu::Context& ctx, std::vector<mesh::Mesh> meshes)
    : ctx_(ctx), meshes_(std::move(meshes)) {
    if (!ctx.canDraw())
        deviceLimitError(ctx.deviceName() + " has no queue that both draws and computes; meshes need one");
    using B = vk::BufferUsageFlagBits;
    view_ = gpu::Buffer(ctx, sizeof(shader::MeshUniforms), B::eUniformBuffer, true, "mesh-view");
    white_ = gpu::Image(ctx,
                        {.format = vk::Format::eR8G8B8A8Unorm,
                         .extent = {1, 1, 1},
                         .usage = vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eTransferDst},
                        "mesh-white-texture");
    const std::uint8_t white[4] = {255, 255, 255, 255};
    gpu::uploadImage(ctx, white_, std::as_bytes(std::span(white)));
    sampler_ = SC_VK(ctx.device().createSampler({.magFilter = vk::Filter::eLinear,
                                                 .minFilter = vk::Filter::eLinear,
                                                 .addressModeU = vk::SamplerAddressMode::eRepeat,
                                                 .addressModeV = vk::SamplerAddressMode::eRepeat,
                                                 .addressModeW = vk::SamplerAddressMode::eRepeat}));
    ctx.name(*sampler_, "mesh-sampler");
    layout_ = graphicsLayout(ctx, shader::Program::MeshVertex);
    const vk::VertexInputAttributeDescription attributes[] = {
        {MESH_ATTRIBUTE_POSITION, 0, vk::Format::eR32G32B32Sfloat, offsetof(mesh::Vertex, position)},
        {MESH_ATTRIBUTE_NORMAL, 0, vk::Format::eR32G32B32Sfloat, offsetof(mesh::Vertex, normal)},
        {MESH_ATTRIBUTE_UV, 0, vk::Format::eR32G32Sfloat, offsetof(mesh::Vertex, uv)}};
    const vk::Format color = vk::Format::eR32G32B32A32Sfloat;
    multiview_ = !debug::surfaceEyesFromEnv();
    pipeline_ = std::make_unique<gpu::GraphicsPipeline>(
        ctx, "mesh",
        gpu::GraphicsDesc{.vertexCode = shader::findShader({shader::Program::MeshVertex})->code,
                          .fragmentCode = shader::findShader({shader::Program::MeshFragment})->code,
                          .attributes = attributes,
                          .vertexStride = sizeof(mesh::Vertex),
                          .colorFormats = std::span(&color, 1),
                          .depthFormat = vk::Format::eD32Sfloat,
                          .viewMask = multiview_ ? 0b11u : 0u},
        *layout_);
    std::vector<const gpu::PipelineLayout*> sets;
    for (const auto& m : meshes_)
        sets.insert(sets.end(), m.materials.size(), layout_.get());
    pool_ = std::make_unique<gpu::DescriptorPool>(ctx, sets, "mesh-materials");
    for (const auto& m : meshes_) {
        Uploaded u;
        u.vertices = gpu::Buffer(ctx, m.vertices.size() * sizeof(mesh::Vertex), B::eVertexBuffer, true,
                                 "mesh-vertices " + m.file);
        u.vertices.write(m.vertices.data(), m.vertices.size() * sizeof(mesh::Vertex));
        u.indices = gpu::Buffer(ctx, m.indices.size() * 4, B::eIndexBuffer, true, "mesh-indices " + m.file);
        u.indices.write(m.indices.data(), m.indices.size() * 4);
        for (const auto& t : m.textures) {
            u.textures.emplace_back(ctx,
                                    gpu::ImageDesc{.format = vk::Format::eR8G8B8A8Unorm,
                                                   .extent = {t.width, t.height, 1},
                                                   .usage = vk::ImageUsageFlagBits::eSampled |
                                                            vk::ImageUsageFlagBits::eTransferDst},
                                    "mesh-texture " + m.file);
            gpu::uploadImage(ctx, u.textures.back(), std::as_bytes(std::span(t.rgba)));
        }
        for (const auto& material : m.materials) {
            vk::DescriptorSet set = pool_->allocate(*layout_, "mesh-material " + material.name);
            gpu::DescriptorWriter(set, *layout_)
                .uniform(MESH_BINDING_VIEW, view_)
                .sampled(MESH_BINDING_TEXTURE,
                         material.texture >= 0 ? u.textures[std::size_t(material.texture)] : white_,
                         *sampler_)
                .commit(ctx);
            u.sets.push_back(set);
        }
        uploaded_.push_back(std::move(u));
    }
}

std::size_t SurfaceScene::triangles() const {
    std::size_t n = 0;
    for (const auto& m : meshes_)
        n += m.triangles();
    return n;
}

std::uint64_t SurfaceScene::memoryBytes() const {
    std::uint64_t n = 0;
    for (const auto& u : uploaded_) {
        n += u.vertices.allocationSize() + u.indices.allocationSize();
        for (const auto& t : u.textures)
            n += t.allocationSize();
    }
    return n;
}

void SurfaceScene::drawMeshes(vk::CommandBuffer cmd, float eye) {
    for (std::size_t k = 0; k < meshes_.size(); ++k) {
        const auto& m = meshes_[k];
        const auto& u = uploaded_[k];
        cmd.bindVertexBuffers(0, u.vertices.handle(), vk::DeviceSize(0));
        cmd.bindIndexBuffer(u.indices.handle(), 0, vk::IndexType::eUint32);
        for (const auto& d : m.draws) {
            const auto& material = m.materials[d.material];
            float cutoff = material.alphaMode == mesh::AlphaMode::Mask ? material.alphaCutoff : -1.0f;
            shader::MeshPush push{.baseColor = material.baseColor,
                                  .alpha = glm::vec4(cutoff, eye, 0.0f, 0.0f)};
            cmd.bindDescriptorSets(vk::PipelineBindPoint::eGraphics, layout_->handle(), 0, u.sets[d.material],
                                   {});
            cmd.pushConstants(layout_->handle(),
                              vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment, 0,
                              sizeof(push), &push);
            cmd.drawIndexed(d.indexCount, 1, d.firstIndex, 0, 0);
        }
    }
}

void SurfaceScene::record(vk::CommandBuffer cmd, const shader::MeshUniforms& view, gpu::Image& surfaces,
                          gpu::Image& depth, std::span<const vk::raii::ImageView> eyeViews,
                          std::span<const vk::raii::ImageView> depthViews) {
    using namespace gpu::access;
    view_.write(&view, sizeof(view));
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(surfaces, vk::ImageLayout::eGeneral, computeRead, colorAttachmentWrite),
              gpu::imageBarrier(depth, vk::ImageLayout::eDepthStencilAttachmentOptimal, depthAttachment,
                                depthAttachment)});
    const auto& e = surfaces.desc().extent;
    vk::RenderingAttachmentInfo color{.imageView = surfaces.view(),
                                      .imageLayout = vk::ImageLayout::eGeneral,
                                      .loadOp = vk::AttachmentLoadOp::eClear,
                                      .storeOp = vk::AttachmentStoreOp::eStore,
                                      .clearValue = vk::ClearValue(vk::ClearColorValue(
                                          std::array<float, 4>{0.0f, 0.0f, 0.0f, float(SC_NO_SURFACE)}))};
    vk::RenderingAttachmentInfo depthInfo{.imageView = depth.view(),
                                          .imageLayout = vk::ImageLayout::eDepthStencilAttachmentOptimal,
                                          .loadOp = vk::AttachmentLoadOp::eClear,
                                          .storeOp = vk::AttachmentStoreOp::eDontCare,
                                          .clearValue = vk::ClearValue{}.setDepthStencil({1.0f, 0})};
    // Multiview draws both eyes in one pass; otherwise each eye is one pass into its own layer.
    for (int eye = 0; eye < (multiview_ ? 1 : 2); ++eye) {
        if (!multiview_)
            color.imageView = *eyeViews[std::size_t(eye)],
            depthInfo.imageView = *depthViews[std::size_t(eye)];
        cmd.beginRendering({.renderArea = {{0, 0}, {e.width, e.height}},
                            .layerCount = 1,
                            .viewMask = multiview_ ? 0b11u : 0u,
                            .colorAttachmentCount = 1,
                            .pColorAttachments = &color,
                            .pDepthAttachment = &depthInfo});
        cmd.setViewport(0, vk::Viewport(0.0f, 0.0f, float(e.width), float(e.height), 0.0f, 1.0f));
        cmd.setScissor(0, vk::Rect2D({0, 0}, {e.width, e.height}));
        cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, pipeline_->handle());
        drawMeshes(cmd, float(eye));
        cmd.endRendering();
    }
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(surfaces, vk::ImageLayout::eGeneral, colorAttachmentWrite, computeRead)});
}

} // namespace sc::render
