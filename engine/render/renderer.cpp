#include "render/renderer.hpp"
#include "shaders/composite.h"
#include "shaders/fused.h"
#include "shaders/raycast.h"
#include "vk/sync.hpp"
#include <cstring>

namespace sc::render {
namespace {

using gpu::access::computeRead;
using gpu::access::computeReadWrite;
using gpu::access::computeWrite;

std::uint32_t groups(int n, int size) { return std::uint32_t((n + size - 1) / size); }

void requireFormat(const gpu::Context& ctx, vk::Format f, vk::FormatFeatureFlags need, const char* what) {
    auto props = ctx.physicalDevice().getFormatProperties(f);
    if ((props.optimalTilingFeatures & need) != need)
        deviceLimitError(ctx.deviceName() + " cannot use " + vk::to_string(f) + " for " + what);
}

vk::raii::Sampler clampSampler(const gpu::Context& ctx, vk::Filter filter, const char* name) {
    vk::raii::Sampler sampler = SC_VK(ctx.device().createSampler({.magFilter = filter,
                                                                  .minFilter = filter,
                                                                  .mipmapMode = vk::SamplerMipmapMode::eNearest,
                                                                  .addressModeU = vk::SamplerAddressMode::eClampToEdge,
                                                                  .addressModeV = vk::SamplerAddressMode::eClampToEdge,
                                                                  .addressModeW = vk::SamplerAddressMode::eClampToEdge,
                                                                  .maxLod = 0.0f}));
    ctx.name(*sampler, name);
    return sampler;
}

// RGBA16F texels, tightly packed, to a float image.
ImageRGBA imageFromHalves(const std::uint16_t* h, std::uint32_t width, std::uint32_t height) {
    ImageRGBA out(width, height);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
        out.pixels[i] = glm::vec4(gpu::halfToFloat(h[4 * i]), gpu::halfToFloat(h[4 * i + 1]),
                                  gpu::halfToFloat(h[4 * i + 2]), gpu::halfToFloat(h[4 * i + 3]));
    return out;
}

} // namespace

const char* modeName(Mode m) {
    switch (m) {
    case Mode::TwoPass: return "two-pass";
    case Mode::Layers: return "layers";
    case Mode::Fused: return "fused";
    }
    return "?";
}
Mode parseMode(const std::string& t) {
    for (Mode m : {Mode::TwoPass, Mode::Layers, Mode::Fused})
        if (t == modeName(m)) return m;
    inputError("unknown mode '" + t + "' (modes: two-pass, layers, fused)");
}
const char* layerInitName(LayerInit i) {
    switch (i) {
    case LayerInit::Clear: return "clear";
    case LayerInit::FullWrite: return "full-write";
    case LayerInit::Spans: return "spans";
    }
    return "?";
}
LayerInit parseLayerInit(const std::string& t) {
    for (LayerInit i : {LayerInit::Clear, LayerInit::FullWrite, LayerInit::Spans})
        if (t == layerInitName(i)) return i;
    inputError("unknown layer init '" + t + "' (clear, full-write, spans)");
}

Renderer::Renderer(const gpu::Context& ctx, const Volume& volume, const TransferFunction& tf,
                   const RendererOptions& options)
    : ctx_(ctx), options_(options), timer_(ctx, 8) {
    using F = vk::FormatFeatureFlagBits;
    vk::Format volumeFormat = volume.format == TexelFormat::R8 ? vk::Format::eR8Unorm : vk::Format::eR16Unorm;
    requireFormat(ctx, volumeFormat, F::eSampledImage | F::eSampledImageFilterLinear, "the volume texture");
    requireFormat(ctx, vk::Format::eR16G16B16A16Sfloat, F::eStorageImage | F::eSampledImageFilterLinear,
                  "storage images and the transfer function");
    auto subgroups = ctx.physicalDevice()
                         .getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceSubgroupProperties>()
                         .get<vk::PhysicalDeviceSubgroupProperties>();
    auto needOps = vk::SubgroupFeatureFlagBits::eArithmetic | vk::SubgroupFeatureFlagBits::eVote;
    if ((subgroups.supportedOperations & needOps) != needOps ||
        !(subgroups.supportedStages & vk::ShaderStageFlagBits::eCompute))
        deviceLimitError(ctx.deviceName() + " lacks subgroup arithmetic and vote operations in compute shaders");

    if (options.maxWindow > 0) {
        // fused.comp relies on its 8 invocations forming one subgroup (workgroup-uniform rounds).
        if (subgroups.subgroupSize < FUSED_WG_X)
            deviceLimitError(ctx.deviceName() + " has subgroups of " + std::to_string(subgroups.subgroupSize) +
                             " invocations; fused mode needs at least " + std::to_string(FUSED_WG_X));
        // Accumulators for the columns a chunk of 8 rays reaches plus those still pending.
        fusedRing_ = 16;
        while (fusedRing_ < options.maxWindow + 2 * FUSED_WG_X) fusedRing_ *= 2;
        std::uint32_t limit = ctx.limits().maxComputeSharedMemorySize;
        fusedHalfSlots_ = fusedRing_ * 16u > limit;
        if (fusedSharedBytes() > limit)
            deviceLimitError("fused mode needs " + std::to_string(fusedSharedBytes()) + " bytes of shared memory for a " +
                             std::to_string(options.maxWindow) + "-column re-projection window but " + ctx.deviceName() +
                             " allows " + std::to_string(limit) + " (maxComputeSharedMemorySize); use fewer layers");
    }
    loopLimited_ = ctx.driverId() == vk::DriverId::eMesaLlvmpipe;
    sampler_ = clampSampler(ctx, vk::Filter::eLinear, "linear-clamp");
    nearest_ = clampSampler(ctx, vk::Filter::eNearest, "nearest-clamp");

    std::uint32_t largest = std::max({volume.dims.x, volume.dims.y, volume.dims.z});
    if (largest > ctx.limits().maxImageDimension3D)
        deviceLimitError(volume.name + ": " + std::to_string(volume.dims.x) + "x" + std::to_string(volume.dims.y) + "x" +
                         std::to_string(volume.dims.z) + " exceeds the 3D image limit of " + ctx.deviceName() + " (" +
                         std::to_string(ctx.limits().maxImageDimension3D) +
                         " per side, maxImageDimension3D); pass --max-dim N to downsample");
    using U = vk::ImageUsageFlagBits;
    volume_ = gpu::Image(ctx, {.kind = gpu::ImageKind::e3D, .format = volumeFormat,
                               .extent = {volume.dims.x, volume.dims.y, volume.dims.z},
                               .usage = U::eSampled | U::eTransferDst},
                         "volume:" + volume.name);
    gpu::uploadImage(ctx, volume_, {static_cast<const std::byte*>(volume.textureData()), volume.textureBytes()});
    tf_ = gpu::Image(ctx, {.kind = gpu::ImageKind::e1D, .format = vk::Format::eR16G16B16A16Sfloat,
                           .extent = {TransferFunction::kTableSize, 1, 1}, .usage = U::eSampled | U::eTransferDst},
                     "transfer-function");
    cellRanges_ = buildCellRanges(volume);
    cells_ = gpu::Image(ctx, {.kind = gpu::ImageKind::e3D, .format = vk::Format::eR8Uint,
                              .extent = {cellRanges_.dims.x, cellRanges_.dims.y, cellRanges_.dims.z},
                              .usage = U::eSampled | U::eTransferDst},
                        "macro-cells");
    setTransferFunction(tf);

    vk::Extent3D eyeExtent{options.width, options.height, 1};
    auto eyeUsage = U::eStorage | U::eTransferSrc;
    left_ = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "left-eye");
    right_ = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-layers");
    reference_ = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-two-pass");
    if (fusedRing_) fusedRight_ = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-fused");
    if (options.layers > 0) {
        std::uint64_t bytes = stereo::eq::layerBytes(options.width, options.height, options.layers);
        auto heaps = ctx.physicalDevice().getMemoryProperties().memoryHeaps;
        std::uint64_t largest = 0;
        for (std::uint32_t i = 0; i < ctx.physicalDevice().getMemoryProperties().memoryHeapCount; ++i)
            largest = std::max<std::uint64_t>(largest, heaps[i].size);
        if (bytes > largest)
            deviceLimitError("the layer array needs " + std::to_string(bytes >> 20) + " MiB but the largest memory heap of " +
                             ctx.deviceName() + " has " + std::to_string(largest >> 20) + " MiB");
        layers_.emplace(ctx, gpu::ImageDesc{.kind = gpu::ImageKind::e2DArray, .extent = eyeExtent,
                                            .layers = options.layers,
                                            .usage = U::eStorage | U::eTransferDst | U::eTransferSrc},
                        "reprojection-layers");
    }
    frame_ = gpu::Buffer(ctx, sizeof(shader::FrameUniforms), vk::BufferUsageFlagBits::eUniformBuffer, true,
                         "frame-uniforms");
    shading_ = gpu::Buffer(ctx, sizeof(shader::ShadingUniforms), vk::BufferUsageFlagBits::eUniformBuffer, true,
                           "shading-uniforms");
    if (layers_) { // the layers mode's bookkeeping; a renderer without layers allocates none of it
        vk::DeviceSize overlapBytes =
            options.countOverlap ? 4 + 4 * vk::DeviceSize(options.width) * options.height * options.layers : 16;
        overlap_ = gpu::Buffer(ctx, overlapBytes,
                               vk::BufferUsageFlagBits::eStorageBuffer | vk::BufferUsageFlagBits::eTransferDst, true,
                               "overlap-counter");
        std::uint32_t columns = std::max(options.castColumns, options.width);
        spans_ = gpu::Buffer(ctx, 4 * vk::DeviceSize(columns) * options.height, vk::BufferUsageFlagBits::eStorageBuffer,
                             false, "span-records");
        rows_ = gpu::Buffer(ctx, 8 * vk::DeviceSize(options.height),
                            vk::BufferUsageFlagBits::eStorageBuffer | vk::BufferUsageFlagBits::eTransferDst, false,
                            "row-records");
    }
    using D = vk::DescriptorType;
    const gpu::Binding compositeBindings[] = {{COMPOSITE_BINDING_FRAME, D::eUniformBuffer},
                                              {COMPOSITE_BINDING_LAYERS, D::eStorageImage},
                                              {COMPOSITE_BINDING_IMAGE, D::eStorageImage},
                                              {COMPOSITE_BINDING_SPANS, D::eStorageBuffer},
                                              {COMPOSITE_BINDING_ROWS, D::eStorageBuffer}};
    pool_ = std::make_unique<gpu::DescriptorPool>(ctx, 8);
    auto& none = castPipelines({SHADING_NONE, 1, 0, 0}); // every variant's set layouts are defined identically
    auto castSet = [&](gpu::Image& image, const char* name) {
        vk::DescriptorSet set = pool_->allocate(*none.plain, name);
        gpu::DescriptorWriter(set)
            .uniform(RAYCAST_BINDING_FRAME, frame_)
            .sampled(RAYCAST_BINDING_VOLUME, volume_, *sampler_)
            .sampled(RAYCAST_BINDING_TF, tf_, *sampler_)
            .storageImage(RAYCAST_BINDING_IMAGE, image)
            .uniform(RAYCAST_BINDING_SHADING, shading_)
            .sampled(RAYCAST_BINDING_CELLS, cells_, *nearest_)
            .commit(ctx);
        return set;
    };
    setLeft_ = castSet(left_, "cast-left");
    setRight_ = castSet(reference_, "cast-right");
    if (layers_) {
        composite_ = std::make_unique<gpu::ComputePipeline>(ctx, "composite", compositeBindings,
                                                            sizeof(shader::CompositePush));
        setLayers_ = pool_->allocate(*none.layers, "cast-layers");
        gpu::DescriptorWriter(setLayers_)
            .uniform(RAYCAST_BINDING_FRAME, frame_)
            .sampled(RAYCAST_BINDING_VOLUME, volume_, *sampler_)
            .sampled(RAYCAST_BINDING_TF, tf_, *sampler_)
            .storageImage(RAYCAST_BINDING_IMAGE, left_)
            .storageImage(RAYCAST_BINDING_LAYERS, *layers_)
            .storageBuffer(RAYCAST_BINDING_OVERLAP, overlap_)
            .storageBuffer(RAYCAST_BINDING_SPANS, spans_)
            .storageBuffer(RAYCAST_BINDING_ROWS, rows_)
            .uniform(RAYCAST_BINDING_SHADING, shading_)
            .sampled(RAYCAST_BINDING_CELLS, cells_, *nearest_)
            .commit(ctx);
        setComposite_ = pool_->allocate(*composite_, "composite");
        gpu::DescriptorWriter(setComposite_)
            .uniform(COMPOSITE_BINDING_FRAME, frame_)
            .storageImage(COMPOSITE_BINDING_LAYERS, *layers_)
            .storageImage(COMPOSITE_BINDING_IMAGE, right_)
            .storageBuffer(COMPOSITE_BINDING_SPANS, spans_)
            .storageBuffer(COMPOSITE_BINDING_ROWS, rows_)
            .commit(ctx);
    }
    if (fusedRing_) {
        setFused_ = pool_->allocate(*none.fused, "fused");
        gpu::DescriptorWriter(setFused_)
            .uniform(FUSED_BINDING_FRAME, frame_)
            .sampled(FUSED_BINDING_VOLUME, volume_, *sampler_)
            .sampled(FUSED_BINDING_TF, tf_, *sampler_)
            .storageImage(FUSED_BINDING_LEFT, left_)
            .uniform(FUSED_BINDING_SHADING, shading_)
            .sampled(FUSED_BINDING_CELLS, cells_, *nearest_)
            .storageImage(FUSED_BINDING_RIGHT, fusedRight_)
            .commit(ctx);
    }

    cmdPool_ = SC_VK(ctx.device().createCommandPool(
        {.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer, .queueFamilyIndex = ctx.queueFamily()}));
    cmds_ = SC_VK(vk::raii::CommandBuffers(ctx.device(), {.commandPool = *cmdPool_,
                                                          .level = vk::CommandBufferLevel::ePrimary,
                                                          .commandBufferCount = 1}));
    ctx.name(*cmds_[0], "frame-commands");
    fence_ = SC_VK(ctx.device().createFence({}));
}

Renderer::~Renderer() { ctx_.device().waitIdle(); }

Renderer::CastPipelines& Renderer::castPipelines(const ShadingKey& key) {
    auto it = cast_.find(key);
    if (it != cast_.end()) return it->second;
    using D = vk::DescriptorType;
    const gpu::Binding bindings[] = {{RAYCAST_BINDING_FRAME, D::eUniformBuffer},
                                     {RAYCAST_BINDING_VOLUME, D::eCombinedImageSampler},
                                     {RAYCAST_BINDING_TF, D::eCombinedImageSampler},
                                     {RAYCAST_BINDING_IMAGE, D::eStorageImage},
                                     {RAYCAST_BINDING_SHADING, D::eUniformBuffer},
                                     {RAYCAST_BINDING_CELLS, D::eCombinedImageSampler},
                                     {RAYCAST_BINDING_LAYERS, D::eStorageImage},
                                     {RAYCAST_BINDING_OVERLAP, D::eStorageBuffer},
                                     {RAYCAST_BINDING_SPANS, D::eStorageBuffer},
                                     {RAYCAST_BINDING_ROWS, D::eStorageBuffer}};
    std::string suffix = "_s" + std::to_string(key[0]) + (key[3] ? "_skip" : "");
    const std::int32_t spec[] = {key[1], key[2]}; // random directions, steps (shading.glsl)
    CastPipelines p;
    // The plain variant uses the first six bindings.
    p.plain = std::make_unique<gpu::ComputePipeline>(ctx_, "raycast" + suffix, std::span(bindings, 6),
                                                     sizeof(shader::RaycastPush), spec);
    if (options_.layers > 0)
        p.layers = std::make_unique<gpu::ComputePipeline>(ctx_, "raycast_layers" + suffix, bindings,
                                                          sizeof(shader::RaycastPush), spec);
    if (fusedRing_) p.fused = makeFusedPipeline(key, false);
    return cast_.emplace(key, std::move(p)).first->second;
}

// The sub-pixel variant (8/7 of the rays, unrolled probes: slow to compile) only when a frame asks.
std::unique_ptr<gpu::ComputePipeline> Renderer::makeFusedPipeline(const ShadingKey& key, bool subpixel) {
    using D = vk::DescriptorType;
    const gpu::Binding bindings[] = {{FUSED_BINDING_FRAME, D::eUniformBuffer},
                                     {FUSED_BINDING_VOLUME, D::eCombinedImageSampler},
                                     {FUSED_BINDING_TF, D::eCombinedImageSampler},
                                     {FUSED_BINDING_LEFT, D::eStorageImage},
                                     {FUSED_BINDING_SHADING, D::eUniformBuffer},
                                     {FUSED_BINDING_CELLS, D::eCombinedImageSampler},
                                     {FUSED_BINDING_RIGHT, D::eStorageImage}};
    const std::int32_t spec[] = {key[1], key[2], std::int32_t(fusedRing_), fusedHalfSlots_ ? 1 : 0};
    std::string name = "fused_s" + std::to_string(key[0]) + (subpixel ? "_subpixel" : key[3] ? "_skip" : "");
    return std::make_unique<gpu::ComputePipeline>(ctx_, name, bindings, sizeof(shader::FusedPush), spec);
}

void Renderer::setTransferFunction(const TransferFunction& tf) {
    auto table = tf.halfTable();
    gpu::uploadImage(ctx_, tf_, std::as_bytes(std::span(table)));
    tfCopy_ = tf;
    cellsMap_.reset(); // re-classify the macro cells for the new TF on the next frame
}

void Renderer::updateCells(glm::vec2 map) {
    if (cellsMap_ && *cellsMap_ == map) return;
    auto occupancy = classifyCells(cellRanges_, tfCopy_, map);
    gpu::uploadImage(ctx_, cells_, std::as_bytes(std::span(occupancy)));
    cellsMap_ = map;
}

void Renderer::record(vk::CommandBuffer cmd, Mode mode, const FrameSetup& setup) {
    const shader::FrameUniforms& frame = setup.uniforms;
    if (mode == Mode::Layers && !layers_) throw Error(ErrorKind::Internal, "layers mode on a renderer without layers");
    if (mode == Mode::Fused && (!fusedRing_ || frame.window.y - frame.window.x + 1 > int(options_.maxWindow)))
        throw Error(ErrorKind::Internal, "fused mode on a renderer without it, or a window wider than maxWindow");
    if (mode == Mode::Fused && improvements_.subpixel && frame.classifyMap.z != 0.0f)
        inputError("sub-pixel re-projection and empty-space skipping cannot be combined: a ray's empty stretch "
                   "may be its neighbour's visible one");
    if (std::uint32_t(frame.size.x) != options_.width || std::uint32_t(frame.size.y) != options_.height ||
        (mode == Mode::Layers && std::uint32_t(frame.size.z) != options_.layers))
        throw Error(ErrorKind::Internal, "frame uniforms do not match the renderer's size or layer count");
    const auto& m = setup.shading.model;
    int skip = frame.classifyMap.z != 0.0f ? 1 : 0;
    if (m.x == SHADING_RANDOM)
        shadingKey_ = m.z == 0 ? ShadingKey{SHADING_RANDOM_UNOCCLUDED, 1, 0, skip} : ShadingKey{m.x, m.y, m.z, skip};
    else
        shadingKey_ = ShadingKey{m.x, 1, 0, skip};
    castPipelines(shadingKey_);
    if (frame.classifyMap.z != 0.0f) updateCells(glm::vec2(frame.classifyMap));
    frame_.write(&frame, sizeof(frame));
    shading_.write(&setup.shading, sizeof(setup.shading));
    // Before anything is recorded: a frame past the device's limits throws here.
    if (mode == Mode::Fused)
        fusedSpanUsed_ = fusedSpanFor(setup);
    else if (loopLimited_)
        checkLoopBudget(setup);
    timer_.reset(cmd);
    switch (mode) {
    case Mode::TwoPass: recordTwoPass(cmd); break;
    case Mode::Layers: recordLayers(cmd, frame); break;
    case Mode::Fused: recordFused(cmd); break;
    }
}

FrameTimes Renderer::times(Mode mode) {
    FrameTimes out;
    out.sections = timer_.sections();
    std::map<std::string, double> t;
    for (const auto& sec : out.sections) t[sec.name] += sec.endMs - sec.beginMs;
    out.leftMs = t["left"];
    out.rightMs = t["right"];
    out.clearMs = t["clear"];
    out.castMs = t["cast-layers"];
    out.compositeMs = t["composite"];
    out.stereoMs = t["stereo"];
    if (mode == Mode::Layers && options_.countOverlap)
        std::memcpy(&out.overlappingWrites, overlap_.mapped(), sizeof(std::uint32_t));
    return out;
}

FrameTimes Renderer::render(Mode mode, const FrameSetup& setup) {
    vk::CommandBuffer cmd = *cmds_[0];
    cmd.reset();
    cmd.begin({.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    record(cmd, mode, setup);
    cmd.end();
    vk::CommandBufferSubmitInfo cmdInfo{.commandBuffer = cmd};
    SC_VK(ctx_.queue().submit2(vk::SubmitInfo2{.commandBufferInfoCount = 1, .pCommandBufferInfos = &cmdInfo}, *fence_));
    SC_VK_CHECK(ctx_.device().waitForFences(*fence_, VK_TRUE, UINT64_MAX));
    ctx_.device().resetFences(*fence_);
    return times(mode);
}

void Renderer::recordTwoPass(vk::CommandBuffer cmd) {
    gpu::pipelineBarrier(cmd, {gpu::imageBarrier(left_, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
                               gpu::imageBarrier(reference_, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite)});
    const auto& raycast = *castPipelines(shadingKey_).plain;
    cmd.bindPipeline(vk::PipelineBindPoint::eCompute, raycast.handle());
    const std::pair<const char*, vk::DescriptorSet> eyes[] = {{"left", setLeft_}, {"right", setRight_}};
    for (int eye = 0; eye < 2; ++eye) {
        auto scope = timer_.scope(cmd, eyes[eye].first);
        shader::RaycastPush push{.eye = eye, .firstColumn = 0, .flags = 0, .pad = 0};
        cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, raycast.layout(), 0, eyes[eye].second, {});
        cmd.pushConstants(raycast.layout(), vk::ShaderStageFlagBits::eCompute, 0, sizeof(push), &push);
        cmd.dispatch(groups(int(options_.width), RAYCAST_WG_X), groups(int(options_.height), RAYCAST_WG_Y), 1);
    }
}

void Renderer::recordLayers(vk::CommandBuffer cmd, const shader::FrameUniforms& frame) {
    bool clear = options_.layerInit == LayerInit::Clear;
    auto layerFirst = clear ? gpu::access::clearWrite : computeWrite;
    gpu::pipelineBarrier(cmd, {gpu::imageBarrier(left_, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
                               gpu::imageBarrier(right_, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
                               gpu::imageBarrier(*layers_, vk::ImageLayout::eGeneral, computeReadWrite, layerFirst)});
    gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(spans_, computeRead, computeWrite),
                                   gpu::bufferBarrier(rows_, computeRead, gpu::access::transferWrite)});
    cmd.fillBuffer(rows_.handle(), 0, VK_WHOLE_SIZE, 0);
    gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(rows_, gpu::access::transferWrite, computeReadWrite)});
    if (options_.countOverlap) {
        cmd.fillBuffer(overlap_.handle(), 0, VK_WHOLE_SIZE, 0);
        gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(overlap_, gpu::access::transferWrite, computeReadWrite)});
    }
    {
        auto stereo = timer_.scope(cmd, "stereo");
        {
            auto scope = timer_.scope(cmd, "clear");
            if (clear) {
                vk::ClearColorValue zero(std::array<float, 4>{0.0f, 0.0f, 0.0f, 0.0f});
                cmd.clearColorImage(layers_->handle(), vk::ImageLayout::eGeneral, zero, gpu::wholeImage(*layers_));
                gpu::pipelineBarrier(cmd, {gpu::imageBarrier(*layers_, vk::ImageLayout::eGeneral,
                                                             gpu::access::clearWrite, computeWrite)});
            }
        }
        {
            auto scope = timer_.scope(cmd, "cast-layers");
            int flags = options_.countOverlap ? RAYCAST_FLAG_COUNT_OVERLAP : 0;
            switch (options_.layerInit) {
            case LayerInit::Clear: break; // non-empty segments only, into a cleared array
            case LayerInit::FullWrite: flags |= RAYCAST_FLAG_FULL_WRITE; break;
            case LayerInit::Spans: flags |= RAYCAST_FLAG_SPANS; break;
            }
            if (improvements_.pathCorrection) flags |= RAYCAST_FLAG_PATH_CORRECTION;
            // Workgroups start on a multiple of 8 so that they coincide with the 8x8 tiles whose rays
            // share a depth grid (ray.glsl); columns before window.z return at once.
            int first = frame.window.z & ~7;
            shader::RaycastPush push{.eye = 0, .firstColumn = first, .flags = flags, .pad = 0};
            const auto& raycastLayers = *castPipelines(shadingKey_).layers;
            cmd.bindPipeline(vk::PipelineBindPoint::eCompute, raycastLayers.handle());
            cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, raycastLayers.layout(), 0, setLayers_, {});
            cmd.pushConstants(raycastLayers.layout(), vk::ShaderStageFlagBits::eCompute, 0, sizeof(push), &push);
            cmd.dispatch(groups(frame.window.w - first, RAYCAST_WG_X), groups(int(options_.height), RAYCAST_WG_Y), 1);
        }
        gpu::pipelineBarrier(cmd, {gpu::imageBarrier(*layers_, vk::ImageLayout::eGeneral, computeWrite, computeRead)},
                             {gpu::bufferBarrier(spans_, computeWrite, computeRead),
                              gpu::bufferBarrier(rows_, computeReadWrite, computeRead)});
        {
            auto scope = timer_.scope(cmd, "composite");
            cmd.bindPipeline(vk::PipelineBindPoint::eCompute, composite_->handle());
            cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, composite_->layout(), 0, setComposite_, {});
            shader::CompositePush push{.useSpans = options_.layerInit == LayerInit::Spans ? 1 : 0};
            cmd.pushConstants(composite_->layout(), vk::ShaderStageFlagBits::eCompute, 0, sizeof(push), &push);
            cmd.dispatch(groups(int(options_.width), COMPOSITE_WG_X), groups(int(options_.height), COMPOSITE_WG_Y), 1);
        }
    }
    if (options_.countOverlap)
        gpu::pipelineBarrier(cmd, {}, {gpu::bufferBarrier(overlap_, computeReadWrite, gpu::access::hostRead)});
}

namespace {
// llvmpipe's loop limiter (LP_MAX_TGSI_LOOP_ITERATIONS, shared by all loops of an invocation) and
// a margin for the rounds and small loops that the estimates below leave out.
constexpr std::uint64_t kLoopLimit = 65535, kLoopBudget = 60000;

} // namespace

void Renderer::checkLoopBudget(const FrameSetup& setup) const {
    // One ray per invocation: its samples and rounds. The probe loops of shaded samples come on top;
    // they depend on the data (transparent samples are not shaded, opaque ones end the ray) and stay
    // far below the limit on the datasets measured (docs/notes.md §13).
    std::uint64_t window = std::uint64_t(setup.uniforms.window.y - setup.uniforms.window.x + 1);
    std::uint64_t perRay = std::uint64_t(setup.maxSamplesPerRay) + 2 * window + 16;
    if (perRay > kLoopBudget)
        deviceLimitError("a ray of up to " + std::to_string(setup.maxSamplesPerRay) + " samples needs about " +
                         std::to_string(perRay) + " loop iterations, past llvmpipe's limit of " +
                         std::to_string(kLoopLimit) + " per invocation (it would end the loops silently); use a " +
                         "larger --step-factor or a GPU");
}

std::uint32_t Renderer::fusedSpanFor(const FrameSetup& setup) const {
    std::uint32_t requested = improvements_.fusedSpan ? std::min(improvements_.fusedSpan, options_.width) : options_.width;
    if (!loopLimited_) return requested;
    // A fused invocation marches one chunk after another: per chunk the samples of its longest ray
    // (probe loops are unrolled there) plus a few iterations per round.
    std::int64_t window = setup.uniforms.window.y - setup.uniforms.window.x + 2;
    std::int64_t perChunk = std::int64_t(setup.maxSamplesPerRay) + 2 * window + 8;
    std::int64_t stride = improvements_.subpixel ? FUSED_WG_X - 1 : FUSED_WG_X;
    std::int64_t chunks = std::int64_t(kLoopBudget) / perChunk;
    std::int64_t span = (chunks - 2) * stride - window;
    if (span < stride)
        deviceLimitError("fused mode: rays of up to " + std::to_string(setup.maxSamplesPerRay) + " samples leave no span of " +
                         "right columns within llvmpipe's limit of " + std::to_string(kLoopLimit) +
                         " loop iterations per invocation; use --mode layers or a larger --step-factor");
    return std::uint32_t(std::min<std::int64_t>(requested, span));
}

void Renderer::recordFused(vk::CommandBuffer cmd) {
    gpu::pipelineBarrier(cmd, {gpu::imageBarrier(left_, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite),
                               gpu::imageBarrier(fusedRight_, vk::ImageLayout::eGeneral, computeReadWrite, computeWrite)});
    auto stereo = timer_.scope(cmd, "stereo");
    auto scope = timer_.scope(cmd, "fused");
    int span = int(fusedSpanUsed_);
    int flags = (improvements_.stereoErt ? FUSED_FLAG_STEREO_ERT : 0) |
                (improvements_.pathCorrection ? FUSED_FLAG_PATH_CORRECTION : 0);
    shader::FusedPush push{.span = span, .flags = flags, .pad0 = 0, .pad1 = 0};
    auto& pipelines = castPipelines(shadingKey_);
    if (improvements_.subpixel && !pipelines.fusedSubpixel) pipelines.fusedSubpixel = makeFusedPipeline(shadingKey_, true);
    const auto& fused = improvements_.subpixel ? *pipelines.fusedSubpixel : *pipelines.fused;
    cmd.bindPipeline(vk::PipelineBindPoint::eCompute, fused.handle());
    cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, fused.layout(), 0, setFused_, {});
    cmd.pushConstants(fused.layout(), vk::ShaderStageFlagBits::eCompute, 0, sizeof(push), &push);
    cmd.dispatch(std::uint32_t(groups(int(options_.width), span)), options_.height, 1);
}

gpu::Image& Renderer::rightImage(Mode mode) {
    switch (mode) {
    case Mode::Layers: return right_;
    case Mode::Fused: return fusedRight_;
    case Mode::TwoPass: break;
    }
    return reference_;
}

ImageRGBA Renderer::read(gpu::Image& image) {
    auto bytes = gpu::downloadImage(ctx_, image);
    const auto& d = image.desc();
    return imageFromHalves(reinterpret_cast<const std::uint16_t*>(bytes.data()), d.extent.width, d.extent.height);
}

ImageRGBA Renderer::readLeft() { return read(left_); }
ImageRGBA Renderer::readRight(Mode mode) { return read(rightImage(mode)); }

std::vector<ImageRGBA> Renderer::readLayers() {
    if (!layers_) return {};
    auto bytes = gpu::downloadImage(ctx_, *layers_);
    std::size_t texels = std::size_t(options_.width) * options_.height;
    const auto* h = reinterpret_cast<const std::uint16_t*>(bytes.data());
    std::vector<ImageRGBA> out;
    for (std::uint32_t l = 0; l < options_.layers; ++l)
        out.push_back(imageFromHalves(h + 4 * l * texels, options_.width, options_.height));
    return out;
}

std::uint64_t Renderer::layerMemoryBytes() const { return layers_ ? layers_->allocationSize() : 0; }
std::uint64_t Renderer::spanMemoryBytes() const {
    return layers_ && options_.layerInit == LayerInit::Spans ? spans_.allocationSize() : 0;
}
std::uint64_t Renderer::extraMemoryBytes() const {
    return layerMemoryBytes() + spans_.allocationSize() + rows_.allocationSize() + overlap_.allocationSize();
}

} // namespace sc::render
