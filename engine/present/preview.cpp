#include "present/preview.hpp"
#include "io/image_io.hpp"
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "vk/swapchain.hpp"
#include "vk/sync.hpp"
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace sc::present {
namespace {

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

struct Input {
    bool resized = false, dragging = false, tilting = false; // left drag orbits, middle drag tilts the cut
    double lastX = 0, lastY = 0, dx = 0, dy = 0, wheel = 0, tiltX = 0, tiltY = 0;
    std::vector<int> keys;
};

// Interactive state that the keys change.
struct View {
    render::Mode mode;
    std::size_t shadingIndex = 0, tfIndex = 0;
    bool autoRotate, swapEyes = false, manualLayers = false;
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
};

const render::ShadingOptions kShadings[] = {{render::ShadingModel::None},
                                            {render::ShadingModel::Phong},
                                            {render::ShadingModel::Shadow},
                                            {render::ShadingModel::AmbientOcclusion},
                                            {render::ShadingModel::Random, 16}};

int keyForChar(char c) {
    if (c == '=' || c == '+') return GLFW_KEY_EQUAL;
    if (c == '-') return GLFW_KEY_MINUS;
    if (c == ' ') return GLFW_KEY_SPACE;
    if (c == '[') return GLFW_KEY_LEFT_BRACKET;
    if (c == ']') return GLFW_KEY_RIGHT_BRACKET;
    if (std::isalpha(static_cast<unsigned char>(c)))
        return GLFW_KEY_A + (std::toupper(static_cast<unsigned char>(c)) - 'A');
    inputError(std::string("--keys: no key for '") + c + "'");
}

void installCallbacks(GLFWwindow* window, Input& input) {
    glfwSetWindowUserPointer(window, &input);
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) {
        static_cast<Input*>(glfwGetWindowUserPointer(w))->resized = true;
    });
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        if (button == GLFW_MOUSE_BUTTON_LEFT) in->dragging = action == GLFW_PRESS;
        if (button == GLFW_MOUSE_BUTTON_MIDDLE) in->tilting = action == GLFW_PRESS;
        glfwGetCursorPos(w, &in->lastX, &in->lastY);
    });
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        if (in->dragging) in->dx += x - in->lastX, in->dy += y - in->lastY;
        if (in->tilting) in->tiltX += x - in->lastX, in->tiltY += y - in->lastY;
        in->lastX = x, in->lastY = y;
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double y) {
        static_cast<Input*>(glfwGetWindowUserPointer(w))->wheel += y;
    });
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
        if (action == GLFW_PRESS) static_cast<Input*>(glfwGetWindowUserPointer(w))->keys.push_back(key);
    });
}

gpu::Context makeContext(const PreviewOptions& o) {
    std::uint32_t count = 0;
    const char** exts = glfwGetRequiredInstanceExtensions(&count);
    gpu::ContextOptions co{.validation = o.validation, .device = o.device};
    co.instanceExtensions.assign(exts, exts + count);
    co.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    return gpu::Context(co);
}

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
    bool handleKeys(); // true: the targets need a rebuild
    void collectTimes();
    bool frame(std::uint32_t index);
    void recordPresent(vk::CommandBuffer cmd, render::Mode mode, std::uint32_t image, bool takeShot);
    void saveScreenshot();
    void measureAgainstTwoPass(render::Mode mode, const render::FrameSetup& setup);
    void updateTitle();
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
        rendered_; // one per swapchain image: reused only after that image returns
    std::optional<gpu::Buffer> shot_;
    Times times_;
    bool pending_ = false;
    render::Mode pendingMode_;
    std::chrono::steady_clock::time_point frameStart_ = std::chrono::steady_clock::now();
};

Preview::Preview(const PreviewOptions& o)
    : o_(o),
      loaded_(render::loadScene({.volume = o.volume, .tf = o.tf, .window = o.window, .maxDim = o.maxDim})),
      profile_(stereo::loadHmdProfile(o.hmd)), ctx_(makeContext(o)), windowW_(int(2 * profile_.width)),
      windowH_(int(profile_.height)),
      window_((glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API),
               glfwCreateWindow(windowW_, windowH_, "stereocast-preview", nullptr, nullptr))),
      windowGuard_{window_}, view_{.mode = o.mode, .autoRotate = o.autoRotate}, shading_(o.shading),
      improvements_(o.improvements), clip_(o.clip), pipelines_(ctx_),
      scene_(ctx_, loaded_.volume, loaded_.tf), pendingMode_(o.mode) {
    if (!window_)
        deviceLimitError("cannot create a " + std::to_string(windowW_) + "x" + std::to_string(windowH_) +
                         " window");
    installCallbacks(window_, input_);
    VkSurfaceKHR rawSurface = VK_NULL_HANDLE;
    SC_VK_CHECK(glfwCreateWindowSurface(*ctx_.instance(), window_, nullptr, &rawSurface));
    int fbw = 0, fbh = 0;
    glfwGetFramebufferSize(window_, &fbw, &fbh);
    swapchain_ = std::make_unique<gpu::Swapchain>(ctx_, vk::raii::SurfaceKHR(ctx_.instance(), rawSurface),
                                                  gpu::parsePresentMode(o.present),
                                                  vk::Extent2D{std::uint32_t(fbw), std::uint32_t(fbh)});
    auto blit = vk::FormatFeatureFlagBits::eBlitDst;
    if ((ctx_.physicalDevice().getFormatProperties(swapchain_->format()).optimalTilingFeatures & blit) !=
        blit)
        deviceLimitError(ctx_.deviceName() + " cannot blit into the swapchain format " +
                         vk::to_string(swapchain_->format()));
    // Eye images at a fraction of the panel size; the blit scales them to the window.
    eyeW_ = std::max(16u, std::uint32_t(std::lround(o.scale * profile_.width)));
    eyeH_ = std::max(16u, std::uint32_t(std::lround(o.scale * profile_.height)));
    for (std::size_t i = 0; i < tfs_.size(); ++i)
        if (tfs_[i] == loaded_.tf.name() || tfs_[i] == o.tf) view_.tfIndex = i;
    reframe();
    for (const auto& file : o.meshes)
        meshes_.push_back(mesh::loadGltf(file, o.meshUnits));
    if (!meshes_.empty()) surfaces_.emplace(ctx_, meshes_);
    if (!o.shadingGiven)
        shading_.model = loaded_.look.shade ? render::ShadingModel::Phong : render::ShadingModel::None;
    std::fprintf(stderr, "stereocast-preview: %s\n",
                 render::describeFirstLook(loaded_, shading_.model != render::ShadingModel::None).c_str());
    for (std::size_t i = 0; i < std::size(kShadings); ++i)
        if (kShadings[i].model == shading_.model) view_.shadingIndex = i;
    if (o.layers) view_.manualLayers = true, view_.layers = *o.layers;
    rebuildTargets();
    pool_ =
        SC_VK(ctx_.device().createCommandPool({.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                               .queueFamilyIndex = ctx_.queueFamily()}));
    cmds_ = SC_VK(vk::raii::CommandBuffers(
        ctx_.device(),
        {.commandPool = *pool_, .level = vk::CommandBufferLevel::ePrimary, .commandBufferCount = 1}));
    fence_ = SC_VK(ctx_.device().createFence({.flags = vk::FenceCreateFlagBits::eSignaled}));
    acquired_ = SC_VK(ctx_.device().createSemaphore({}));
    for (std::uint32_t i = 0; i < swapchain_->imageCount(); ++i)
        rendered_.push_back(SC_VK(ctx_.device().createSemaphore({})));
}

stereo::StereoRig Preview::makeRig() const {
    stereo::RigOptions ro;
    ro.width = eyeW_;
    ro.height = eyeH_;
    stereo::StereoRig base(profile_, ro); // h and the estimate for the default placement
    ro.nearPlane = base.nearPlane();
    ro.layers = view_.manualLayers ? view_.layers : base.estimatedLayers(); // the bound for any zoom
    ro.distance = base.distance() * view_.distanceScale;
    return stereo::StereoRig(profile_, ro);
}

// L or the size changed: new targets for the same scene and pipelines (the volume stays uploaded).
void Preview::rebuildTargets() {
    rig_.emplace(makeRig());
    if (!view_.manualLayers) view_.layers = rig_->layers();
    auto options = render::rendererOptionsFor(*rig_, true, true);
    options.surfaces = surfaces_.has_value();
    if (renderer_)
        renderer_->resize(options);
    else
        renderer_ = std::make_unique<render::Renderer>(ctx_, pipelines_, scene_, options);
    if (surfaces_) renderer_->setSurfaces(&*surfaces_);
    ++targetBuilds_;
}

bool Preview::handleKeys() {
    bool rebuild = false;
    for (int key : input_.keys) {
        switch (key) {
        case GLFW_KEY_ESCAPE:
        case GLFW_KEY_Q:
            glfwSetWindowShouldClose(window_, GLFW_TRUE);
            break;
        case GLFW_KEY_SPACE:
            view_.autoRotate = !view_.autoRotate;
            break;
        case GLFW_KEY_M: // hybrid -> layers -> fused -> two-pass -> hybrid
            view_.mode = view_.mode == render::Mode::Hybrid   ? render::Mode::Layers
                         : view_.mode == render::Mode::Layers ? render::Mode::Fused
                         : view_.mode == render::Mode::Fused  ? render::Mode::TwoPass
                                                              : render::Mode::Hybrid;
            break;
        case GLFW_KEY_G:
            showMeshes_ = !showMeshes_;
            std::fprintf(stderr, "stereocast-preview: surfaces %s\n",
                         showMeshes_ && surfaces_ ? "shown" : "hidden");
            break;
        case GLFW_KEY_R:
            improvements_.stereoErt = !improvements_.stereoErt;
            break;
        case GLFW_KEY_P:
            improvements_.pathCorrection = !improvements_.pathCorrection;
            break;
        case GLFW_KEY_X:
            improvements_.subpixel = !improvements_.subpixel;
            break;
        case GLFW_KEY_S:
            view_.shadingIndex = (view_.shadingIndex + 1) % std::size(kShadings);
            shading_ = kShadings[view_.shadingIndex];
            break;
        case GLFW_KEY_T:
            view_.tfIndex = (view_.tfIndex + 1) % tfs_.size();
            SC_VK(ctx_.device().waitIdle());
            loaded_.tf = TransferFunction::load(tfs_[view_.tfIndex]);
            scene_.setTransferFunction(loaded_.tf);
            reframe();
            break;
        case GLFW_KEY_E:
            view_.swapEyes = !view_.swapEyes;
            break;
        case GLFW_KEY_C:
            toggleCut();
            break;
        case GLFW_KEY_LEFT_BRACKET:
        case GLFW_KEY_RIGHT_BRACKET:
            moveCut(key == GLFW_KEY_RIGHT_BRACKET ? 1.0 : -1.0);
            break;
        case GLFW_KEY_L:
            view_.manualLayers = !view_.manualLayers, rebuild = true;
            break;
        case GLFW_KEY_EQUAL:
        case GLFW_KEY_KP_ADD:
            view_.manualLayers = true, view_.layers = std::min(2048u, view_.layers + 1), rebuild = true;
            break;
        case GLFW_KEY_MINUS:
        case GLFW_KEY_KP_SUBTRACT:
            view_.manualLayers = true, view_.layers = std::max(2u, view_.layers - 1), rebuild = true;
            break;
        default:
            break;
        }
    }
    input_.keys.clear();
    return rebuild;
}

void Preview::collectTimes() {
    if (!pending_) return;
    auto t = renderer_->times(pendingMode_);
    if (pendingMode_ == render::Mode::TwoPass)
        times_.left = t.leftMs, times_.right = t.rightMs;
    else {
        times_.stereo = t.stereoMs, times_.cast = t.castMs, times_.composite = t.compositeMs;
        times_.recast = t.recastMs, times_.recastPixels = t.recastPixels;
    }
    pending_ = false;
}

// Blits both eyes side by side into swapchain image `image` (and into the screenshot buffer).
void Preview::recordPresent(vk::CommandBuffer cmd, render::Mode mode, std::uint32_t image, bool takeShot) {
    gpu::Image& left = renderer_->leftImage();
    gpu::Image& right = renderer_->rightImage(mode);
    vk::Image target = swapchain_->image(image);
    vk::Extent2D ext = swapchain_->extent();
    using gpu::access::transferRead, gpu::access::transferWrite;
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(left, vk::ImageLayout::eTransferSrcOptimal, gpu::access::computeWrite,
                                transferRead),
              gpu::imageBarrier(right, vk::ImageLayout::eTransferSrcOptimal, gpu::access::computeWrite,
                                transferRead),
              gpu::rawImageBarrier(target, vk::ImageLayout::eUndefined, vk::ImageLayout::eTransferDstOptimal,
                                   {vk::PipelineStageFlagBits2::eTransfer, vk::AccessFlagBits2::eNone},
                                   transferWrite)});
    auto blit = [&](const gpu::Image& src, std::int32_t x0, std::int32_t x1) {
        vk::ImageBlit region{.srcSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                             .srcOffsets = std::array<vk::Offset3D, 2>{vk::Offset3D{0, 0, 0},
                                                                       vk::Offset3D{std::int32_t(eyeW_),
                                                                                    std::int32_t(eyeH_), 1}},
                             .dstSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                             .dstOffsets = std::array<vk::Offset3D, 2>{
                                 vk::Offset3D{x0, 0, 0}, vk::Offset3D{x1, std::int32_t(ext.height), 1}}};
        cmd.blitImage(src.handle(), vk::ImageLayout::eTransferSrcOptimal, target,
                      vk::ImageLayout::eTransferDstOptimal, region, vk::Filter::eLinear);
    };
    std::int32_t half = std::int32_t(ext.width / 2);
    blit(view_.swapEyes ? right : left, 0, half);
    blit(view_.swapEyes ? left : right, half, std::int32_t(ext.width));
    vk::ImageLayout last = vk::ImageLayout::eTransferDstOptimal;
    gpu::Access lastAccess = transferWrite;
    if (takeShot) {
        gpu::pipelineBarrier(cmd, {gpu::rawImageBarrier(target, last, vk::ImageLayout::eTransferSrcOptimal,
                                                        transferWrite, transferRead)});
        vk::BufferImageCopy copy{.imageSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                 .imageExtent = {ext.width, ext.height, 1}};
        cmd.copyImageToBuffer(target, vk::ImageLayout::eTransferSrcOptimal, shot_->handle(), copy);
        gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(*shot_, transferWrite, gpu::access::hostRead)});
        last = vk::ImageLayout::eTransferSrcOptimal;
        lastAccess = transferRead;
    }
    gpu::pipelineBarrier(
        cmd,
        {gpu::rawImageBarrier(target, last, vk::ImageLayout::ePresentSrcKHR, lastAccess, gpu::access::none),
         gpu::imageBarrier(left, vk::ImageLayout::eGeneral, transferRead, gpu::access::computeReadWrite),
         gpu::imageBarrier(right, vk::ImageLayout::eGeneral, transferRead, gpu::access::computeReadWrite)});
}

void Preview::saveScreenshot() {
    ctx_.waitFence(*fence_);
    vk::Extent2D ext = swapchain_->extent();
    ImageRGBA img(ext.width, ext.height);
    const auto* p = static_cast<const std::uint8_t*>(shot_->mapped());
    bool bgra = swapchain_->format() == vk::Format::eB8G8R8A8Unorm ||
                swapchain_->format() == vk::Format::eB8G8R8A8Srgb;
    for (std::size_t i = 0; i < img.pixels.size(); ++i) {
        const std::uint8_t* q = p + 4 * i;
        img.pixels[i] =
            bgra ? glm::vec4(q[2], q[1], q[0], 255) / 255.0f : glm::vec4(q[0], q[1], q[2], 255) / 255.0f;
    }
    io::writePng(o_.screenshot, img);
    std::fprintf(stderr, "stereocast-preview: wrote %s (%ux%u)\n", o_.screenshot.c_str(), ext.width,
                 ext.height);
}

// C: cuts off and on. With no cut given, the first press adds a plane through the volume's centre,
// across its slice axis (k), that keeps the higher half: at the start view of a volume without an
// orientation, the far half, so the inside opens.
void Preview::toggleCut() {
    if (!clip_.box && clip_.planes.empty()) {
        glm::dmat4 m = textureToPhysical(loaded_.volume);
        glm::dvec3 centre(m * glm::dvec4(0.5, 0.5, 0.5, 1.0)), forward = glm::normalize(glm::dvec3(m[2]));
        clip_.planes.push_back(glm::dvec4(forward, -glm::dot(forward, centre)));
        clip_.enabled = true;
    } else {
        clip_.enabled = !clip_.enabled;
    }
    std::fprintf(stderr, "stereocast-preview: cuts %s\n", clip_.enabled ? "on" : "off");
}

// [ and ]: the active plane moves by 2% of the volume's diagonal along its normal.
void Preview::moveCut(double steps) {
    if (clip_.planes.empty()) return;
    glm::dmat4 m = textureToPhysical(loaded_.volume);
    double diagonal =
        glm::length(glm::dvec3(m * glm::dvec4(1, 1, 1, 1)) - glm::dvec3(m * glm::dvec4(0, 0, 0, 1)));
    view_.cutOffset += 0.02 * diagonal * steps;
    std::fprintf(stderr, "stereocast-preview: cut plane moved to %.1f along its normal\n", view_.cutOffset);
}

render::ClipOptions Preview::currentClip() const {
    render::ClipOptions clip = clip_;
    if (!clip.planes.empty())
        clip.planes.back() = render::movedPlane(clip.planes.back(), view_.cutOffset, view_.cutTilt);
    return clip;
}

// One frame: input, the stereo pair, the blit, present. False when the swapchain needs recreating.
bool Preview::frame(std::uint32_t n) {
    if (n >= 1 && n <= o_.keys.size()) input_.keys.push_back(keyForChar(o_.keys[n - 1]));
    bool rebuild = handleKeys();
    view_.angle += input_.dx * 0.3 + (view_.autoRotate ? 1.0 : 0.0);
    view_.pitch = std::clamp(view_.pitch + input_.dy * 0.3, -89.0, 89.0);
    view_.cutTilt += glm::dvec2(input_.tiltX, input_.tiltY) * 0.3;
    input_.tiltX = input_.tiltY = 0;
    if (input_.wheel != 0)
        view_.distanceScale = std::clamp(view_.distanceScale * std::pow(0.9, input_.wheel), 0.3, 5.0);
    bool zoomed = input_.wheel != 0;
    input_.dx = input_.dy = input_.wheel = 0;

    // The previous frame must be done before its resources are reused.
    ctx_.waitFence(*fence_);
    collectTimes();
    if (rebuild) rebuildTargets();
    renderer_->setImprovements(improvements_);
    if (zoomed) rig_.emplace(makeRig());
    auto index = swapchain_->acquire(*acquired_);
    if (!index) return false;
    render::FrameOptions fo{.angleDeg = view_.angle,
                            .pitchDeg = view_.pitch,
                            .window = render::chooseWindow(o_.window, loaded_.tf, loaded_.volume),
                            .shading = shading_,
                            .content = content_,
                            .clip = currentClip(),
                            .surfaces = surfaces_ && showMeshes_};
    render::FrameSetup setup = render::makeFrame(*rig_, loaded_.volume, fo);
    // In a stereo mode a two-pass frame every 16 keeps T_left and T_right (for V) current; it is not shown.
    render::Mode mode = view_.mode;
    if (mode != render::Mode::TwoPass && n % 16 == 8) measureAgainstTwoPass(mode, setup);
    bool takeShot = !o_.screenshot.empty() && o_.frames != 0 && n + 1 == o_.frames;
    vk::Extent2D ext = swapchain_->extent();
    if (takeShot && (!shot_ || shot_->size() < vk::DeviceSize(ext.width) * ext.height * 4))
        shot_.emplace(ctx_, vk::DeviceSize(ext.width) * ext.height * 4, vk::BufferUsageFlagBits::eTransferDst,
                      true, "screenshot");
    vk::CommandBuffer cmd = *cmds_[0];
    cmd.reset();
    cmd.begin({.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    renderer_->record(cmd, mode, setup);
    recordPresent(cmd, mode, *index, takeShot);
    cmd.end();
    ctx_.device().resetFences(*fence_);
    vk::SemaphoreSubmitInfo wait{.semaphore = *acquired_, .stageMask = vk::PipelineStageFlagBits2::eTransfer};
    vk::SemaphoreSubmitInfo signal{.semaphore = *rendered_[*index],
                                   .stageMask = vk::PipelineStageFlagBits2::eAllCommands};
    vk::CommandBufferSubmitInfo cmdInfo{.commandBuffer = cmd};
    ctx_.submit(vk::SubmitInfo2{.waitSemaphoreInfoCount = 1,
                                .pWaitSemaphoreInfos = &wait,
                                .commandBufferInfoCount = 1,
                                .pCommandBufferInfos = &cmdInfo,
                                .signalSemaphoreInfoCount = 1,
                                .pSignalSemaphoreInfos = &signal},
                *fence_);
    pending_ = true;
    pendingMode_ = mode;
    bool presented = swapchain_->present(*index, *rendered_[*index]);
    if (takeShot) saveScreenshot();
    return presented;
}

// T_left and T_right (for V), and the stereo right eye's DSSIM and holes figure against the two-pass
// right eye of the same pose: both rendered here, read back and compared (not shown).
void Preview::measureAgainstTwoPass(render::Mode mode, const render::FrameSetup& setup) {
    auto t = renderer_->render(render::Mode::TwoPass, setup);
    times_.left = t.leftMs, times_.right = t.rightMs;
    renderer_->render(mode, setup);
    ImageRGBA reference = renderer_->readRight(render::Mode::TwoPass), right = renderer_->readRight(mode);
    times_.holes25 = metrics::holes(right, reference).over25;
    times_.dssim =
        reference.width >= 8 && reference.height >= 8 ? metrics::dssim(right, reference).dssim : 0.0;
}

void Preview::updateTitle() {
    auto now = std::chrono::steady_clock::now();
    double dt = std::chrono::duration<double>(now - frameStart_).count();
    frameStart_ = now;
    times_.fps = times_.fps == 0 ? 1.0 / dt : 0.9 * times_.fps + 0.1 / dt;
    const Times& t = times_;
    double v = t.right > 0 && t.stereo > 0 ? render::speedup(t.stereo, t.left, t.right) : 0.0;
    const char* shading = render::shadingModelName(shading_.model);
    std::string device = ctx_.deviceName();
    char fidelity[96] = "";
    if (t.holes25 && view_.mode != render::Mode::TwoPass)
        std::snprintf(fidelity, sizeof fidelity, " | DSSIM %.2f%% holes %.2f%%",
                      100.0 * t.dssim.value_or(0.0), 100.0 * *t.holes25);
    char title[640];
    if (view_.mode == render::Mode::Hybrid)
        std::snprintf(
            title, sizeof title,
            "stereocast-preview | hybrid | cast %.1f ms, composite %.1f ms, recast %.1f ms (%.1f%%), stereo "
            "%.1f ms | left %.1f ms, right %.1f ms | V %.2f%s | L %u%s h %.3f m | %s | %s | %.1f fps",
            t.cast, t.composite, t.recast, 100.0 * t.recastPixels / (double(eyeW_) * double(eyeH_)), t.stereo,
            t.left, t.right, v, fidelity, rig_->layers(), view_.manualLayers ? " (manual)" : "",
            rig_->nearPlane(), shading, device.c_str(), t.fps);
    else if (view_.mode == render::Mode::Layers)
        std::snprintf(
            title, sizeof title,
            "stereocast-preview | layers | cast %.1f ms, composite %.1f ms, stereo %.1f ms | left %.1f ms, "
            "right %.1f ms | V %.2f%s | L %u%s h %.3f m | %s | %s | %.1f fps",
            t.cast, t.composite, t.stereo, t.left, t.right, v, fidelity, rig_->layers(),
            view_.manualLayers ? " (manual)" : "", rig_->nearPlane(), shading, device.c_str(), t.fps);
    else if (view_.mode == render::Mode::Fused)
        std::snprintf(
            title, sizeof title,
            "stereocast-preview | fused%s%s%s | stereo %.1f ms | left %.1f ms, right %.1f ms | V %.2f%s | "
            "h %.3f m | %u B shared | %s | %s | %.1f fps",
            improvements_.stereoErt ? " +stereo-ERT" : "", improvements_.subpixel ? " +sub-pixel" : "",
            improvements_.pathCorrection ? " +path" : "", t.stereo, t.left, t.right, v, fidelity,
            rig_->nearPlane(), renderer_->fusedSharedBytes(), shading, device.c_str(), t.fps);
    else
        std::snprintf(
            title, sizeof title,
            "stereocast-preview | two-pass | left %.1f ms, right %.1f ms | h %.3f m | %s | %s | %.1f fps",
            t.left, t.right, rig_->nearPlane(), shading, device.c_str(), t.fps);
    glfwSetWindowTitle(window_, title);
}

std::uint32_t Preview::run() {
    for (std::uint32_t n = 0; !glfwWindowShouldClose(window_) && (o_.frames == 0 || n < o_.frames); ++n) {
        glfwPollEvents();
        if (o_.resizeTest && n == 1) glfwSetWindowSize(window_, windowW_ / 2, windowH_ / 2);
        if (o_.resizeTest && n == 3) glfwSetWindowSize(window_, windowW_, windowH_);
        int fbw = 0, fbh = 0;
        glfwGetFramebufferSize(window_, &fbw, &fbh);
        while ((fbw == 0 || fbh == 0) && !glfwWindowShouldClose(window_)) { // minimised: sleep, do not spin
            glfwWaitEvents();
            glfwGetFramebufferSize(window_, &fbw, &fbh);
            input_.resized = true;
        }
        if (input_.resized) {
            ctx_.waitFence(*fence_);
            input_.resized = false;
            swapchain_->recreate({std::uint32_t(fbw), std::uint32_t(fbh)});
            rendered_.clear();
            for (std::uint32_t i = 0; i < swapchain_->imageCount(); ++i)
                rendered_.push_back(SC_VK(ctx_.device().createSemaphore({})));
        }
        if (!frame(n)) input_.resized = true;
        updateTitle();
        if (o_.frames != 0 && (n + 1) % 10 == 0)
            std::fprintf(stderr, "\rstereocast-preview: frame %u/%u  %.1f fps", n + 1, o_.frames, times_.fps);
    }
    SC_VK(ctx_.device().waitIdle());
    if (o_.frames >= 10) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "stereocast-preview: %.2f frames per second (%ux%u per eye, %s)\n", times_.fps,
                 eyeW_, eyeH_, render::modeName(view_.mode));
    if (times_.holes25)
        std::fprintf(
            stderr,
            "stereocast-preview: right eye against two-pass: DSSIM %.3f%%, holes %.3f%% of lit pixels\n",
            100.0 * times_.dssim.value_or(0.0), 100.0 * *times_.holes25);
    std::fprintf(stderr, "stereocast-preview: volume uploaded %u time(s), stereo targets built %u time(s)\n",
                 scene_.volumeUploads(), targetBuilds_);
    return ctx_.validationMessages();
}

} // namespace

std::uint32_t runPreview(const PreviewOptions& o) {
    if (!(o.scale > 0.0 && o.scale <= 4.0)) inputError("--scale must lie in (0, 4]");
    for (char c : o.keys)
        keyForChar(c); // refuse unknown keys before opening anything
    Preview preview(o);
    return preview.run();
}

} // namespace sc::present
