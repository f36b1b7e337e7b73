#include "present/hud.hpp"
#include "render/frame_setup.hpp"
#include "render/pipeline_cache.hpp"
#include "shaders/hud.h"
#include "shaders/spirv.hpp"
#include "vk/check.hpp"
#include "vk/sync.hpp"
#include <algorithm>
#include <backends/imgui_impl_vulkan.h>
#include <cmath>
#include <imgui.h>

namespace sc::present {
namespace {

constexpr vk::Format kPanelFormat = vk::Format::eR8G8B8A8Unorm;

void checkImGuiResult(VkResult r) {
    if (r != VK_SUCCESS) SC_VK_CHECK(r);
}

// One colour attachment cleared to transparent and left for sampling. The dependencies order the
// previous frame's composite (a fragment read) before the clear and the draw before the composite.
vk::raii::RenderPass makeRenderPass(const gpu::Context& ctx) {
    vk::AttachmentDescription color{.format = kPanelFormat,
                                    .samples = vk::SampleCountFlagBits::e1,
                                    .loadOp = vk::AttachmentLoadOp::eClear,
                                    .storeOp = vk::AttachmentStoreOp::eStore,
                                    .stencilLoadOp = vk::AttachmentLoadOp::eDontCare,
                                    .stencilStoreOp = vk::AttachmentStoreOp::eDontCare,
                                    .initialLayout = vk::ImageLayout::eUndefined,
                                    .finalLayout = vk::ImageLayout::eShaderReadOnlyOptimal};
    vk::AttachmentReference ref{0, vk::ImageLayout::eColorAttachmentOptimal};
    vk::SubpassDescription subpass{.pipelineBindPoint = vk::PipelineBindPoint::eGraphics,
                                   .colorAttachmentCount = 1,
                                   .pColorAttachments = &ref};
    using S = vk::PipelineStageFlagBits;
    using A = vk::AccessFlagBits;
    vk::SubpassDependency deps[] = {{.srcSubpass = VK_SUBPASS_EXTERNAL,
                                     .dstSubpass = 0,
                                     .srcStageMask = S::eFragmentShader,
                                     .dstStageMask = S::eColorAttachmentOutput,
                                     .srcAccessMask = A::eShaderRead,
                                     .dstAccessMask = A::eColorAttachmentWrite | A::eColorAttachmentRead},
                                    {.srcSubpass = 0,
                                     .dstSubpass = VK_SUBPASS_EXTERNAL,
                                     .srcStageMask = S::eColorAttachmentOutput,
                                     .dstStageMask = S::eFragmentShader,
                                     .srcAccessMask = A::eColorAttachmentWrite,
                                     .dstAccessMask = A::eShaderRead}};
    auto pass = SC_VK(ctx.device().createRenderPass({.attachmentCount = 1,
                                                     .pAttachments = &color,
                                                     .subpassCount = 1,
                                                     .pSubpasses = &subpass,
                                                     .dependencyCount = 2,
                                                     .pDependencies = deps}));
    ctx.name(*pass, "hud-render-pass");
    return pass;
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
    return 0.95 * (rig.distance() - radius / std::sqrt(3.0));
}

Hud::Hud(const gpu::Context& ctx, vk::Format targetFormat, glm::uvec2 panelSize)
    : ctx_(ctx), size_(panelSize), targetFormat_(targetFormat) {
    using U = vk::ImageUsageFlagBits;
    panel_ = gpu::Image(
        ctx,
        {.format = kPanelFormat, .extent = {size_.x, size_.y, 1}, .usage = U::eColorAttachment | U::eSampled},
        "hud-panel");
    renderPass_ = makeRenderPass(ctx);
    vk::ImageView view = panel_.view();
    framebuffer_ = SC_VK(ctx.device().createFramebuffer({.renderPass = *renderPass_,
                                                         .attachmentCount = 1,
                                                         .pAttachments = &view,
                                                         .width = size_.x,
                                                         .height = size_.y,
                                                         .layers = 1}));
    ctx.name(*framebuffer_, "hud-framebuffer");
    vk::DescriptorPoolSize fonts{vk::DescriptorType::eCombinedImageSampler, 4};
    imguiPool_ = SC_VK(
        ctx.device().createDescriptorPool({.flags = vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet,
                                           .maxSets = 4,
                                           .poolSizeCount = 1,
                                           .pPoolSizes = &fonts}));
    ctx.name(*imguiPool_, "hud-imgui-descriptors");
    sampler_ = SC_VK(ctx.device().createSampler({.magFilter = vk::Filter::eNearest,
                                                 .minFilter = vk::Filter::eNearest,
                                                 .addressModeU = vk::SamplerAddressMode::eClampToEdge,
                                                 .addressModeV = vk::SamplerAddressMode::eClampToEdge,
                                                 .addressModeW = vk::SamplerAddressMode::eClampToEdge}));
    ctx.name(*sampler_, "hud-sampler");

    // The composite: a quad per eye sampling the panel texel for texel (nearest: the panel is drawn
    // at the window's pixel size, so text stays sharp).
    std::vector<gpu::Binding> bindings;
    for (const auto& b : render::programBindings(shader::Program::HudFragment))
        bindings.push_back({b.binding, render::descriptorType(b.slot)});
    layout_ = std::make_unique<gpu::PipelineLayout>(
        ctx, "hud", bindings, std::uint32_t(sizeof(shader::HudPush)),
        vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment);
    pipeline_ = std::make_unique<gpu::GraphicsPipeline>(
        ctx, "hud-composite",
        gpu::GraphicsDesc{.vertexCode = shader::findShader({shader::Program::HudVertex})->code,
                          .fragmentCode = shader::findShader({shader::Program::HudFragment})->code,
                          .colorFormats = std::span(&targetFormat_, 1),
                          .premultipliedBlend = true},
        *layout_);
    const gpu::PipelineLayout* sets[] = {layout_.get()};
    pool_ = std::make_unique<gpu::DescriptorPool>(ctx, sets, "hud");
    set_ = pool_->allocate(*layout_, "hud-panel");
    gpu::DescriptorWriter(set_, *layout_).sampled(HUD_BINDING_PANEL, panel_, *sampler_).commit(ctx);

    IMGUI_CHECKVERSION();
    imgui_ = ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr; // no imgui.ini in the user's folder
    io.LogFilename = nullptr;
    io.DisplaySize = ImVec2(float(size_.x), float(size_.y));
    ImGui::StyleColorsDark();
    ImGui::GetStyle().WindowRounding = 0.0f;
    ImGui_ImplVulkan_InitInfo info{};
    info.Instance = *ctx.instance();
    info.PhysicalDevice = *ctx.physicalDevice();
    info.Device = *ctx.device();
    info.QueueFamily = ctx.queueFamily();
    info.Queue = *ctx.queue();
    info.DescriptorPool = *imguiPool_;
    info.MinImageCount = 2;
    info.ImageCount = 2;
    info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
    info.CheckVkResultFn = checkImGuiResult;
    if (!ImGui_ImplVulkan_Init(&info, *renderPass_))
        throw Error(ErrorKind::Internal, "ImGui's Vulkan backend did not start");
    backend_ = true;
    ctx.submitAndWait([](vk::CommandBuffer cmd) { ImGui_ImplVulkan_CreateFontsTexture(cmd); });
    ImGui_ImplVulkan_DestroyFontUploadObjects();
}

Hud::~Hud() {
    ctx_.waitIdleNoThrow();
    if (backend_) ImGui_ImplVulkan_Shutdown();
    if (imgui_) ImGui::DestroyContext(imgui_);
}

bool Hud::toPanel(glm::dvec2 w, double halfWidth, glm::dvec2& panel) const {
    glm::dvec2 origin = w.x < halfWidth ? placement_.leftOrigin : placement_.rightOrigin;
    if (w.x >= halfWidth) w.x -= halfWidth;
    panel = w - origin;
    return panel.x >= 0 && panel.y >= 0 && panel.x < placement_.size.x && panel.y < placement_.size.y;
}

void Hud::mouse(glm::dvec2 panel, bool left, bool right, double wheel) {
    ImGuiIO& io = ImGui::GetIO();
    io.MousePos = ImVec2(float(panel.x), float(panel.y));
    io.MouseDown[0] = left;
    io.MouseDown[1] = right;
    io.MouseWheel += float(wheel);
}

bool Hud::wantsMouse() const {
    return ImGui::GetIO().WantCaptureMouse;
}

void Hud::newFrame(double dt) {
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(float(size_.x), float(size_.y));
    io.DeltaTime = float(std::clamp(dt, 1e-4, 1.0));
    ImGui_ImplVulkan_NewFrame();
    ImGui::NewFrame();
}

void Hud::endFrame() {
    ImGui::Render();
}

void Hud::record(vk::CommandBuffer cmd) {
    vk::ClearValue clear{vk::ClearColorValue{std::array<float, 4>{0.0f, 0.0f, 0.0f, 0.0f}}};
    cmd.beginRenderPass({.renderPass = *renderPass_,
                         .framebuffer = *framebuffer_,
                         .renderArea = {{0, 0}, {size_.x, size_.y}},
                         .clearValueCount = 1,
                         .pClearValues = &clear},
                        vk::SubpassContents::eInline);
    ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd);
    cmd.endRenderPass();
    panel_.layout = vk::ImageLayout::eShaderReadOnlyOptimal;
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
