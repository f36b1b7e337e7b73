#include "render/renderer.hpp"
#include "core/debug.hpp"
#include "core/names.hpp"
#include "shaders/composite.h"
#include "shaders/fused.h"
#include "shaders/raycast.h"
#include "shaders/recast.h"
#include "vk/sync.hpp"
#include <chrono>
#include <cstring>
#include <limits>

namespace sc::render {
namespace {

using gpu::access::computeRead;
using gpu::access::computeReadWrite;
using gpu::access::computeWrite;

std::uint32_t groups(int n, int size) {
    return std::uint32_t((n + size - 1) / size);
}

constexpr std::string_view kPassNames[] = {"left",      "right", "stereo", "clear", "cast-layers",
                                           "composite", "fused", "recast", "mesh"};
static_assert(std::size(kPassNames) == std::size_t(Pass::Count));

constexpr Named<Mode> kModes[] = {
    {Mode::TwoPass, "two-pass"}, {Mode::Layers, "layers"}, {Mode::Fused, "fused"}, {Mode::Hybrid, "hybrid"}};
constexpr Named<LayerInit> kLayerInits[] = {
    {LayerInit::Clear, "clear"}, {LayerInit::FullWrite, "full-write"}, {LayerInit::Spans, "spans"}};

// RGBA16F texels, tightly packed, to a float image.
ImageRGBA imageFromHalves(const std::uint16_t* h, std::uint32_t width, std::uint32_t height) {
    ImageRGBA out(width, height);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
        out.pixels[i] = glm::vec4(gpu::halfToFloat(h[4 * i]), gpu::halfToFloat(h[4 * i + 1]),
                                  gpu::halfToFloat(h[4 * i + 2]), gpu::halfToFloat(h[4 * i + 3]));
    return out;
}

void bindAndPush(vk::CommandBuffer cmd, const gpu::ComputePipeline& p, vk::DescriptorSet set,
                 const void* push, std::uint32_t bytes) {
    cmd.bindPipeline(vk::PipelineBindPoint::eCompute, p.handle());
    cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, p.layout().handle(), 0, set, {});
    cmd.pushConstants(p.layout().handle(), vk::ShaderStageFlagBits::eCompute, 0, bytes, push);
}

// llvmpipe's loop limiter (LP_MAX_TGSI_LOOP_ITERATIONS, shared by all loops of an invocation) and
// a margin for the rounds and small loops that the estimates below leave out.
constexpr std::uint64_t kLoopLimit = SC_LOOP_LIMIT, kLoopBudget = SC_LOOP_BUDGET;

} // namespace

const char* modeName(Mode m) {
    return nameOf(kModes, m);
}
Mode parseMode(const std::string& t) {
    return parseNamed(kModes, t, "mode");
}
const char* layerInitName(LayerInit i) {
    return nameOf(kLayerInits, i);
}
LayerInit parseLayerInit(const std::string& t) {
    return parseNamed(kLayerInits, t, "layer init");
}

RendererOptions rendererOptionsFor(const stereo::StereoRig& rig, bool layers, bool fused, LayerInit init,
                                   bool countOverlap) {
    auto bound = rig.boundingWindow();
    return {.width = rig.width(),
            .height = rig.height(),
            .layers = layers ? rig.layers() : 0,
            .castColumns = std::uint32_t(bound.castEnd - bound.castBegin),
            .layerInit = init,
            .countOverlap = countOverlap,
            .maxWindow = fused ? std::uint32_t(bound.hi - bound.lo + 1) : 0u};
}

RendererOptions rendererOptionsForAnyDistance(const stereo::StereoRig& rig, bool layers, bool fused) {
    // window() clamps its depths to [h, infinity), so this window holds the rig's bounding one.
    RendererOptions o = rendererOptionsFor(rig, layers, fused);
    auto any = rig.window(rig.nearPlane(), std::numeric_limits<double>::infinity());
    o.castColumns = std::uint32_t(any.castEnd - any.castBegin);
    if (fused) o.maxWindow = std::uint32_t(any.hi - any.lo + 1);
    return o;
}

Renderer::Renderer(const gpu::Context& ctx, PipelineCache& pipelines, VolumeScene& scene,
                   const RendererOptions& options)
    : ctx_(ctx), pipelines_(pipelines), scene_(scene), timer_(ctx, kPassNames, 8) {
    checkDevice();
    loopLimited_ = ctx.driverId() == vk::DriverId::eMesaLlvmpipe;
    targets_ = std::make_unique<StereoTargets>(ctx, pipelines, scene, options);
    cmdPool_ =
        SC_VK(ctx.device().createCommandPool({.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                              .queueFamilyIndex = ctx.queueFamily()}));
    cmds_ = SC_VK(vk::raii::CommandBuffers(
        ctx.device(),
        {.commandPool = *cmdPool_, .level = vk::CommandBufferLevel::ePrimary, .commandBufferCount = 1}));
    ctx.name(*cmds_[0], "frame-commands");
    fence_ = SC_VK(ctx.device().createFence({}));
}

// Not vk::raii's waitIdle(): a destructor must not throw (a lost device).
Renderer::~Renderer() {
    ctx_.waitIdleNoThrow();
}

void Renderer::checkDevice() const {
    using F = vk::FormatFeatureFlagBits;
    requireFormat(ctx_, vk::Format::eR16G16B16A16Sfloat, F::eStorageImage | F::eSampledImageFilterLinear,
                  "storage images and the transfer function");
    const auto& subgroups = ctx_.subgroups();
    // Votes are ballots (ray.glsl: anyLane, noLane); no shader uses subgroup vote operations.
    auto needOps = vk::SubgroupFeatureFlagBits::eArithmetic | vk::SubgroupFeatureFlagBits::eBallot;
    if ((subgroups.supportedOperations & needOps) != needOps ||
        !(subgroups.supportedStages & vk::ShaderStageFlagBits::eCompute))
        deviceLimitError(ctx_.deviceName() +
                         " lacks subgroup arithmetic and ballot operations in compute shaders");
}

std::uint64_t Renderer::extraMemoryBytes(Mode mode) const {
    if (!usesLayers(mode)) return 0;
    return layerMemoryBytes() + targets_->recordMemoryBytes() +
           (mode == Mode::Hybrid ? targets_->recastMemoryBytes() : 0);
}

bool Renderer::subgroupShuffleRelative() const {
    return bool(ctx_.subgroups().supportedOperations & vk::SubgroupFeatureFlagBits::eShuffleRelative);
}

// The new targets are built before the old ones go, so a resize that fails (a device limit) leaves
// the renderer as it was.
void Renderer::resize(const RendererOptions& options) {
    SC_VK(ctx_.device().waitIdle());
    auto targets = std::make_unique<StereoTargets>(ctx_, pipelines_, scene_, options);
    targets_ = std::move(targets);
}

void Renderer::checkFrame(Mode mode, const FrameSetup& setup) const {
    const shader::FrameUniforms& frame = setup.uniforms;
    const RendererOptions& o = targets_->options();
    if (usesLayers(mode) && !targets_->layers)
        throw Error(ErrorKind::Internal, "layers mode on a renderer without layers");
    if (mode == Mode::Fused &&
        (!targets_->ring.slots || frame.window.y - frame.window.x + 1 > int(o.maxWindow)))
        throw Error(ErrorKind::Internal,
                    "fused mode on a renderer without it, or a window wider than maxWindow");
    if (mode == Mode::Fused && improvements_.subpixel && setup.variant.skip)
        inputError(
            "sub-pixel re-projection and empty-space skipping cannot be combined: a ray's empty stretch "
            "may be its neighbour's visible one");
    if (frame.surfaces.x != 0 && (!surfaces_ || !o.surfaces))
        throw Error(ErrorKind::Internal, "a frame with surfaces on a renderer without them");
    // The span records hold one texel per cast column (StereoTargets::spans): a frame must not cast
    // more than the renderer was sized for.
    if (usesLayers(mode) && frame.window.w - frame.window.z > int(targets_->spans.desc().extent.width))
        throw Error(ErrorKind::Internal, "a frame casts more columns than the renderer's guard band");
    // The packed volume's shaders find its slices through the frame (shaders/volume.glsl).
    if (frame.classifyMap.z != float(scene_.slices()))
        throw Error(ErrorKind::Internal, "a frame set up for a volume of another depth than the scene's");
    if (std::uint32_t(frame.size.x) != o.width || std::uint32_t(frame.size.y) != o.height ||
        (usesLayers(mode) && std::uint32_t(frame.size.z) != o.layers))
        throw Error(ErrorKind::Internal, "frame uniforms do not match the renderer's size or layer count");
}

// The pipelines of a mode, created (or found) before anything of the frame is written or recorded.
void Renderer::preparePipelines(Mode mode, const FrameSetup& setup) {
    const CastVariant& variant = setup.variant;
    switch (mode) {
    case Mode::TwoPass:
        pipelines_.pipeline(castKeyFor(Program::Raycast, setup, false));
        break;
    case Mode::Layers:
        pipelines_.pipeline(castKeyFor(Program::RaycastLayers, setup, false));
        pipelines_.pipeline({.variant = {Program::Composite}});
        break;
    case Mode::Hybrid:
        pipelines_.pipeline(castKeyFor(Program::RaycastLayers, setup, true));
        pipelines_.pipeline({.variant = {Program::CompositeHybrid}});
        pipelines_.pipeline(castKeyFor(Program::RaycastRecast, setup, true));
        break;
    case Mode::Fused:
        if (improvements_.subpixel && !subgroupShuffleRelative())
            deviceLimitError(ctx_.deviceName() +
                             " lacks subgroup shuffle-relative operations, which sub-pixel "
                             "re-projection (--subpixel) needs");
        pipelines_.pipeline(fusedKey(variant));
        break;
    }
}

void Renderer::record(vk::CommandBuffer cmd, Mode mode, const FrameSetup& setup) {
    checkFrame(mode, setup);
    preparePipelines(mode, setup);
    if (setup.variant.skip) scene_.prepareCells(glm::vec2(setup.uniforms.classifyMap));
    shader::FrameUniforms frame = setup.uniforms;
    frame.tfClear = glm::vec4(scene_.transferFunction().clearRange(), 0.0f, 0.0f);
    targets_->frame.write(&frame, sizeof(frame));
    targets_->shading.write(&setup.shading, sizeof(setup.shading));
    // Before anything is recorded: a frame past the device's limits throws here.
    if (mode == Mode::Fused) {
        fusedSpanUsed_ = fusedSpanFor(setup);
        lastFusedKey_ = fusedMeasureKey(setup.variant);
        lastFusedSamples_ = setup.maxSamplesPerRay;
    } else if (loopLimited_)
        checkLoopBudget(setup);
    timer_.reset(cmd);
    recordSurfaces(cmd, setup);
    switch (mode) {
    case Mode::TwoPass:
        recordTwoPass(cmd, setup);
        break;
    case Mode::Layers:
    case Mode::Hybrid:
        recordLayers(cmd, setup, mode == Mode::Hybrid);
        break;
    case Mode::Fused:
        recordFused(cmd, setup.variant);
        break;
    }
}

FrameTimes Renderer::times(Mode mode) {
    FrameTimes out;
    out.sections = timer_.sections();
    double t[std::size_t(Pass::Count)] = {};
    for (const auto& sec : out.sections)
        t[sec.id] += sec.endMs - sec.beginMs;
    out.leftMs = t[std::size_t(Pass::Left)];
    out.rightMs = t[std::size_t(Pass::Right)];
    out.clearMs = t[std::size_t(Pass::Clear)];
    out.castMs = t[std::size_t(Pass::CastLayers)];
    out.compositeMs = t[std::size_t(Pass::Composite)];
    out.stereoMs = t[std::size_t(Pass::Stereo)];
    out.recastMs = t[std::size_t(Pass::Recast)];
    out.meshMs = t[std::size_t(Pass::Mesh)];
    if (usesLayers(mode) && targets_->options().countOverlap)
        std::memcpy(&out.overlappingWrites, targets_->overlap.mapped(), sizeof(std::uint32_t));
    std::uint32_t status[4] = {};
    if (mode != Mode::Fused) std::memcpy(status, targets_->status.mapped(), sizeof(status));
    if (mode == Mode::Fused && loopLimited_) {
        shader::FusedStatus fused;
        std::memcpy(&fused, targets_->status.mapped(), sizeof(fused));
        out.fusedChunkPasses = fused.chunkPasses;
        out.fusedInvocationPasses = fused.invocationPasses;
        out.loopLimitCut = fused.invocationPasses > kLoopBudget && !debug::fusedUnboundedFromEnv();
        fusedChunkPasses_ = fused.chunkPasses;
        fusedMeasuredKey_ = lastFusedKey_;
        fusedMeasuredSamples_ = lastFusedSamples_;
        fusedLoopStats_.chunkPassesMax = std::max(fusedLoopStats_.chunkPassesMax, fused.chunkPasses);
        fusedLoopStats_.invocationPassesMax =
            std::max(fusedLoopStats_.invocationPassesMax, fused.invocationPasses);
    }
    if (mode == Mode::Hybrid) out.recastPixels = status[1]; // copied from the list's count
    if (mode == Mode::Hybrid && status[3] != 0)
        deviceLimitError("the hybrid mode doubted " + std::to_string(status[1]) + " right pixels but " +
                         ctx_.deviceName() + " binds a list of " + std::to_string(status[2]) +
                         " (maxStorageBufferRange); use --mode layers, a larger --recast-tolerance or a "
                         "smaller size");
    if (status[0] & SC_STATUS_LOOP_LIMIT)
        deviceLimitError("a ray of this frame needed more than " + std::to_string(SC_LOOP_BUDGET) +
                         " loop passes (its samples and shading probes): llvmpipe ends an invocation's loops "
                         "after " +
                         std::to_string(SC_LOOP_LIMIT) +
                         " and the image would be cut short; use a "
                         "larger --step-factor, a shading model with fewer samples, or a GPU");
    return out;
}

// Records with `recordInto` into the renderer's command buffer, submits and waits; returns the wall
// time from the submission to the fence.
double Renderer::submitAndWait(const std::function<void(vk::CommandBuffer)>& recordInto) {
    vk::CommandBuffer cmd = *cmds_[0];
    cmd.reset();
    cmd.begin({.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    recordInto(cmd);
    cmd.end();
    auto start = std::chrono::steady_clock::now();
    vk::CommandBufferSubmitInfo cmdInfo{.commandBuffer = cmd};
    ctx_.submit(vk::SubmitInfo2{.commandBufferInfoCount = 1, .pCommandBufferInfos = &cmdInfo}, *fence_);
    ctx_.waitFence(*fence_);
    ctx_.device().resetFences(*fence_);
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

FrameTimes Renderer::render(Mode mode, const FrameSetup& setup) {
    std::uint32_t retries = 0;
    fusedSpanCap_ = 0; // a cap left by a frame whose retries threw stays out of this one
    for (;;) {
        submitAndWait([&](vk::CommandBuffer cmd) { record(cmd, mode, setup); });
        FrameTimes t = times(mode);
        if (!t.loopLimitCut) {
            fusedSpanCap_ = 0;
            t.fusedRetries = retries;
            return t;
        }
        // Cut short: again with this frame's count (fusedSpanFor), at most half the span, so that the
        // retries end (fusedSpanFor refuses a span under one chunk).
        fusedSpanCap_ = std::max(fusedSpanUsed_ / 2, 1u);
        ++retries;
        ++fusedLoopStats_.retries;
    }
}

double Renderer::surfacePassWallMs(const FrameSetup& setup) {
    if (setup.uniforms.surfaces.x == 0 || !surfaces_) return 0.0;
    return submitAndWait([&](vk::CommandBuffer cmd) {
        timer_.reset(cmd);
        recordSurfaces(cmd, setup);
    });
}

// Both eyes' surfaces, before any ray reads them. Without meshes the rays never read the image
// (FrameUniforms::surfaces is 0): it only has to be in the layout its descriptors name.
void Renderer::recordSurfaces(vk::CommandBuffer cmd, const FrameSetup& setup) {
    StereoTargets& t = *targets_;
    if (setup.uniforms.surfaces.x != 0) {
        auto scope = timer_.scope(cmd, Pass::Mesh);
        surfaces_->record(cmd, setup.mesh, t.surfaces, t.surfaceDepth, t.surfaceEyeViews, t.depthEyeViews);
    } else if (t.surfaces.layout != vk::ImageLayout::eGeneral) {
        gpu::pipelineBarrier(
            cmd, {gpu::imageBarrier(t.surfaces, vk::ImageLayout::eGeneral, gpu::access::none, computeRead)});
    }
}

// The ray casters report through the status buffer; it is zeroed before a two-pass or layers frame.
void Renderer::resetStatus(vk::CommandBuffer cmd) {
    cmd.fillBuffer(targets_->status.handle(), 0, VK_WHOLE_SIZE, 0);
    gpu::pipelineBarrier(
        cmd, {}, {gpu::bufferBarrier(targets_->status, gpu::access::transferWrite, computeReadWrite)});
}

// The part of `bounds` a dispatch covers: its intersection with `rect`, begun on a multiple of 8 in
// both directions (the casts' 8x8 tiles share a depth grid, ray.glsl); `whole` when that is all of
// `bounds` begun on such a multiple, as a dispatch over every texel would be.
Renderer::Part Renderer::partOf(glm::ivec4 rect, glm::ivec4 bounds) {
    if (debug::wholeDispatchFromEnv()) rect = bounds;
    glm::ivec4 r(std::max(rect.x, bounds.x) & ~7, std::max(rect.y, bounds.y) & ~7, std::min(rect.z, bounds.z),
                 std::min(rect.w, bounds.w));
    bool whole = r.x == (bounds.x & ~7) && r.y == (bounds.y & ~7) && r.z == bounds.z && r.w == bounds.w;
    return {whole ? glm::ivec4(bounds.x & ~7, bounds.y & ~7, bounds.z, bounds.w) : r, whole};
}

// What a ray that meets nothing writes: the background, transparent.
vk::ClearColorValue Renderer::background(const FrameSetup& setup) {
    const glm::vec4& bg = setup.uniforms.background;
    return vk::ClearColorValue(std::array<float, 4>{bg.r, bg.g, bg.b, 0.0f});
}

// Clears whole images that dispatches then write in part, ordered after every earlier compute
// access and before the dispatches'.
void Renderer::clearImages(vk::CommandBuffer cmd, const std::vector<Clear>& clears) {
    if (clears.empty()) return;
    std::vector<vk::ImageMemoryBarrier2> before, after;
    for (const Clear& c : clears)
        before.push_back(gpu::imageBarrier(*c.image, vk::ImageLayout::eGeneral, computeReadWrite,
                                           gpu::access::clearWrite));
    gpu::pipelineBarrier(cmd, before);
    for (const Clear& c : clears) {
        cmd.clearColorImage(c.image->handle(), vk::ImageLayout::eGeneral, c.value, gpu::wholeImage(*c.image));
        after.push_back(gpu::imageBarrier(*c.image, vk::ImageLayout::eGeneral, gpu::access::clearWrite,
                                          computeReadWrite));
    }
    gpu::pipelineBarrier(cmd, after);
}

// The flags a ray-cast program is specialized for in this frame (raycast.h): the code of every
// feature the frame does not use is left out of the pipeline.
int Renderer::castFlags(Program program, const FrameSetup& setup, bool hybrid) const {
    int flags = loopLimited_ ? RAYCAST_FLAG_LOOP_LIMIT : 0;
    if (setup.uniforms.surfaces.x != 0) flags |= RAYCAST_FLAG_SURFACES;
    if (debug::shadeInStepFromEnv() ||
        (loopLimited_ && !debug::deferAlwaysFromEnv() && !deferredShadingFits(program, setup)))
        flags |= RAYCAST_FLAG_SHADE_IN_STEP;
    if (!clearPassFits(program, setup, (flags & RAYCAST_FLAG_SHADE_IN_STEP) == 0))
        flags |= RAYCAST_FLAG_NO_CLEAR_PASS;
    if (program != Program::RaycastLayers) return flags;
    const RendererOptions& o = targets_->options();
    if (o.countOverlap) flags |= RAYCAST_FLAG_COUNT_OVERLAP;
    switch (o.layerInit) {
    case LayerInit::Clear:
        break; // non-empty segments only, into a cleared array
    case LayerInit::FullWrite:
        flags |= RAYCAST_FLAG_FULL_WRITE;
        break;
    case LayerInit::Spans:
        flags |= RAYCAST_FLAG_SPANS;
        break;
    }
    if (improvements_.pathCorrection) flags |= RAYCAST_FLAG_PATH_CORRECTION;
    // The hybrid composite reads spans whatever the initialisation, and where rays stopped.
    if (hybrid) flags |= RAYCAST_FLAG_SPANS | RAYCAST_FLAG_MARK_TERMINATION;
    if (setup.uniforms.march.z > 0.99f) flags |= RAYCAST_FLAG_DIRECT_SEGMENTS;
    return flags;
}

PipelineKey Renderer::castKeyFor(Program program, const FrameSetup& setup, bool hybrid) const {
    return castKey(program, setup.variant, scene_.volumeLayout(), castFlags(program, setup, hybrid));
}

// The sub-pixel variant (8/7 of the rays) is created only when a frame asks for it (the cache creates
// every pipeline on first use). On llvmpipe the pipelines count their loop passes (fused.h).
PipelineKey Renderer::fusedKey(const CastVariant& variant) const {
    return castKey(improvements_.subpixel ? Program::FusedSubpixel : Program::Fused, variant,
                   scene_.volumeLayout(), loopLimited_ ? 1 : 0, targets_->ring.spec());
}

// What a fused frame's loop count depends on beyond its samples per ray: the pipeline and the
// switches that change how far rays march (stereo ERT) or what a segment costs (path correction).
Renderer::FusedMeasureKey Renderer::fusedMeasureKey(const CastVariant& variant) const {
    return {fusedKey(variant), improvements_.stereoErt, improvements_.pathCorrection};
}

void Renderer::recordTwoPass(vk::CommandBuffer cmd, const FrameSetup& setup) {
    StereoTargets& t = *targets_;
    resetStatus(cmd);
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(t.left, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
              gpu::imageBarrier(t.reference, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite)});
    const auto& raycast = pipelines_.pipeline(castKeyFor(Program::Raycast, setup, false));
    const std::pair<Pass, vk::DescriptorSet> eyes[] = {{Pass::Left, t.setLeft}, {Pass::Right, t.setRight}};
    gpu::Image* images[] = {&t.left, &t.reference};
    glm::ivec4 image(0, 0, int(t.options().width), int(t.options().height));
    // Both clears before both casts, so that the eyes' dispatches need no barrier between them. Not
    // in the eyes' sections: the baseline of V leaves them out, the stereo frame's include its own.
    Part parts[] = {partOf(setup.eyeRects[0], image), partOf(setup.eyeRects[1], image)};
    std::vector<Clear> clears;
    for (int eye = 0; eye < 2; ++eye)
        if (!parts[eye].whole) clears.push_back({images[eye], background(setup)});
    clearImages(cmd, clears);
    for (int eye = 0; eye < 2; ++eye) {
        auto scope = timer_.scope(cmd, eyes[eye].first);
        const Part& part = parts[eye];
        if (part.empty()) continue;
        shader::RaycastPush push{.eye = eye, .firstColumn = part.rect.x, .firstRow = part.rect.y, .pad1 = 0};
        bindAndPush(cmd, raycast, eyes[eye].second, &push, sizeof(push));
        cmd.dispatch(groups(part.rect.z - part.rect.x, RAYCAST_WG_X),
                     groups(part.rect.w - part.rect.y, RAYCAST_WG_Y), 1);
    }
    gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(t.status, computeReadWrite, gpu::access::hostRead)});
}

void Renderer::recordLayers(vk::CommandBuffer cmd, const FrameSetup& setup, bool hybrid) {
    StereoTargets& t = *targets_;
    const RendererOptions& o = t.options();
    bool clear = o.layerInit == LayerInit::Clear;
    auto layerFirst = clear ? gpu::access::clearWrite : computeWrite;
    resetStatus(cmd);
    if (hybrid) resetRecast(cmd);
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(t.left, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
              gpu::imageBarrier(hybrid ? t.hybridRight : t.right, vk::ImageLayout::eGeneral, computeReadWrite,
                                computeWrite),
              gpu::imageBarrier(*t.layers, vk::ImageLayout::eGeneral, computeReadWrite, layerFirst)});
    gpu::pipelineBarrier(cmd,
                         {gpu::imageBarrier(t.spans, vk::ImageLayout::eGeneral, computeRead, computeWrite)},
                         {gpu::bufferBarrier(t.rows, computeRead, gpu::access::transferWrite)});
    cmd.fillBuffer(t.rows.handle(), 0, VK_WHOLE_SIZE, 0);
    gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(t.rows, gpu::access::transferWrite, computeReadWrite)});
    if (o.countOverlap) {
        cmd.fillBuffer(t.overlap.handle(), 0, VK_WHOLE_SIZE, 0);
        gpu::pipelineBarrier(cmd, {},
                             {gpu::bufferBarrier(t.overlap, gpu::access::transferWrite, computeReadWrite)});
    }
    {
        auto stereo = timer_.scope(cmd, Pass::Stereo);
        {
            auto scope = timer_.scope(cmd, Pass::Clear);
            if (clear) {
                vk::ClearColorValue zero(std::array<float, 4>{0.0f, 0.0f, 0.0f, 0.0f});
                cmd.clearColorImage(t.layers->handle(), vk::ImageLayout::eGeneral, zero,
                                    gpu::wholeImage(*t.layers));
                gpu::pipelineBarrier(cmd, {gpu::imageBarrier(*t.layers, vk::ImageLayout::eGeneral,
                                                             gpu::access::clearWrite, computeWrite)});
            }
        }
        {
            auto scope = timer_.scope(cmd, Pass::CastLayers);
            // Workgroups start on a multiple of 8 so that they coincide with the 8x8 tiles whose rays
            // share a depth grid (ray.glsl); columns before window.z return at once.
            // Rays that miss the box are not cast where what they would write can be cleared: the
            // left image's background and empty span records. A full write must zero their windows.
            const auto& window = setup.uniforms.window;
            glm::ivec4 columns(window.z, 0, window.w, int(o.height));
            Part part = o.layerInit == LayerInit::FullWrite || o.countOverlap
                            ? partOf(columns, columns)
                            : partOf(setup.eyeRects[0], columns);
            if (!part.whole)
                clearImages(cmd, {{&t.left, background(setup)},
                                  {&t.spans, vk::ClearColorValue{.uint32 = std::array<std::uint32_t, 4>{
                                                                     SC_EMPTY_SPAN, 0u, 0u, 0u}}}});
            if (!part.empty()) {
                shader::RaycastPush push{
                    .eye = 0, .firstColumn = part.rect.x, .firstRow = part.rect.y, .pad1 = 0};
                bindAndPush(cmd, pipelines_.pipeline(castKeyFor(Program::RaycastLayers, setup, hybrid)),
                            t.setLayers, &push, sizeof(push));
                cmd.dispatch(groups(part.rect.z - part.rect.x, RAYCAST_WG_X),
                             groups(part.rect.w - part.rect.y, RAYCAST_WG_Y), 1);
            }
        }
        gpu::pipelineBarrier(
            cmd,
            {gpu::imageBarrier(*t.layers, vk::ImageLayout::eGeneral, computeWrite, computeRead),
             gpu::imageBarrier(t.spans, vk::ImageLayout::eGeneral, computeWrite, computeRead)},
            {gpu::bufferBarrier(t.rows, computeReadWrite, computeRead)});
        recordComposite(cmd, setup, hybrid);
        if (hybrid) recordRecast(cmd, setup);
    }
    if (o.countOverlap)
        gpu::pipelineBarrier(cmd, {},
                             {gpu::bufferBarrier(t.overlap, computeReadWrite, gpu::access::hostRead)});
    gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(t.status, computeReadWrite, gpu::access::hostRead)});
}

void Renderer::recordComposite(vk::CommandBuffer cmd, const FrameSetup& setup, bool hybrid) {
    StereoTargets& t = *targets_;
    const RendererOptions& o = t.options();
    auto scope = timer_.scope(cmd, Pass::Composite);
    // Outside the box's projection a pixel is background: cleared, as the composite would write
    // it, instead of walked. On llvmpipe an invocation whose walk is empty still runs a pass of it
    // (every loop's first pass runs), with the per-pixel loads, store and list append (notes-3 §41).
    Part part = partOf(setup.eyeRects[1], glm::ivec4(0, 0, int(o.width), int(o.height)));
    if (!part.whole) clearImages(cmd, {{hybrid ? &t.hybridRight : &t.right, background(setup)}});
    if (part.empty()) return;
    glm::ivec4 rect = part.rect, box = setup.eyeRects[1];
    shader::CompositePush push{
        .useSpans = hybrid || o.layerInit == LayerInit::Spans ? 1 : 0,
        .tolerance = improvements_.recastTolerance,
        .originX = rect.x,
        .originY = rect.y,
        .rect = glm::clamp(box, glm::ivec4(0), glm::ivec4(o.width, o.height, o.width, o.height))};
    Program program = hybrid ? Program::CompositeHybrid : Program::Composite;
    bindAndPush(cmd, pipelines_.pipeline({.variant = {program}}),
                hybrid ? t.setCompositeHybrid : t.setComposite, &push, sizeof(push));
    cmd.dispatch(groups(rect.z - rect.x, COMPOSITE_WG_X), groups(rect.w - rect.y, COMPOSITE_WG_Y), 1);
}

// The list is empty and its dispatch zero-sized until the composite appends (recast.h).
void Renderer::resetRecast(vk::CommandBuffer cmd) {
    StereoTargets& t = *targets_;
    gpu::pipelineBarrier(
        cmd, {},
        {gpu::bufferBarrier(t.recast, computeRead | gpu::access::indirectRead | gpu::access::transferRead,
                            gpu::access::transferWrite)});
    const shader::RecastHeader empty{
        .groupsX = 0, .groupsY = 1, .groupsZ = 1, .count = 0, .capacity = t.recastCapacity, .overflow = 0};
    cmd.updateBuffer(t.recast.handle(), 0, sizeof(empty), &empty);
    gpu::pipelineBarrier(cmd, {},
                         {gpu::bufferBarrier(t.recast, gpu::access::transferWrite, computeReadWrite)});
}

// The doubtful pixels, ray cast for the right eye by the two-pass code over the composite's
// values; the list's count, capacity and overflow flag go to status[1..3] for times().
void Renderer::recordRecast(vk::CommandBuffer cmd, const FrameSetup& setup) {
    StereoTargets& t = *targets_;
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(t.hybridRight, vk::ImageLayout::eGeneral, computeWrite, computeReadWrite)},
        {gpu::bufferBarrier(t.recast, computeReadWrite, computeRead | gpu::access::indirectRead)});
    {
        auto scope = timer_.scope(cmd, Pass::Recast);
        shader::RaycastPush push{.eye = 1, .firstColumn = 0, .firstRow = 0, .pad1 = 0};
        bindAndPush(cmd, pipelines_.pipeline(castKeyFor(Program::RaycastRecast, setup, true)), t.setRecast,
                    &push, sizeof(push));
        cmd.dispatchIndirect(t.recast.handle(), 0);
    }
    gpu::pipelineBarrier(cmd, {},
                         {gpu::bufferBarrier(t.recast, computeRead, gpu::access::transferRead),
                          gpu::bufferBarrier(t.status, computeReadWrite, gpu::access::transferWrite)});
    cmd.copyBuffer(t.recast.handle(), t.status.handle(),
                   vk::BufferCopy{offsetof(shader::RecastHeader, count), sizeof(std::uint32_t),
                                  3 * sizeof(std::uint32_t)});
    gpu::pipelineBarrier(cmd, {},
                         {gpu::bufferBarrier(t.status, gpu::access::transferWrite, gpu::access::hostRead)});
}

// One ray per invocation: its samples and rounds, and per sample the probe loops' passes where no
// lane shades it, plus `extraPerSample`. The probe loops of shaded samples come on top; they depend
// on the data (transparent samples are not shaded, opaque ones end the ray): the shaders count them
// and a ray past the budget is refused after the frame (times).
std::uint64_t Renderer::loopPassesPerRay(const FrameSetup& setup, std::uint64_t extraPerSample) const {
    std::uint64_t window = std::uint64_t(setup.uniforms.window.y - setup.uniforms.window.x + 1);
    std::uint64_t perSample =
        1 + extraPerSample + SC_PROBE_IDLE_PASSES(setup.variant.shading, setup.variant.steps, false);
    return perSample * std::uint64_t(setup.maxSamplesPerRay) + 2 * window + 16;
}

// The casts that defer the shading spend more loop passes on a visible sample (raycast.h). Where
// that would pass llvmpipe's budget, the frame shades in step, which gives the same image: it is
// refused only where the old casts were.
bool Renderer::deferredShadingFits(Program program, const FrameSetup& setup) const {
    if (!SC_DEFERS_SHADING(setup.variant.shading)) return true;
    std::uint64_t extra = SC_DEFERRED_EXTRA_PASSES(setup.variant.skip, program == Program::RaycastLayers);
    return loopPassesPerRay(setup, extra) <= kLoopBudget;
}

// Passing transparent samples by their values alone (raycast.h) is for a CPU device, where an `if`
// leaves nothing out (a GPU's divergent branch skips the lookup, and its sampler does it in
// hardware). It needs a TF with transparent entries, a cast without skipping, and room in llvmpipe's
// budget for its extra passes.
bool Renderer::clearPassFits(Program program, const FrameSetup& setup, bool deferred) const {
    glm::vec2 clear = scene_.transferFunction().clearRange();
    if (debug::noClearPassFromEnv() || setup.variant.skip || !(clear.x <= clear.y) ||
        ctx_.properties().deviceType != vk::PhysicalDeviceType::eCpu)
        return false;
    if (!loopLimited_) return true;
    std::uint64_t extra = SC_CLEAR_PASS_EXTRA_PASSES;
    if (deferred && SC_DEFERS_SHADING(setup.variant.shading)) {
        extra += SC_DEFERRED_EXTRA_PASSES(setup.variant.skip, program == Program::RaycastLayers);
        // The layers cast's fetch loop passes each lane on its own and counts the subgroup's sum of
        // their passes (raycast.comp, passClearAlone): a pass a sample for every lane.
        if (program == Program::RaycastLayers)
            extra += std::max(ctx_.subgroups().subgroupSize, ctx_.subgroupSizeControl().maxSize);
    }
    return loopPassesPerRay(setup, extra) <= kLoopBudget;
}

void Renderer::checkLoopBudget(const FrameSetup& setup) const {
    std::uint64_t perRay = loopPassesPerRay(setup, 0);
    if (perRay > kLoopBudget)
        deviceLimitError(
            "a ray of up to " + std::to_string(setup.maxSamplesPerRay) + " samples needs about " +
            std::to_string(perRay) + " loop passes, past llvmpipe's limit of " + std::to_string(kLoopLimit) +
            " per invocation (it would end the loops silently); use a " + "larger --step-factor or a GPU");
}

std::uint32_t Renderer::fusedSpanFor(const FrameSetup& setup) const {
    std::uint32_t width = targets_->options().width;
    std::uint32_t requested = improvements_.fusedSpan ? std::min(improvements_.fusedSpan, width) : width;
    std::int64_t window = setup.uniforms.window.y - setup.uniforms.window.x + 2;
    if (!loopLimited_ || debug::fusedUnboundedFromEnv()) {
        // A CPU device runs a few workgroups at a time (its threads): whole rows cast no halo.
        bool gpu = ctx_.properties().deviceType != vk::PhysicalDeviceType::eCpu;
        return improvements_.fusedSpan || !gpu
                   ? requested
                   : fusedOccupancySpan(width, targets_->options().height, targets_->ring.rows,
                                        std::uint32_t(window));
    }
    // A fused invocation marches one chunk after another, and fused.comp counts its loop passes as
    // llvmpipe does (notes §20). Per chunk: a pass per sample of its longest ray, with its shading
    // probes' idle passes and skipEmpty's (with skipping), and a few per round (segment); with surfaces
    // each ray also scans its window for the farthest right surface (ray.glsl).
    const CastVariant& v = setup.variant;
    std::int64_t perSample = 1 + SC_PROBE_IDLE_PASSES(v.shading, v.steps, true) + (v.skip ? 2 : 0);
    std::int64_t perChunk = perSample * std::int64_t(setup.maxSamplesPerRay) + 2 * window + 8 +
                            (setup.uniforms.surfaces.x != 0 ? window : 0);
    // Shaded samples add their probe loops, as many as the data shades: the last frame of this
    // pipeline measured them, scaled to this frame's samples per ray, with a margin for the next
    // view. The measurement also corrects the worst case where that fell short: a frame cut short
    // is cast again (render), and the frames after it take the measured span.
    if (fusedChunkPasses_ > 0 && fusedMeasuredKey_ == fusedMeasureKey(v) && fusedMeasuredSamples_ > 0) {
        std::int64_t measured = std::int64_t(fusedChunkPasses_) * 5 / 4 *
                                    std::int64_t(setup.maxSamplesPerRay) /
                                    std::int64_t(fusedMeasuredSamples_) +
                                8;
        bool probes = SC_PROBE_PASSES(v.shading, v.directions, v.steps, true) > 0;
        perChunk = probes ? measured : std::max(perChunk, measured);
    }
    std::int64_t stride = improvements_.subpixel ? FUSED_WG_X - 1 : FUSED_WG_X;
    std::int64_t chunks = std::int64_t(kLoopBudget) / perChunk;
    std::int64_t span = (chunks - 2) * stride - window;
    if (fusedSpanCap_ > 0) span = std::min<std::int64_t>(span, fusedSpanCap_);
    if (span < stride)
        deviceLimitError("fused mode: rays of up to " + std::to_string(setup.maxSamplesPerRay) +
                         " samples leave no span of " + "right columns within llvmpipe's limit of " +
                         std::to_string(kLoopLimit) +
                         " loop passes per invocation; use --mode layers, a larger --step-factor or a "
                         "shading model with fewer samples");
    return std::uint32_t(std::min<std::int64_t>(requested, span));
}

void Renderer::recordFused(vk::CommandBuffer cmd, const CastVariant& variant) {
    StereoTargets& t = *targets_;
    if (loopLimited_) resetStatus(cmd); // the loop counts (fused.h, FusedStatus)
    gpu::pipelineBarrier(
        cmd, {gpu::imageBarrier(t.left, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
              gpu::imageBarrier(t.fusedRight, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite)});
    {
        auto stereo = timer_.scope(cmd, Pass::Stereo);
        auto scope = timer_.scope(cmd, Pass::Fused);
        int span = int(fusedSpanUsed_);
        int flags = (improvements_.stereoErt ? FUSED_FLAG_STEREO_ERT : 0) |
                    (improvements_.pathCorrection ? FUSED_FLAG_PATH_CORRECTION : 0);
        shader::FusedPush push{.span = span, .flags = flags, .pad0 = 0, .pad1 = 0};
        const auto& fused = pipelines_.pipeline(fusedKey(variant));
        bindAndPush(cmd, fused, t.setFused, &push, sizeof(push));
        cmd.dispatch(std::uint32_t(groups(int(t.options().width), span)),
                     std::uint32_t(groups(int(t.options().height), int(t.ring.rows))), 1);
    }
    if (loopLimited_)
        gpu::pipelineBarrier(cmd, {},
                             {gpu::bufferBarrier(t.status, computeReadWrite, gpu::access::hostRead)});
}

gpu::Image& Renderer::rightImage(Mode mode) {
    switch (mode) {
    case Mode::Layers:
        return targets_->right;
    case Mode::Hybrid:
        return targets_->hybridRight;
    case Mode::Fused:
        return targets_->fusedRight;
    case Mode::TwoPass:
        break;
    }
    return targets_->reference;
}

ImageRGBA Renderer::read(gpu::Image& image) {
    auto bytes = gpu::downloadImage(ctx_, image);
    const auto& d = image.desc();
    return imageFromHalves(reinterpret_cast<const std::uint16_t*>(bytes.data()), d.extent.width,
                           d.extent.height);
}

ImageRGBA Renderer::readLeft() {
    return read(targets_->left);
}
ImageRGBA Renderer::readRight(Mode mode) {
    return read(rightImage(mode));
}

std::vector<ImageRGBA> Renderer::readLayers() {
    if (!targets_->layers) return {};
    const RendererOptions& o = targets_->options();
    auto bytes = gpu::downloadImage(ctx_, *targets_->layers);
    std::size_t texels = std::size_t(o.width) * o.height;
    const auto* h = reinterpret_cast<const std::uint16_t*>(bytes.data());
    std::vector<ImageRGBA> out;
    for (std::uint32_t l = 0; l < o.layers; ++l)
        out.push_back(imageFromHalves(h + 4 * l * texels, o.width, o.height));
    return out;
}

} // namespace sc::render
