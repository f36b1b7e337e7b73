// The preview's control panel (Dear ImGui, Debian's libimgui-dev 1.86): drawn once per frame into an
// offscreen RGBA8 image by a small renderer of ImGui's draw lists (ImGui's Vulkan backend crashed
// lavapipe at 4-lane vectors, notes §17), then composited into each eye's half of the
// swapchain image at a depth, with that depth's disparity and the profile's off-axis shift, so that
// in a headset it floats in front of the volume instead of at infinity (docs/hud.md).
//
// Input is the preview's: GLFW events are mapped into the panel's pixels (either eye's copy may be
// clicked), so ImGui's GLFW backend, which assumes a panel in window pixels, is not used.
#pragma once
#include "stereo/rig.hpp"
#include "vk/context.hpp"
#include "vk/pipeline.hpp"
#include <glm/vec2.hpp>
#include <memory>
#include <optional>

struct ImGuiContext; // imgui.h's, at global scope
struct ImDrawData;

namespace sc::present {

// Where the panel shows in the window: the same size in both halves (a fronto-parallel panel seen
// by parallel eyes), shifted by the disparity of its depth.
struct PanelPlacement {
    double depth = 0;          // eye-space z of the panel, metres of the rig
    glm::dvec2 size{0};        // window pixels
    glm::dvec2 leftOrigin{0};  // top-left corner in the left half's pixels
    glm::dvec2 rightOrigin{0}; // in the right half's pixels
    double disparity() const { return leftOrigin.x - rightOrigin.x; }
};

// The right copy is shifted left of the left one by the rig's shift(depth) = k (e / z + c), scaled
// from the rig's eye width to the half's width and rounded to whole pixels; the copy further left
// has its corner at `anchor` (a fraction of the half).
PanelPlacement placePanel(const stereo::StereoRig& rig, glm::dvec2 half, glm::dvec2 size, double depth,
                          glm::dvec2 anchor = {0.04, 0.06});

// The nearest the panel comes (metres): nearer, eyes converge uncomfortably, and at the Vive's
// size its disparity pushes a copy out of its half. --hud-depth is held to it too.
inline constexpr double kNearestPanel = 0.3;

// The default depth: just in front of the volume (framed: the first look framed its content), and
// never nearer than kNearestPanel.
double defaultPanelDepth(const stereo::StereoRig& rig, bool framed);

class Hud {
  public:
    // `targetFormat`: the swapchain's format, which the composite draws into.
    Hud(const gpu::Context& ctx, vk::Format targetFormat, glm::uvec2 panelSize);
    ~Hud();
    Hud(const Hud&) = delete;
    Hud& operator=(const Hud&) = delete;

    glm::uvec2 panelSize() const { return size_; }
    vk::Format targetFormat() const { return targetFormat_; }
    void place(const PanelPlacement& p) { placement_ = p; }
    const PanelPlacement& placement() const { return placement_; }
    // A window position (pixels, both halves of width `halfWidth`) -> panel pixels, if on the panel.
    bool toPanel(glm::dvec2 window, double halfWidth, glm::dvec2& panel) const;

    // Input for the next frame, in panel pixels (off the panel: any position outside it).
    // `frameSeconds`: the frame time, which stretches the double-click window (presses reach
    // ImGui one per frame).
    void mouse(glm::dvec2 panel, bool left, bool right, double wheel, double frameSeconds);

    void newFrame(double dtSeconds);    // ImGui::NewFrame at the panel's size
    void endFrame();                    // ImGui::Render
    void record(vk::CommandBuffer cmd); // the draw data -> the panel image, left ready to sample
    // The panel into both halves of `target` (COLOR_ATTACHMENT_OPTIMAL, loaded and stored).
    void recordComposite(vk::CommandBuffer cmd, vk::ImageView target, vk::Extent2D extent);

  private:
    const gpu::Context& ctx_;
    glm::uvec2 size_;
    PanelPlacement placement_;
    vk::Format targetFormat_;
    void upload(const ImDrawData& data);
    gpu::Image panel_, font_;
    vk::raii::Sampler sampler_{nullptr}, fontSampler_{nullptr};
    std::unique_ptr<gpu::PipelineLayout> layout_, imguiLayout_;
    std::unique_ptr<gpu::GraphicsPipeline> pipeline_, imguiPipeline_;
    std::unique_ptr<gpu::DescriptorPool> pool_;
    vk::DescriptorSet set_, fontSet_;
    std::optional<gpu::Buffer> vertices_, indices_;
    ::ImGuiContext* imgui_ = nullptr;
};

} // namespace sc::present
