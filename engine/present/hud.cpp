#include "present/hud.hpp"
#include "render/frame_setup.hpp"
#include "render/pipeline_cache.hpp"
#include "shaders/hud.h"
#include "shaders/imgui.h"
#include "shaders/spirv.hpp"
#include "vk/check.hpp"
#include "vk/sync.hpp"
#include <algorithm>
#include <cmath>
#include <imgui.h>

namespace sc::present {
namespace {

constexpr vk::Format kPanelFormat = vk::Format::eR8G8B8A8Unorm;

// The composite's read of the panel image (a fragment shader sample).
constexpr gpu::Access kFragmentRead{vk::PipelineStageFlagBits2::eFragmentShader,
                                    vk::AccessFlagBits2::eShaderSampledRead};
constexpr gpu::Access kColorWrite{vk::PipelineStageFlagBits2::eColorAttachmentOutput,
                                  vk::AccessFlagBits2::eColorAttachmentWrite};

vk::raii::Sampler clampedSampler(const gpu::Context& ctx, vk::Filter filter, const char* name) {
    auto sampler = SC_VK(ctx.device().createSampler({.magFilter = filter,
                                                     .minFilter = filter,
                                                     .addressModeU = vk::SamplerAddressMode::eClampToEdge,
                                                     .addressModeV = vk::SamplerAddressMode::eClampToEdge,
                                                     .addressModeW = vk::SamplerAddressMode::eClampToEdge}));
    ctx.name(*sampler, name);
    return sampler;
}

} // namespace

PanelPlacement placePanel(const stereo::StereoRig& rig, glm::dvec2 half, glm::dvec2 size, double depth,
                          glm::dvec2 anchor) {
    PanelPlacement p;
    p.depth = depth;
    p.size = size;
    double shift = std::round(rig.shiftPixels(depth) * half.x / double(rig.width()));
    // The copy further left sits at the anchor, so that both are whole.
    glm::dvec2 corner = glm::round(anchor * half);
    p.leftOrigin = {corner.x + std::max(0.0, shift), corner.y};
    p.rightOrigin = {p.leftOrigin.x - shift, corner.y};
    return p;
}

double defaultPanelDepth(const stereo::StereoRig& rig, bool framed) {
    // The front face of the cube inscribed in the volume's bounding sphere (the framed content's, for
    // a CT or MR): where the volume's front is at the start view, not the sphere's pole, which can lie
    // at the near plane, too close to fuse.
    double radius = framed ? render::contentRadius(rig) : rig.radius();
    // Zoomed in, the volume's front comes nearer than anyone can fuse: never nearer than
    // kNearestPanel.
    return std::max(kNearestPanel, 0.95 * (rig.distance() - radius / std::sqrt(3.0)));
}

Hud::Hud(const gpu::Context& ctx, vk::Format targetFormat, glm::uvec2 panelSize)
    : ctx_(ctx), size_(panelSize), targetFormat_(targetFormat) {
    using U = vk::ImageUsageFlagBits;
    panel_ = gpu::Image(
        ctx,
        {.format = kPanelFormat, .extent = {size_.x, size_.y, 1}, .usage = U::eColorAttachment | U::eSampled},
        "hud-panel");
    sampler_ = clampedSampler(ctx, vk::Filter::eNearest, "hud-sampler");
    fontSampler_ = clampedSampler(ctx, vk::Filter::eLinear, "hud-font-sampler");

    // The composite: a quad per eye sampling the panel texel for texel (nearest: the panel is drawn
    // at the window's pixel size, so text stays sharp).
    layout_ = render::graphicsLayout(ctx, shader::Program::HudFragment);
    pipeline_ = std::make_unique<gpu::GraphicsPipeline>(
        ctx, "hud-composite",
        gpu::GraphicsDesc{.vertexCode = shader::findShader({shader::Program::HudVertex})->code,
                          .fragmentCode = shader::findShader({shader::Program::HudFragment})->code,
                          .colorFormats = std::span(&targetFormat_, 1),
                          .blend = gpu::Blend::Premultiplied},
        *layout_);

    // ImGui's draw lists: straight-alpha triangles over a transparent clear leave premultiplied
    // colour in the panel image, which the composite blends as such.
    imguiLayout_ = render::graphicsLayout(ctx, shader::Program::ImGuiFragment);
    using V = shader::ImGuiVertex;
    const vk::VertexInputAttributeDescription attributes[] = {
        {IMGUI_ATTRIBUTE_POSITION, 0, vk::Format::eR32G32Sfloat, offsetof(V, position)},
        {IMGUI_ATTRIBUTE_UV, 0, vk::Format::eR32G32Sfloat, offsetof(V, uv)},
        {IMGUI_ATTRIBUTE_COLOR, 0, vk::Format::eR32G32B32A32Sfloat, offsetof(V, color)}};
    const vk::Format panelFormat = kPanelFormat;
    imguiPipeline_ = std::make_unique<gpu::GraphicsPipeline>(
        ctx, "imgui",
        gpu::GraphicsDesc{.vertexCode = shader::findShader({shader::Program::ImGuiVertex})->code,
                          .fragmentCode = shader::findShader({shader::Program::ImGuiFragment})->code,
                          .attributes = attributes,
                          .vertexStride = sizeof(V),
                          .colorFormats = std::span(&panelFormat, 1),
                          .blend = gpu::Blend::Straight},
        *imguiLayout_);
    const gpu::PipelineLayout* sets[] = {layout_.get(), imguiLayout_.get()};
    pool_ = std::make_unique<gpu::DescriptorPool>(ctx, sets, "hud");
    set_ = pool_->allocate(*layout_, "hud-panel");
    gpu::DescriptorWriter(set_, *layout_).sampled(HUD_BINDING_PANEL, panel_, *sampler_).commit(ctx);

    IMGUI_CHECKVERSION();
    imgui_ = ImGui::CreateContext();
    ImGui::SetCurrentContext(imgui_);
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr; // no imgui.ini in the user's folder
    io.LogFilename = nullptr;
    io.DisplaySize = ImVec2(float(size_.x), float(size_.y));
    ImGui::StyleColorsDark();
    ImGui::GetStyle().WindowRounding = 0.0f;
    // The font atlas, uploaded once.
    unsigned char* pixels = nullptr;
    int fw = 0, fh = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &fw, &fh);
    font_ = gpu::Image(ctx,
                       {.format = kPanelFormat,
                        .extent = {std::uint32_t(fw), std::uint32_t(fh), 1},
                        .usage = U::eSampled | U::eTransferDst},
                       "hud-font");
    gpu::uploadImage(ctx, font_, std::as_bytes(std::span(pixels, std::size_t(fw) * std::size_t(fh) * 4)));
    io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(std::uintptr_t(1)));
    fontSet_ = pool_->allocate(*imguiLayout_, "hud-font");
    gpu::DescriptorWriter(fontSet_, *imguiLayout_)
        .sampled(IMGUI_BINDING_FONT, font_, *fontSampler_)
        .commit(ctx);
}

Hud::~Hud() {
    ctx_.waitIdleNoThrow();
    if (imgui_) ImGui::DestroyContext(imgui_); // also clears it as the current context
}

bool Hud::toPanel(glm::dvec2 w, double halfWidth, glm::dvec2& panel) const {
    glm::dvec2 origin = w.x < halfWidth ? placement_.leftOrigin : placement_.rightOrigin;
    if (w.x >= halfWidth) w.x -= halfWidth;
    panel = w - origin;
    return panel.x >= 0 && panel.y >= 0 && panel.x < placement_.size.x && panel.y < placement_.size.y;
}

void Hud::mouse(glm::dvec2 panel, bool left, bool right, double wheel, double frameSeconds) {
    ImGui::SetCurrentContext(imgui_);
    ImGuiIO& io = ImGui::GetIO();
    // A double click is press, release, press: at least two frames apart here.
    io.MouseDoubleClickTime = float(std::max(0.3, 2.5 * frameSeconds));
    io.MousePos = ImVec2(float(panel.x), float(panel.y));
    io.MouseDown[0] = left;
    io.MouseDown[1] = right;
    io.MouseWheel += float(wheel);
}

void Hud::newFrame(double dt) {
    ImGui::SetCurrentContext(imgui_); // CreateContext makes a context current only if none is
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(float(size_.x), float(size_.y));
    io.DeltaTime = float(std::clamp(dt, 1e-4, 1.0));
    ImGui::NewFrame();
}

void Hud::endFrame() {
    ImGui::SetCurrentContext(imgui_);
    ImGui::Render();
}

// ImGui's draw data, repacked (floats, 32-bit indices) into host-visible buffers that grow as
// needed; the previous frame has completed when this one records (the preview waits for it).
void Hud::upload(const ImDrawData& data) {
    std::vector<shader::ImGuiVertex> vertices;
    std::vector<std::uint32_t> indices;
    vertices.reserve(std::size_t(data.TotalVtxCount));
    indices.reserve(std::size_t(data.TotalIdxCount));
    for (int l = 0; l < data.CmdListsCount; ++l) {
        const ImDrawList& list = *data.CmdLists[l];
        for (const ImDrawVert& v : list.VtxBuffer) {
            ImVec4 c = ImGui::ColorConvertU32ToFloat4(v.col);
            vertices.push_back({{v.pos.x, v.pos.y}, {v.uv.x, v.uv.y}, {c.x, c.y, c.z, c.w}});
        }
        for (ImDrawIdx i : list.IdxBuffer)
            indices.push_back(i);
    }
    auto grow = [&](std::optional<gpu::Buffer>& buffer, vk::DeviceSize bytes, vk::BufferUsageFlags usage,
                    const char* name) {
        if (!buffer || buffer->size() < bytes)
            buffer.emplace(ctx_, std::max<vk::DeviceSize>(2 * bytes, 64 * 1024), usage, true, name);
    };
    grow(vertices_, std::max<std::size_t>(1, vertices.size()) * sizeof(shader::ImGuiVertex),
         vk::BufferUsageFlagBits::eVertexBuffer, "hud-vertices");
    grow(indices_, std::max<std::size_t>(1, indices.size()) * 4, vk::BufferUsageFlagBits::eIndexBuffer,
         "hud-indices");
    vertices_->write(vertices.data(), vertices.size() * sizeof(shader::ImGuiVertex));
    indices_->write(indices.data(), indices.size() * 4);
}

void Hud::record(vk::CommandBuffer cmd) {
    ImGui::SetCurrentContext(imgui_);
    const ImDrawData& data = *ImGui::GetDrawData();
    upload(data);
    gpu::pipelineBarrier(cmd, {gpu::imageBarrier(panel_, vk::ImageLayout::eColorAttachmentOptimal,
                                                 kFragmentRead, kColorWrite)});
    vk::RenderingAttachmentInfo color{.imageView = panel_.view(),
                                      .imageLayout = vk::ImageLayout::eColorAttachmentOptimal,
                                      .loadOp = vk::AttachmentLoadOp::eClear,
                                      .storeOp = vk::AttachmentStoreOp::eStore,
                                      .clearValue = vk::ClearColorValue{std::array<float, 4>{0, 0, 0, 0}}};
    cmd.beginRendering({.renderArea = {{0, 0}, {size_.x, size_.y}},
                        .layerCount = 1,
                        .colorAttachmentCount = 1,
                        .pColorAttachments = &color});
    cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, imguiPipeline_->handle());
    cmd.bindDescriptorSets(vk::PipelineBindPoint::eGraphics, imguiLayout_->handle(), 0, fontSet_, {});
    cmd.bindVertexBuffers(0, vertices_->handle(), vk::DeviceSize(0));
    cmd.bindIndexBuffer(indices_->handle(), 0, vk::IndexType::eUint32);
    cmd.setViewport(0, vk::Viewport{0.0f, 0.0f, float(size_.x), float(size_.y), 0.0f, 1.0f});
    glm::vec2 scale(2.0f / data.DisplaySize.x, 2.0f / data.DisplaySize.y);
    shader::ImGuiPush push{.transform = glm::vec4(scale, -1.0f - data.DisplayPos.x * scale.x,
                                                  -1.0f - data.DisplayPos.y * scale.y)};
    cmd.pushConstants<shader::ImGuiPush>(
        imguiLayout_->handle(), vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment, 0,
        push);
    std::uint32_t vertexBase = 0, indexBase = 0;
    for (int l = 0; l < data.CmdListsCount; ++l) {
        const ImDrawList& list = *data.CmdLists[l];
        for (const ImDrawCmd& c : list.CmdBuffer) {
            // Clip rectangles in panel pixels, clamped to the panel (a scissor may not go negative).
            float x0 = std::max(0.0f, c.ClipRect.x - data.DisplayPos.x);
            float y0 = std::max(0.0f, c.ClipRect.y - data.DisplayPos.y);
            float x1 = std::min(float(size_.x), c.ClipRect.z - data.DisplayPos.x);
            float y1 = std::min(float(size_.y), c.ClipRect.w - data.DisplayPos.y);
            if (c.UserCallback || x1 <= x0 || y1 <= y0 || c.ElemCount == 0) continue;
            cmd.setScissor(0, vk::Rect2D{{std::int32_t(x0), std::int32_t(y0)},
                                         {std::uint32_t(x1 - x0), std::uint32_t(y1 - y0)}});
            cmd.drawIndexed(c.ElemCount, 1, indexBase + c.IdxOffset, std::int32_t(vertexBase + c.VtxOffset),
                            0);
        }
        vertexBase += std::uint32_t(list.VtxBuffer.Size);
        indexBase += std::uint32_t(list.IdxBuffer.Size);
    }
    cmd.endRendering();
    gpu::pipelineBarrier(cmd, {gpu::imageBarrier(panel_, vk::ImageLayout::eShaderReadOnlyOptimal, kColorWrite,
                                                 kFragmentRead)});
}

void Hud::recordComposite(vk::CommandBuffer cmd, vk::ImageView target, vk::Extent2D extent) {
    vk::RenderingAttachmentInfo color{.imageView = target,
                                      .imageLayout = vk::ImageLayout::eColorAttachmentOptimal,
                                      .loadOp = vk::AttachmentLoadOp::eLoad,
                                      .storeOp = vk::AttachmentStoreOp::eStore};
    cmd.beginRendering({.renderArea = {{0, 0}, extent},
                        .layerCount = 1,
                        .colorAttachmentCount = 1,
                        .pColorAttachments = &color});
    cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, pipeline_->handle());
    cmd.bindDescriptorSets(vk::PipelineBindPoint::eGraphics, layout_->handle(), 0, set_, {});
    std::uint32_t half = extent.width / 2;
    if (half == 0 || extent.height == 0) return; // a window one pixel wide has no halves
    for (int eye = 0; eye < 2; ++eye) {
        // Each eye's half is its own viewport and scissor: a panel pushed past the edge by its
        // disparity is cut there, not drawn into the other eye.
        vk::Viewport vp{float(eye * half), 0.0f, float(half), float(extent.height), 0.0f, 1.0f};
        vk::Rect2D scissor{{std::int32_t(eye * half), 0}, {half, extent.height}};
        cmd.setViewport(0, vp);
        cmd.setScissor(0, scissor);
        glm::dvec2 o = eye == 0 ? placement_.leftOrigin : placement_.rightOrigin;
        glm::dvec2 dims(half, extent.height);
        glm::dvec2 p0 = o / dims * 2.0 - 1.0, p1 = (o + placement_.size) / dims * 2.0 - 1.0;
        shader::HudPush push{.rect = glm::vec4(p0.x, p0.y, p1.x, p1.y), .opacity = glm::vec4(1.0f)};
        cmd.pushConstants<shader::HudPush>(
            layout_->handle(), vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment, 0,
            push);
        cmd.draw(6, 1, 0, 0);
    }
    cmd.endRendering();
}

} // namespace sc::present
