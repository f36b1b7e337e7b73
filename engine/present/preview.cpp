#include "present/preview.hpp"
#include "io/image_io.hpp"
#include "vk/swapchain.hpp"
#include "vk/sync.hpp"
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace sc::present {
namespace {

struct Glfw {
    Glfw() {
        if (!glfwInit())
            inputError("cannot open a window: no display (set DISPLAY, or run under xvfb-run for an offscreen X server)");
        if (!glfwVulkanSupported()) {
            glfwTerminate();
            deviceLimitError("GLFW finds no Vulkan loader able to present to this display");
        }
    }
    ~Glfw() { glfwTerminate(); }
};

struct Input {
    bool resized = false, dragging = false;
    double lastX = 0, lastY = 0, dx = 0, dy = 0, wheel = 0;
    std::vector<int> keys;
};

// Interactive state that the keys change.
struct View {
    render::Mode mode;
    std::size_t shadingIndex = 0, tfIndex = 0;
    bool autoRotate, swapEyes = false, manualLayers = false;
    std::uint32_t layers = 0;
    double angle = 0, pitch = 0, distanceScale = 1.0;
};

const render::ShadingOptions kShadings[] = {{render::ShadingModel::None},
                                            {render::ShadingModel::Phong},
                                            {render::ShadingModel::Shadow},
                                            {render::ShadingModel::AmbientOcclusion},
                                            {render::ShadingModel::Random, 16}};

} // namespace

std::uint32_t runPreview(const PreviewOptions& o) {
    if (!(o.scale > 0.0 && o.scale <= 4.0)) inputError("--scale must lie in (0, 4]");
    Volume volume = render::loadJobVolume(o.volume, o.maxDim, false);
    stereo::HmdProfile profile = stereo::loadHmdProfile(o.hmd);
    std::vector<std::string> tfs = TransferFunction::presetNames();
    std::string tfName = o.tf.empty() ? render::defaultTransferFunction(volume) : o.tf;
    TransferFunction tf = TransferFunction::load(tfName);

    Glfw glfw;
    std::uint32_t count = 0;
    const char** exts = glfwGetRequiredInstanceExtensions(&count);
    gpu::ContextOptions co{.validation = o.validation, .device = o.device};
    co.instanceExtensions.assign(exts, exts + count);
    co.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    gpu::Context ctx(co);

    const int windowW = int(2 * profile.width), windowH = int(profile.height);
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    GLFWwindow* window = glfwCreateWindow(windowW, windowH, "stereocast-preview", nullptr, nullptr);
    if (!window) deviceLimitError("cannot create a " + std::to_string(windowW) + "x" + std::to_string(windowH) + " window");
    struct WindowGuard {
        GLFWwindow* w;
        ~WindowGuard() { glfwDestroyWindow(w); }
    } windowGuard{window};
    Input input;
    glfwSetWindowUserPointer(window, &input);
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) {
        static_cast<Input*>(glfwGetWindowUserPointer(w))->resized = true;
    });
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        if (button == GLFW_MOUSE_BUTTON_LEFT) in->dragging = action == GLFW_PRESS;
        glfwGetCursorPos(w, &in->lastX, &in->lastY);
    });
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
        auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
        if (in->dragging) in->dx += x - in->lastX, in->dy += y - in->lastY;
        in->lastX = x, in->lastY = y;
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double y) {
        static_cast<Input*>(glfwGetWindowUserPointer(w))->wheel += y;
    });
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
        if (action == GLFW_PRESS) static_cast<Input*>(glfwGetWindowUserPointer(w))->keys.push_back(key);
    });

    VkSurfaceKHR rawSurface = VK_NULL_HANDLE;
    SC_VK_CHECK(glfwCreateWindowSurface(*ctx.instance(), window, nullptr, &rawSurface));
    vk::raii::SurfaceKHR surface(ctx.instance(), rawSurface);
    int fbw = 0, fbh = 0;
    glfwGetFramebufferSize(window, &fbw, &fbh);
    gpu::Swapchain swapchain(ctx, std::move(surface), gpu::parsePresentMode(o.present),
                             {std::uint32_t(fbw), std::uint32_t(fbh)});
    auto blitSupport = vk::FormatFeatureFlagBits::eBlitDst;
    if ((ctx.physicalDevice().getFormatProperties(swapchain.format()).optimalTilingFeatures & blitSupport) != blitSupport)
        deviceLimitError(ctx.deviceName() + " cannot blit into the swapchain format " + vk::to_string(swapchain.format()));

    // Eye images at a fraction of the panel size; the blit scales them to the window.
    std::uint32_t eyeW = std::max(16u, std::uint32_t(std::lround(o.scale * profile.width)));
    std::uint32_t eyeH = std::max(16u, std::uint32_t(std::lround(o.scale * profile.height)));
    View view{.mode = o.mode, .autoRotate = o.autoRotate};
    for (std::size_t i = 0; i < tfs.size(); ++i)
        if (tfs[i] == tfName) view.tfIndex = i;
    for (std::size_t i = 0; i < std::size(kShadings); ++i)
        if (kShadings[i].model == o.shading.model) view.shadingIndex = i;
    render::ShadingOptions shading = o.shading;
    render::Improvements improvements = o.improvements;

    auto makeRig = [&](double distanceScale) {
        stereo::RigOptions ro;
        ro.width = eyeW;
        ro.height = eyeH;
        stereo::StereoRig base(profile, ro); // h and the estimate for the default placement
        ro.nearPlane = base.nearPlane();
        ro.layers = view.manualLayers ? view.layers : base.estimatedLayers(); // the bound for any zoom
        ro.distance = base.distance() * distanceScale;
        return stereo::StereoRig(profile, ro);
    };
    std::optional<stereo::StereoRig> rig;
    std::unique_ptr<render::Renderer> renderer;
    auto rebuild = [&] {
        ctx.device().waitIdle();
        renderer.reset();
        rig.emplace(makeRig(view.distanceScale));
        if (!view.manualLayers) view.layers = rig->layers();
        auto bound = rig->boundingWindow();
        renderer = std::make_unique<render::Renderer>(
            ctx, volume, tf,
            render::RendererOptions{.width = eyeW, .height = eyeH, .layers = rig->layers(),
                                    .castColumns = std::uint32_t(bound.castEnd - bound.castBegin),
                                    .maxWindow = std::uint32_t(bound.hi - bound.lo + 1)});
        renderer->setImprovements(improvements);
    };
    if (o.layers) {
        view.manualLayers = true;
        view.layers = *o.layers;
    }
    rebuild();

    vk::raii::CommandPool pool = SC_VK(ctx.device().createCommandPool(
        {.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer, .queueFamilyIndex = ctx.queueFamily()}));
    vk::raii::CommandBuffers cmds = SC_VK(vk::raii::CommandBuffers(
        ctx.device(), {.commandPool = *pool, .level = vk::CommandBufferLevel::ePrimary, .commandBufferCount = 1}));
    vk::raii::Fence fence = SC_VK(ctx.device().createFence({.flags = vk::FenceCreateFlagBits::eSignaled}));
    vk::raii::Semaphore acquired = SC_VK(ctx.device().createSemaphore({}));
    std::vector<vk::raii::Semaphore> rendered; // one per swapchain image: reused only after that image returns
    auto makeRendered = [&] {
        rendered.clear();
        for (std::uint32_t i = 0; i < swapchain.imageCount(); ++i) rendered.push_back(SC_VK(ctx.device().createSemaphore({})));
    };
    makeRendered();
    std::optional<gpu::Buffer> shot;

    double tLeft = 0, tRight = 0, tStereo = 0, tCast = 0, tComposite = 0, fps = 0;
    bool pending = false;
    render::Mode pendingMode = view.mode;
    auto frameStart = std::chrono::steady_clock::now();
    for (std::uint32_t frame = 0; !glfwWindowShouldClose(window) && (o.frames == 0 || frame < o.frames); ++frame) {
        glfwPollEvents();
        if (o.resizeTest && frame == 1) glfwSetWindowSize(window, windowW / 2, windowH / 2);
        if (o.resizeTest && frame == 3) glfwSetWindowSize(window, windowW, windowH);
        glfwGetFramebufferSize(window, &fbw, &fbh);
        while ((fbw == 0 || fbh == 0) && !glfwWindowShouldClose(window)) { // minimised: sleep, do not spin
            glfwWaitEvents();
            glfwGetFramebufferSize(window, &fbw, &fbh);
            input.resized = true;
        }
        // Keys.
        bool needRebuild = false;
        for (int key : input.keys) {
            switch (key) {
            case GLFW_KEY_ESCAPE:
            case GLFW_KEY_Q: glfwSetWindowShouldClose(window, GLFW_TRUE); break;
            case GLFW_KEY_SPACE: view.autoRotate = !view.autoRotate; break;
            case GLFW_KEY_M: // layers -> fused -> two-pass -> layers
                view.mode = view.mode == render::Mode::Layers  ? render::Mode::Fused
                            : view.mode == render::Mode::Fused ? render::Mode::TwoPass
                                                               : render::Mode::Layers;
                break;
            case GLFW_KEY_R: improvements.stereoErt = !improvements.stereoErt; break;
            case GLFW_KEY_P: improvements.pathCorrection = !improvements.pathCorrection; break;
            case GLFW_KEY_X: improvements.subpixel = !improvements.subpixel; break;
            case GLFW_KEY_S:
                view.shadingIndex = (view.shadingIndex + 1) % std::size(kShadings);
                shading = kShadings[view.shadingIndex];
                break;
            case GLFW_KEY_T:
                view.tfIndex = (view.tfIndex + 1) % tfs.size();
                ctx.device().waitIdle();
                tf = TransferFunction::load(tfs[view.tfIndex]);
                renderer->setTransferFunction(tf);
                break;
            case GLFW_KEY_E: view.swapEyes = !view.swapEyes; break;
            case GLFW_KEY_L: view.manualLayers = !view.manualLayers, needRebuild = true; break;
            case GLFW_KEY_EQUAL:
            case GLFW_KEY_KP_ADD: view.manualLayers = true, view.layers = std::min(2048u, view.layers + 1), needRebuild = true; break;
            case GLFW_KEY_MINUS:
            case GLFW_KEY_KP_SUBTRACT: view.manualLayers = true, view.layers = std::max(2u, view.layers - 1), needRebuild = true; break;
            default: break;
            }
        }
        input.keys.clear();
        view.angle += input.dx * 0.3 + (view.autoRotate ? 1.0 : 0.0);
        view.pitch = std::clamp(view.pitch + input.dy * 0.3, -89.0, 89.0);
        if (input.wheel != 0) view.distanceScale = std::clamp(view.distanceScale * std::pow(0.9, input.wheel), 0.3, 5.0);
        bool zoomed = input.wheel != 0;
        input.dx = input.dy = input.wheel = 0;

        // The previous frame must be done before its resources are reused.
        SC_VK_CHECK(ctx.device().waitForFences(*fence, VK_TRUE, UINT64_MAX));
        if (pending) {
            auto t = renderer->times(pendingMode);
            if (pendingMode == render::Mode::TwoPass) {
                tLeft = t.leftMs, tRight = t.rightMs;
            } else {
                tStereo = t.stereoMs, tCast = t.castMs, tComposite = t.compositeMs;
            }
            pending = false;
        }
        if (needRebuild) rebuild();
        renderer->setImprovements(improvements);
        if (zoomed) rig.emplace(makeRig(view.distanceScale));
        if (input.resized) {
            input.resized = false;
            swapchain.recreate({std::uint32_t(fbw), std::uint32_t(fbh)});
            makeRendered();
        }
        auto index = swapchain.acquire(*acquired);
        if (!index) {
            input.resized = true;
            continue;
        }
        render::FrameOptions fo;
        fo.angleDeg = view.angle;
        fo.pitchDeg = view.pitch;
        fo.shading = shading;
        fo.window = render::chooseWindow(o.window, tf, volume);
        render::FrameSetup setup = render::makeFrame(*rig, volume, fo);
        // In a stereo mode a two-pass frame every 16 keeps T_left and T_right (for V) current; it is not shown.
        render::Mode mode = view.mode;
        if (mode != render::Mode::TwoPass && frame % 16 == 8) {
            renderer->render(render::Mode::TwoPass, setup);
            auto t = renderer->times(render::Mode::TwoPass);
            tLeft = t.leftMs, tRight = t.rightMs;
        }
        bool takeShot = !o.screenshot.empty() && o.frames != 0 && frame + 1 == o.frames;
        vk::Extent2D ext = swapchain.extent();
        if (takeShot && (!shot || shot->size() < vk::DeviceSize(ext.width) * ext.height * 4))
            shot.emplace(ctx, vk::DeviceSize(ext.width) * ext.height * 4, vk::BufferUsageFlagBits::eTransferDst, true,
                         "screenshot");

        vk::CommandBuffer cmd = *cmds[0];
        cmd.reset();
        cmd.begin({.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
        renderer->record(cmd, mode, setup);
        gpu::Image& left = renderer->leftImage();
        gpu::Image& right = renderer->rightImage(mode);
        vk::Image target = swapchain.image(*index);
        gpu::pipelineBarrier(
            cmd, {gpu::imageBarrier(left, vk::ImageLayout::eTransferSrcOptimal, gpu::access::computeWrite, gpu::access::transferRead),
                  gpu::imageBarrier(right, vk::ImageLayout::eTransferSrcOptimal, gpu::access::computeWrite, gpu::access::transferRead),
                  gpu::rawImageBarrier(target, vk::ImageLayout::eUndefined, vk::ImageLayout::eTransferDstOptimal,
                                       {vk::PipelineStageFlagBits2::eTransfer, vk::AccessFlagBits2::eNone},
                                       gpu::access::transferWrite)});
        auto blit = [&](const gpu::Image& src, std::int32_t x0, std::int32_t x1) {
            vk::ImageBlit region{
                .srcSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                .srcOffsets = std::array<vk::Offset3D, 2>{vk::Offset3D{0, 0, 0},
                                                          vk::Offset3D{std::int32_t(eyeW), std::int32_t(eyeH), 1}},
                .dstSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                .dstOffsets = std::array<vk::Offset3D, 2>{vk::Offset3D{x0, 0, 0},
                                                          vk::Offset3D{x1, std::int32_t(ext.height), 1}}};
            cmd.blitImage(src.handle(), vk::ImageLayout::eTransferSrcOptimal, target,
                          vk::ImageLayout::eTransferDstOptimal, region, vk::Filter::eLinear);
        };
        std::int32_t half = std::int32_t(ext.width / 2);
        blit(view.swapEyes ? right : left, 0, half);
        blit(view.swapEyes ? left : right, half, std::int32_t(ext.width));
        vk::ImageLayout last = vk::ImageLayout::eTransferDstOptimal;
        gpu::Access lastAccess = gpu::access::transferWrite;
        if (takeShot) {
            gpu::pipelineBarrier(cmd, {gpu::rawImageBarrier(target, last, vk::ImageLayout::eTransferSrcOptimal,
                                                            gpu::access::transferWrite, gpu::access::transferRead)});
            vk::BufferImageCopy copy{.imageSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                     .imageExtent = {ext.width, ext.height, 1}};
            cmd.copyImageToBuffer(target, vk::ImageLayout::eTransferSrcOptimal, shot->handle(), copy);
            gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(*shot, gpu::access::transferWrite, gpu::access::hostRead)});
            last = vk::ImageLayout::eTransferSrcOptimal;
            lastAccess = gpu::access::transferRead;
        }
        gpu::pipelineBarrier(
            cmd, {gpu::rawImageBarrier(target, last, vk::ImageLayout::ePresentSrcKHR, lastAccess, gpu::access::none),
                  gpu::imageBarrier(left, vk::ImageLayout::eGeneral, gpu::access::transferRead, gpu::access::computeReadWrite),
                  gpu::imageBarrier(right, vk::ImageLayout::eGeneral, gpu::access::transferRead, gpu::access::computeReadWrite)});
        cmd.end();

        ctx.device().resetFences(*fence);
        vk::SemaphoreSubmitInfo wait{.semaphore = *acquired, .stageMask = vk::PipelineStageFlagBits2::eTransfer};
        vk::SemaphoreSubmitInfo signal{.semaphore = *rendered[*index], .stageMask = vk::PipelineStageFlagBits2::eAllCommands};
        vk::CommandBufferSubmitInfo cmdInfo{.commandBuffer = cmd};
        SC_VK(ctx.queue().submit2(vk::SubmitInfo2{.waitSemaphoreInfoCount = 1,
                                                  .pWaitSemaphoreInfos = &wait,
                                                  .commandBufferInfoCount = 1,
                                                  .pCommandBufferInfos = &cmdInfo,
                                                  .signalSemaphoreInfoCount = 1,
                                                  .pSignalSemaphoreInfos = &signal},
                                  *fence));
        pending = true;
        pendingMode = mode;
        if (!swapchain.present(*index, *rendered[*index])) input.resized = true;

        if (takeShot) {
            SC_VK_CHECK(ctx.device().waitForFences(*fence, VK_TRUE, UINT64_MAX));
            ImageRGBA img(ext.width, ext.height);
            const auto* p = static_cast<const std::uint8_t*>(shot->mapped());
            bool bgra = swapchain.format() == vk::Format::eB8G8R8A8Unorm || swapchain.format() == vk::Format::eB8G8R8A8Srgb;
            for (std::size_t i = 0; i < img.pixels.size(); ++i) {
                const std::uint8_t* q = p + 4 * i;
                img.pixels[i] = bgra ? glm::vec4(q[2], q[1], q[0], 255) / 255.0f : glm::vec4(q[0], q[1], q[2], 255) / 255.0f;
            }
            io::writePng(o.screenshot, img);
            std::fprintf(stderr, "stereocast-preview: wrote %s (%ux%u)\n", o.screenshot.c_str(), ext.width, ext.height);
        }

        auto now = std::chrono::steady_clock::now();
        double dt = std::chrono::duration<double>(now - frameStart).count();
        frameStart = now;
        fps = fps == 0 ? 1.0 / dt : 0.9 * fps + 0.1 / dt;
        double v = tRight > 0 && tStereo > 0 ? render::speedup(tStereo, tLeft, tRight) : 0.0;
        char title[512];
        if (view.mode == render::Mode::Layers)
            std::snprintf(title, sizeof title,
                          "stereocast-preview | layers | cast %.1f ms, composite %.1f ms, stereo %.1f ms | left %.1f ms, "
                          "right %.1f ms | V %.2f | L %u%s h %.3f m | %s | %s | %.1f fps",
                          tCast, tComposite, tStereo, tLeft, tRight, v, rig->layers(),
                          view.manualLayers ? " (manual)" : "", rig->nearPlane(),
                          render::shadingModelName(shading.model), ctx.deviceName().c_str(), fps);
        else if (view.mode == render::Mode::Fused)
            std::snprintf(title, sizeof title,
                          "stereocast-preview | fused%s%s%s | stereo %.1f ms | left %.1f ms, right %.1f ms | V %.2f | "
                          "h %.3f m | %u B shared | %s | %s | %.1f fps",
                          improvements.stereoErt ? " +stereo-ERT" : "", improvements.subpixel ? " +sub-pixel" : "",
                          improvements.pathCorrection ? " +path" : "", tStereo, tLeft, tRight, v, rig->nearPlane(),
                          renderer->fusedSharedBytes(), render::shadingModelName(shading.model),
                          ctx.deviceName().c_str(), fps);
        else
            std::snprintf(title, sizeof title,
                          "stereocast-preview | two-pass | left %.1f ms, right %.1f ms | h %.3f m | %s | %s | %.1f fps",
                          tLeft, tRight, rig->nearPlane(), render::shadingModelName(shading.model),
                          ctx.deviceName().c_str(), fps);
        glfwSetWindowTitle(window, title);
        if (o.frames != 0 && (frame + 1) % 10 == 0)
            std::fprintf(stderr, "\rstereocast-preview: frame %u/%u  %.1f fps", frame + 1, o.frames, fps);
    }
    ctx.device().waitIdle();
    if (o.frames >= 10) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "stereocast-preview: %.2f frames per second (%ux%u per eye, %s)\n", fps, eyeW, eyeH,
                 render::modeName(view.mode));
    return ctx.validationMessages();
}

} // namespace sc::present
