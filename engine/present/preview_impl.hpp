// The preview's internals, shared by preview.cpp (building, the frame loop, presenting) and
// preview_controls.cpp (keys, the panel, window/level, the governor, cuts). Not installed.
#pragma once
#include "io/image_io.hpp"
#include "present/governor.hpp"
#include "present/hud.hpp"
#include "present/hud_panel.hpp"
#include "present/preview.hpp"
#include "vk/swapchain.hpp"
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <chrono>
#include <fstream>
#include <functional>
#include <optional>

namespace sc::present::detail {

struct Glfw {
    Glfw() {
        if (!glfwInit())
            inputError("cannot open a window: no display (set DISPLAY, or run under xvfb-run for an "
                       "offscreen X server)");
        if (!glfwVulkanSupported()) {
            glfwTerminate();
            deviceLimitError("GLFW finds no Vulkan loader able to present to this display");
        }
    }
    ~Glfw() { glfwTerminate(); }
};

struct WindowGuard {
    GLFWwindow* w;
    ~WindowGuard() { glfwDestroyWindow(w); }
};

// Left drag orbits, middle drag tilts the cut, right drag sets window/level. A press on the panel
// goes to the panel instead: its presses and releases are queued and handed over one per frame, so
// that ImGui sees each, however fast they came.
struct Input {
    bool resized = false, dragging = false, tilting = false, windowing = false;
    double lastX = 0, lastY = 0, dx = 0, dy = 0, wheel = 0, tiltX = 0, tiltY = 0, wlX = 0, wlY = 0;
    double panelWheel = 0;
    bool panelHeld[2] = {false, false}; // a press that began on the panel (left, right)
    struct PanelEvent {
        int button; // 0 left, 1 right
        bool down;
        double x, y; // where it happened (window coordinates)
    };
    std::vector<PanelEvent> panelEvents;           // oldest first
    std::function<bool(double, double)> overPanel; // window position on the shown panel?
    std::vector<int> keys;
};

// Interactive state that the keys change.
struct View {
    render::Mode mode;
    std::size_t shadingIndex = 0, tfIndex = 0;
    bool autoRotate, swapEyes = false, manualLayers = false, hud = false;
    std::optional<glm::dvec2> window; // level, width (right drag, the panel); reset by a new preset
    std::uint32_t layers = 0;
    double angle = 0, pitch = 0, distanceScale = 1.0;
    // The active cut plane (the last --clip-plane, or one the C key adds): moved along its normal by
    // [ and ] (physical units), tilted by the middle-button drag (degrees).
    double cutOffset = 0;
    glm::dvec2 cutTilt{0.0};
};

// GPU times shown in the title, from the last completed frame of each kind.
struct Times {
    double left = 0, right = 0, stereo = 0, cast = 0, composite = 0, recast = 0, fps = 0;
    std::uint32_t recastPixels = 0;
    // Fidelity of the stereo right eye against the two-pass one, measured with the timing frame.
    std::optional<double> dssim, holes25;
    // V (eq. 10), 0 until a stereo and a two-pass frame have been timed.
    double speedup() const { return right > 0 && stereo > 0 ? render::speedup(stereo, left, right) : 0.0; }
};

inline const render::ShadingOptions kShadings[] = {{render::ShadingModel::None},
                                                   {render::ShadingModel::Phong},
                                                   {render::ShadingModel::Shadow},
                                                   {render::ShadingModel::AmbientOcclusion},
                                                   {render::ShadingModel::Random, 16}};

// A --keys character -> its GLFW key (GLFW_KEY_UNKNOWN for '.', no key); an input error otherwise.
int keyForChar(char c);

// The preview's pieces, in the order they are built and the reverse order they are destroyed.
class Preview {
  public:
    explicit Preview(const PreviewOptions& o);
    // Nothing may still be in flight when the semaphores, fence and images go (vkDeviceWaitIdle: a
    // destructor must not throw).
    ~Preview() { ctx_.waitIdleNoThrow(); }
    Preview(const Preview&) = delete;
    Preview& operator=(const Preview&) = delete;
    std::uint32_t run();

  private:
    stereo::StereoRig makeRig() const;
    void rebuildTargets();
    bool handleKeys();   // true: the targets need a rebuild
    bool collectTimes(); // true: the frame in flight had its times read
    bool frame(std::uint32_t index);
    void recordPresent(vk::CommandBuffer cmd, render::Mode mode, std::uint32_t image, bool takeShot);
    void saveScreenshot(const std::filesystem::path& path);
    void measureAgainstTwoPass(render::Mode mode, const render::FrameSetup& setup);
    void updateTitle();
    // The panel: state in, ImGui frame, changes out (true: the targets need a rebuild).
    bool drawHud(double dt);
    bool applyPanel(const PanelChanges& c);
    void selectTf(std::size_t index);
    void applyWindowDrag();
    bool govern(); // true: the governor chose another scale (rebuild)
    double shownFrameMs() const;
    void setEyeSize(double scale);
    double recastShare() const { return times_.recastPixels / (double(eyeW_) * double(eyeH_)); }
    double volumeDiagonal() const; // physical units
    void logFrame();
    void placeHud();
    glm::dvec2 toFramebuffer(glm::dvec2 window) const;
    std::filesystem::path nextShotPath();
    void toggleCut();
    void moveCut(double steps);
    render::ClipOptions currentClip() const;
    // The content box of the current TF and window (the first look's framing; docs/first-look.md).
    void reframe() {
        content_ = render::visibleBounds(loaded_.volume, loaded_.tf,
                                         render::chooseWindow(o_.window, loaded_.tf, loaded_.volume));
    }

    const PreviewOptions& o_;
    render::LoadedScene loaded_;
    std::optional<render::TextureBox> content_; // the TF-visible part of the volume, framed in the view
    stereo::HmdProfile profile_;
    std::vector<std::string> tfs_ = TransferFunction::presetNames();
    Glfw glfw_;
    gpu::Context ctx_;
    int windowW_, windowH_;
    GLFWwindow* window_;
    WindowGuard windowGuard_;
    Input input_;
    std::unique_ptr<gpu::Swapchain> swapchain_;
    std::uint32_t eyeW_, eyeH_;
    View view_;
    render::ShadingOptions shading_;
    render::Improvements improvements_;
    render::ClipOptions clip_;
    std::vector<mesh::Mesh> meshes_;
    bool showMeshes_ = true;
    render::PipelineCache pipelines_;
    render::VolumeScene scene_;
    std::optional<stereo::StereoRig> rig_;
    std::optional<render::SurfaceScene> surfaces_;
    std::unique_ptr<render::Renderer> renderer_;
    std::uint32_t targetBuilds_ = 0;
    vk::raii::CommandPool pool_{nullptr};
    vk::raii::CommandBuffers cmds_{nullptr};
    vk::raii::Fence fence_{nullptr};
    vk::raii::Semaphore acquired_{nullptr};
    std::vector<vk::raii::Semaphore>
        renderedSemaphores_; // one per swapchain image: reused only after that image returns
    std::optional<gpu::Buffer> shot_;
    Times times_;
    bool pending_ = false;
    render::Mode pendingMode_;
    std::optional<render::FrameTimes> syncTimes_; // the pending frame's, where render() drew it
    std::chrono::steady_clock::time_point frameStart_ = std::chrono::steady_clock::now();
    const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
    std::unique_ptr<Hud> hud_;
    PanelState panel_;
    PanelLayout panelLayout_;
    Histogram histogram_;
    bool placementPrinted_ = false;
    bool panelButtons_[2] = {false, false}; // as ImGui last saw them
    Governor governor_;
    Quality rendered_, pendingQuality_; // the quality of the frame being recorded, of the one in flight
    bool moving_ = true, pendingMoving_ = true;
    std::uint32_t pendingFrame_ = 0, shots_ = 0;
    bool shotRequested_ = false;
    double lastWallMs_ = 0;
    std::ofstream frameLog_;
};

} // namespace sc::present::detail
