#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "present/preview_impl.hpp"
#include "vk/sync.hpp"
#include <cmath>
#include <cstdio>
#include <cstring>

namespace sc::present {
namespace detail {
namespace {

void installCallbacks(GLFWwindow* window, Input& input) {
    glfwSetWindowUserPointer(window, &input);
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) {
        static_cast<Input*>(glfwGetWindowUserPointer(w))->resized = true;
    });
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
        // The position the cursor callback tracked, not glfwGetCursorPos: that is where the pointer
        // is now, which may be past events still queued (a press and a move in one burst).
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        bool down = action == GLFW_PRESS;
        int panelButton = button == GLFW_MOUSE_BUTTON_LEFT ? 0 : button == GLFW_MOUSE_BUTTON_RIGHT ? 1 : -1;
        if (panelButton >= 0 &&
            (down ? in->overPanel && in->overPanel(in->lastX, in->lastY) : in->panelHeld[panelButton])) {
            in->panelHeld[panelButton] = down;
            in->panelEvents.push_back({panelButton, down, in->lastX, in->lastY});
            return;
        }
        if (button == GLFW_MOUSE_BUTTON_LEFT) in->dragging = down;
        if (button == GLFW_MOUSE_BUTTON_MIDDLE) in->tilting = down;
        if (button == GLFW_MOUSE_BUTTON_RIGHT) in->windowing = down;
    });
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        if (in->dragging) in->dx += x - in->lastX, in->dy += y - in->lastY;
        if (in->tilting) in->tiltX += x - in->lastX, in->tiltY += y - in->lastY;
        if (in->windowing) in->wlX += x - in->lastX, in->wlY += y - in->lastY;
        in->lastX = x, in->lastY = y;
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double y) {
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        (in->overPanel && in->overPanel(in->lastX, in->lastY) ? in->panelWheel : in->wheel) += y;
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

} // namespace

Preview::Preview(const PreviewOptions& o)
    : o_(o),
      loaded_(render::loadScene({.volume = o.volume, .tf = o.tf, .window = o.window, .maxDim = o.maxDim})),
      profile_(stereo::loadHmdProfile(o.hmd)), ctx_(makeContext(o)), windowW_(int(2 * profile_.width)),
      windowH_(int(profile_.height)),
      window_((glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API),
               glfwCreateWindow(windowW_, windowH_, "stereocast-preview", nullptr, nullptr))),
      windowGuard_{window_}, view_{.mode = o.mode, .autoRotate = o.autoRotate}, shading_(o.shading),
      improvements_(o.improvements), clip_(o.clip), pipelines_(ctx_),
      scene_(ctx_, loaded_.volume, loaded_.tf), pendingMode_(o.mode),
      governor_(
          {.targetMs = o.targetMs.value_or(defaultTargetMs(ctx_.properties().deviceType, profile_.refreshHz)),
           .fullScale = o.scale,
           .panelWidth = profile_.width,
           .panelHeight = profile_.height}) {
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
    setEyeSize(o.scale);
    for (std::size_t i = 0; i < tfs_.size(); ++i)
        if (tfs_[i] == loaded_.tf.name() || tfs_[i] == o.tf) view_.tfIndex = i;
    reframe();
    for (const auto& file : o.meshes)
        meshes_.push_back(mesh::loadGltf(file, o.meshUnits));
    if (!meshes_.empty()) surfaces_.emplace(ctx_, meshes_);
    if (!o.shadingGiven)
        shading_.model = loaded_.look.shade ? render::ShadingModel::Phong : render::ShadingModel::None;
    std::fprintf(stderr, "stereocast-preview: %s\n",
                 render::describeFirstLook(loaded_, shading_, o.shadingGiven).c_str());
    for (std::size_t i = 0; i < std::size(kShadings); ++i)
        if (kShadings[i].model == shading_.model) view_.shadingIndex = i;
    if (o.layers) view_.manualLayers = true, view_.layers = *o.layers;
    view_.window = render::chooseWindow(o.window, loaded_.tf, loaded_.volume);
    view_.hud = o.hud;
    rendered_ = pendingQuality_ = governor_.quality();
    if (governor_.enabled())
        std::fprintf(stderr, "stereocast-preview: governor: %s\n", governor_.describe().c_str());
    else if (!o.targetMs)
        std::fprintf(stderr,
                     "stereocast-preview: governor off on %s (a CPU device); --target-ms T turns it on\n",
                     ctx_.deviceName().c_str());
    if (!o.frameLog.empty()) {
        frameLog_.open(o.frameLog);
        if (!frameLog_) inputError("--frame-log: cannot write " + o.frameLog.string());
        frameLog_ << "frame,gpu_ms,wall_ms,scale,step_factor,moving,still\n";
    }
    // The panel: 400 pixels wide, 64% of the profile's height (at least 64, at most 760), drawn at
    // the window's pixels.
    hud_ = std::make_unique<Hud>(ctx_, swapchain_->format(),
                                 glm::uvec2(400, std::clamp(profile_.height * 16 / 25, 64u, 760u)));
    histogram_ = volumeHistogram(loaded_.volume);
    input_.overPanel = [this](double x, double y) {
        glm::dvec2 local;
        return view_.hud &&
               hud_->toPanel(toFramebuffer({x, y}), double(swapchain_->extent().width / 2), local);
    };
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
        renderedSemaphores_.push_back(SC_VK(ctx_.device().createSemaphore({})));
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
    // Zooming moves the rig, not the targets (frame()): sized for any distance, as L is (makeRig).
    auto options = render::rendererOptionsForAnyDistance(*rig_, true, true);
    options.surfaces = surfaces_.has_value();
    if (renderer_)
        renderer_->resize(options);
    else
        renderer_ = std::make_unique<render::Renderer>(ctx_, pipelines_, scene_, options);
    if (surfaces_) renderer_->setSurfaces(&*surfaces_);
    ++targetBuilds_;
}

bool Preview::collectTimes() {
    if (!pending_) return false;
    auto t = syncTimes_ ? *syncTimes_ : renderer_->times(pendingMode_);
    syncTimes_.reset();
    if (pendingMode_ == render::Mode::TwoPass)
        times_.left = t.leftMs, times_.right = t.rightMs;
    else {
        times_.stereo = t.stereoMs, times_.cast = t.castMs, times_.composite = t.compositeMs;
        times_.recast = t.recastMs, times_.recastPixels = t.recastPixels;
    }
    pending_ = false;
    return true;
}

// Blits both eyes side by side into swapchain image `image` (and into the screenshot buffer).
void Preview::recordPresent(vk::CommandBuffer cmd, render::Mode mode, std::uint32_t image, bool takeShot) {
    gpu::Image& left = renderer_->leftImage();
    gpu::Image& right = renderer_->rightImage(mode);
    vk::Image target = swapchain_->image(image);
    vk::Extent2D ext = swapchain_->extent();
    using gpu::access::transferRead, gpu::access::transferWrite;
    if (view_.hud) hud_->record(cmd); // the panel image, drawn before the blits so both eyes share it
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
    if (view_.hud) {
        const gpu::Access attachment{vk::PipelineStageFlagBits2::eColorAttachmentOutput,
                                     vk::AccessFlagBits2::eColorAttachmentRead |
                                         vk::AccessFlagBits2::eColorAttachmentWrite};
        gpu::pipelineBarrier(cmd,
                             {gpu::rawImageBarrier(target, last, vk::ImageLayout::eColorAttachmentOptimal,
                                                   transferWrite, attachment)});
        hud_->recordComposite(cmd, swapchain_->view(image), ext);
        last = vk::ImageLayout::eColorAttachmentOptimal;
        lastAccess = attachment;
    }
    if (takeShot) {
        gpu::pipelineBarrier(cmd, {gpu::rawImageBarrier(target, last, vk::ImageLayout::eTransferSrcOptimal,
                                                        lastAccess, transferRead)});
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

void Preview::saveScreenshot(const std::filesystem::path& path) {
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
    io::writePng(path, img);
    std::fprintf(stderr, "stereocast-preview: wrote %s (%ux%u)\n", path.c_str(), ext.width, ext.height);
}

// One frame: input, the stereo pair, the blit, present. False when the swapchain needs recreating.
bool Preview::frame(std::uint32_t n) {
    if (n >= 1 && n <= o_.keys.size() && keyForChar(o_.keys[n - 1]) != GLFW_KEY_UNKNOWN)
        input_.keys.push_back(keyForChar(o_.keys[n - 1]));
    moving_ = !input_.keys.empty() || view_.autoRotate || input_.dx != 0 || input_.dy != 0 ||
              input_.wheel != 0 || input_.tiltX != 0 || input_.tiltY != 0;
    bool rebuild = handleKeys();
    applyWindowDrag();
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
    if (collectTimes()) {
        logFrame();
        rebuild |= govern();
    }
    if (view_.hud) rebuild |= drawHud(lastWallMs_ / 1000.0);
    if (rebuild) rebuildTargets();
    renderer_->setImprovements(improvements_);
    if (zoomed) rig_.emplace(makeRig());
    auto index = swapchain_->acquire(*acquired_);
    if (!index) return false;
    render::FrameOptions fo{.angleDeg = view_.angle,
                            .pitchDeg = view_.pitch,
                            .stepFactor = rendered_.stepFactor,
                            .window = view_.window,
                            .shading = shading_,
                            .content = content_,
                            .clip = currentClip(),
                            .surfaces = surfaces_ && showMeshes_};
    render::FrameSetup setup = render::makeFrame(*rig_, loaded_.volume, fo);
    // In a stereo mode a two-pass frame every 16 keeps T_left and T_right (for V) current; it is not shown.
    render::Mode mode = view_.mode;
    if (mode != render::Mode::TwoPass && n % 16 == 8) measureAgainstTwoPass(mode, setup);
    bool lastShot = !o_.screenshot.empty() && o_.frames != 0 && n + 1 == o_.frames;
    bool takeShot = lastShot || shotRequested_;
    vk::Extent2D ext = swapchain_->extent();
    if (takeShot && (!shot_ || shot_->size() < vk::DeviceSize(ext.width) * ext.height * 4))
        shot_.emplace(ctx_, vk::DeviceSize(ext.width) * ext.height * 4, vk::BufferUsageFlagBits::eTransferDst,
                      true, "screenshot");
    vk::CommandBuffer cmd = *cmds_[0];
    cmd.reset();
    cmd.begin({.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    // Where the renderer may have to cast a frame again (fused mode at llvmpipe's loop limit), it
    // renders on its own first and this command buffer only presents.
    if (renderer_->rendersAgainWhenCut(mode))
        syncTimes_ = renderer_->render(mode, setup);
    else
        renderer_->record(cmd, mode, setup);
    recordPresent(cmd, mode, *index, takeShot);
    cmd.end();
    ctx_.device().resetFences(*fence_);
    vk::SemaphoreSubmitInfo wait{.semaphore = *acquired_, .stageMask = vk::PipelineStageFlagBits2::eTransfer};
    vk::SemaphoreSubmitInfo signal{.semaphore = *renderedSemaphores_[*index],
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
    pendingQuality_ = rendered_, pendingMoving_ = moving_, pendingFrame_ = n;
    bool presented = swapchain_->present(*index, *renderedSemaphores_[*index]);
    if (shotRequested_) {
        // F12 in a live session: a failed write is reported, and the session goes on.
        shotRequested_ = false;
        try {
            saveScreenshot(nextShotPath());
        } catch (const Error& e) {
            std::fprintf(stderr, "stereocast-preview: screenshot not saved: %s\n", e.what());
        }
    }
    if (lastShot) saveScreenshot(o_.screenshot);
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
    lastWallMs_ = dt * 1000.0;
    times_.fps = times_.fps == 0 ? 1.0 / dt : 0.9 * times_.fps + 0.1 / dt;
    const Times& t = times_;
    double v = t.speedup();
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
            t.cast, t.composite, t.recast, 100.0 * recastShare(), t.stereo, t.left, t.right, v, fidelity,
            rig_->layers(), view_.manualLayers ? " (manual)" : "", rig_->nearPlane(), shading, device.c_str(),
            t.fps);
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
            // The composite's pipeline is built for the swapchain's format.
            if (hud_->targetFormat() != swapchain_->format())
                hud_ = std::make_unique<Hud>(ctx_, swapchain_->format(), hud_->panelSize());
            renderedSemaphores_.clear();
            for (std::uint32_t i = 0; i < swapchain_->imageCount(); ++i)
                renderedSemaphores_.push_back(SC_VK(ctx_.device().createSemaphore({})));
        }
        if (!frame(n)) input_.resized = true;
        updateTitle();
        if (o_.frames != 0 && (n + 1) % 10 == 0)
            std::fprintf(stderr, "\rstereocast-preview: frame %u/%u  %.1f fps", n + 1, o_.frames, times_.fps);
    }
    SC_VK(ctx_.device().waitIdle());
    if (collectTimes()) logFrame(); // the last frame's line
    if (frameLog_.is_open()) {
        frameLog_.close();
        if (!frameLog_) inputError("--frame-log: cannot write " + o_.frameLog.string());
    }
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
    // The view as the input left it: tests check that a drag changed what it says and nothing else.
    std::string points;
    for (const auto& p : loaded_.tf.points()) {
        char one[48];
        std::snprintf(one, sizeof one, " %.4f:%.4f", p.value, p.alpha);
        points += one;
    }
    std::fprintf(
        stderr, "stereocast-preview: final view: angle %.4f, pitch %.4f, zoom %.4f, window %s, tf %s:%s\n",
        view_.angle, view_.pitch, view_.distanceScale,
        view_.window ? (std::to_string(view_.window->x) + "," + std::to_string(view_.window->y)).c_str()
                     : "none",
        loaded_.tf.name().c_str(), points.c_str());
    if (governor_.enabled())
        std::fprintf(stderr, "stereocast-preview: governor: %s\n", governor_.describe().c_str());
    return ctx_.validationMessages();
}

} // namespace detail

double defaultTargetMs(vk::PhysicalDeviceType type, double refreshHz) {
    if (type == vk::PhysicalDeviceType::eCpu || !(refreshHz > 0)) return 0.0;
    return 1000.0 / refreshHz;
}

std::uint32_t runPreview(const PreviewOptions& o) {
    if (!(o.scale > 0.0 && o.scale <= 4.0)) inputError("--scale must lie in (0, 4]");
    if (o.hudDepth && !(*o.hudDepth >= kNearestPanel && *o.hudDepth <= 1e3))
        inputError("--hud-depth must lie in [" + std::to_string(kNearestPanel) + ", 1000] metres");
    if (o.targetMs && !(*o.targetMs >= 0.0 && *o.targetMs <= 1e5))
        inputError("--target-ms must lie in [0, 100000] (0: off)");
    for (char c : o.keys)
        detail::keyForChar(c); // refuse unknown keys before opening anything
    detail::Preview preview(o);
    return preview.run();
}

} // namespace sc::present
