#include "render/stereo_targets.hpp"
#include "core/debug.hpp"
#include "core/error.hpp"
#include "shaders/frame.h"
#include "shaders/fused.h"
#include "shaders/recast.h"
#include "stereo/rig.hpp"
#include <algorithm>

namespace sc::render {
namespace {

// The resources the slots of a set refer to.
struct SlotResources {
    const VolumeScene& scene;
    const StereoTargets& targets;
    const gpu::Image* eye;
};

void writeSet(const gpu::Context& ctx, vk::DescriptorSet set, const gpu::PipelineLayout& layout,
              Program program, const SlotResources& r) {
    gpu::DescriptorWriter w(set, layout);
    const auto& t = r.targets;
    for (const auto& b : programBindings(program)) {
        switch (b.slot) {
        case Slot::Frame:
            w.uniform(b.binding, t.frame);
            break;
        case Slot::Shading:
            w.uniform(b.binding, t.shading);
            break;
        case Slot::Volume:
            w.sampled(b.binding, r.scene.volumeTexture(), r.scene.linear());
            break;
        case Slot::VolumeCubes:
            w.storageImage(b.binding, r.scene.volumeCubes());
            break;
        case Slot::Tf:
            w.sampled(b.binding, r.scene.tfImage(), r.scene.linear());
            break;
        case Slot::Cells:
            w.sampled(b.binding, r.scene.cellsImage(), r.scene.nearest());
            break;
        case Slot::Eye:
            w.storageImage(b.binding, *r.eye);
            break;
        case Slot::Right:
            w.storageImage(b.binding, program == Program::Composite         ? t.right
                                      : program == Program::CompositeHybrid ? t.hybridRight
                                                                            : t.fusedRight);
            break;
        case Slot::Recast:
            w.storageBuffer(b.binding, t.recast);
            break;
        case Slot::Layers:
            w.storageImage(b.binding, *t.layers);
            break;
        case Slot::Overlap:
            w.storageBuffer(b.binding, t.overlap);
            break;
        case Slot::Spans:
            w.storageImage(b.binding, t.spans);
            break;
        case Slot::Rows:
            w.storageBuffer(b.binding, t.rows);
            break;
        case Slot::Status:
            w.storageBuffer(b.binding, t.status);
            break;
        case Slot::Surfaces:
            w.storageImage(b.binding, t.surfaces);
            break;
        case Slot::MeshView:
        case Slot::MeshTexture:
        case Slot::HudPanel:
            throw Error(ErrorKind::Internal, "a graphics pass's slots have no place in a compute set");
        }
    }
    w.commit(ctx);
}

} // namespace

FusedRing fusedRingFor(const gpu::Context& ctx, std::uint32_t maxWindow) {
    FusedRing ring{.slots = 16};
    while (ring.slots < maxWindow + 2 * FUSED_WG_X)
        ring.slots *= 2;
    // fused.comp's rounds are workgroup-uniform when the workgroup is one subgroup. The widest
    // subgroup up to 64 lanes the pipeline can require sets the rows: 8 lanes each.
    const gpu::SubgroupSizeControl& size = ctx.subgroupSizeControl();
    std::uint32_t subgroup = 0;
    for (std::uint32_t s = 64; size.enabled && s >= FUSED_WG_X && !subgroup; s /= 2)
        if (s >= size.minSize && s <= size.maxSize) subgroup = s;
    unsigned forced = debug::fusedRowsFromEnv();
    if (forced && forced != 1 && forced != 2 && forced != 4 && forced != FUSED_MAX_ROWS)
        throw Error(ErrorKind::Input,
                    "STEREOCAST_FUSED_ROWS=" + std::to_string(forced) + ": use 1, 2, 4 or 8");
    ring.rows = forced ? forced : std::max(subgroup / FUSED_WG_X, 1u);
    // Fewer rows before packed slots: rows only cost occupancy, 16 bits cost precision.
    std::uint32_t limit = ctx.limits().maxComputeSharedMemorySize;
    while (ring.rows > 1 && ring.bytes() > limit)
        ring.rows /= 2;
    ring.halfSlots = ring.bytes() > limit;
    if (ring.bytes() > limit)
        deviceLimitError("fused mode needs " + std::to_string(ring.bytes()) +
                         " bytes of shared memory for a " + std::to_string(maxWindow) +
                         "-column re-projection window but " + ctx.deviceName() + " allows " +
                         std::to_string(limit) + " (maxComputeSharedMemorySize); use fewer layers");
    if (forced) {
        ring.workgroupSync = true;
    } else if (subgroup && ring.invocations() <= subgroup) {
        // The required size makes the workgroup one subgroup (a partial one with fewer rows); in a
        // full one the shader numbers its lanes by subgroup invocation (fused.comp).
        ring.subgroups = {.size = subgroup,
                          .fullSubgroups = size.fullSubgroups && ring.invocations() == subgroup};
    } else {
        // Nothing to require: a subgroup may be as narrow as the device's smallest (lavapipe at 4).
        std::uint32_t smallest = size.minSize ? size.minSize : ctx.subgroups().subgroupSize;
        ring.workgroupSync = smallest < ring.invocations();
    }
    return ring;
}

std::uint32_t fusedOccupancySpan(std::uint32_t width, std::uint32_t height, std::uint32_t rows,
                                 std::uint32_t window) {
    std::uint64_t perSpan = std::uint64_t((height + rows - 1) / rows) * FUSED_WG_X * rows;
    std::uint64_t spans = std::max<std::uint64_t>((kFusedTargetInvocations + perSpan - 1) / perSpan, 1);
    std::uint64_t span = (width + spans - 1) / spans;
    span = std::max<std::uint64_t>({span, 4ull * window, FUSED_WG_X});
    return std::uint32_t(std::min<std::uint64_t>(span, width));
}

StereoTargets::StereoTargets(const gpu::Context& ctx, PipelineCache& pipelines, const VolumeScene& scene,
                             const RendererOptions& options)
    : options_(options) {
    if (options.maxWindow > 0) ring = fusedRingFor(ctx, options.maxWindow);
    checkOverlapCounter(ctx);
    createImages(ctx);
    createBuffers(ctx);
    writeSets(ctx, pipelines, scene);
}

void StereoTargets::createImages(const gpu::Context& ctx) {
    using U = vk::ImageUsageFlagBits;
    vk::Extent3D eyeExtent{options_.width, options_.height, 1};
    auto eyeUsage =
        U::eStorage | U::eTransferSrc | U::eTransferDst; // dst: cleared outside the box (renderer)
    left = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "left-eye");
    right = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-layers");
    reference = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-two-pass");
    if (ring.slots) fusedRight = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-fused");
    // Both eyes' surfaces (mesh.h): full size only for a renderer that draws meshes; otherwise one
    // texel per eye, which no ray reads (FrameUniforms::surfaces is 0).
    vk::Extent3D surfaceExtent = options_.surfaces ? eyeExtent : vk::Extent3D{1, 1, 1};
    surfaces = gpu::Image(ctx,
                          {.kind = gpu::ImageKind::e2DArray,
                           .format = vk::Format::eR32G32B32A32Sfloat,
                           .extent = surfaceExtent,
                           .layers = 2,
                           .usage = U::eStorage | U::eColorAttachment | U::eTransferDst | U::eTransferSrc},
                          "surfaces");
    if (options_.surfaces)
        surfaceDepth = gpu::Image(ctx,
                                  {.kind = gpu::ImageKind::e2DArray,
                                   .format = vk::Format::eD32Sfloat,
                                   .extent = surfaceExtent,
                                   .layers = 2,
                                   .usage = U::eDepthStencilAttachment},
                                  "surface-depth");
    if (options_.surfaces)
        for (std::uint32_t eye = 0; eye < 2; ++eye) {
            auto view = [&](const gpu::Image& image) {
                return SC_VK(ctx.device().createImageView(
                    {.image = image.handle(),
                     .viewType = vk::ImageViewType::e2D,
                     .format = image.desc().format,
                     .subresourceRange = {gpu::aspectOf(image.desc().format), 0, 1, eye, 1}}));
            };
            surfaceEyeViews.push_back(view(surfaces));
            depthEyeViews.push_back(view(surfaceDepth));
        }
    if (options_.layers == 0) return;
    hybridRight = gpu::Image(ctx, {.extent = eyeExtent, .usage = eyeUsage}, "right-eye-hybrid");
    std::uint64_t bytes = stereo::eq::layerBytes(options_.width, options_.height, options_.layers);
    auto memory = ctx.physicalDevice().getMemoryProperties();
    std::uint64_t largest = 0;
    for (std::uint32_t i = 0; i < memory.memoryHeapCount; ++i)
        largest = std::max<std::uint64_t>(largest, memory.memoryHeaps[i].size);
    if (bytes > largest)
        deviceLimitError("the layer array needs " + std::to_string(bytes >> 20) +
                         " MiB but the largest memory heap of " + ctx.deviceName() + " has " +
                         std::to_string(largest >> 20) + " MiB");
    layers.emplace(ctx,
                   gpu::ImageDesc{.kind = gpu::ImageKind::e2DArray,
                                  .extent = eyeExtent,
                                  .layers = options_.layers,
                                  .usage = U::eStorage | U::eTransferDst | U::eTransferSrc},
                   "reprojection-layers");
}

// The debug counter keeps one owner per layer texel in one storage buffer binding.
void StereoTargets::checkOverlapCounter(const gpu::Context& ctx) const {
    if (!options_.countOverlap || options_.layers == 0) return;
    std::uint64_t bytes = overlapBytes();
    if (bytes > ctx.limits().maxStorageBufferRange)
        deviceLimitError("--count-overlap needs a " + std::to_string(bytes) +
                         "-byte buffer (4 bytes per layer texel, " + std::to_string(options_.width) + "x" +
                         std::to_string(options_.height) + "x" + std::to_string(options_.layers) + ") but " +
                         ctx.deviceName() + " binds at most " +
                         std::to_string(ctx.limits().maxStorageBufferRange) +
                         " (maxStorageBufferRange); count at a smaller --width/--height");
}

vk::DeviceSize StereoTargets::overlapBytes() const {
    return options_.countOverlap ? 4 + 4 * vk::DeviceSize(options_.width) * options_.height * options_.layers
                                 : 16;
}

void StereoTargets::createBuffers(const gpu::Context& ctx) {
    using B = vk::BufferUsageFlagBits;
    frame = gpu::Buffer(ctx, sizeof(shader::FrameUniforms), B::eUniformBuffer, true, "frame-uniforms");
    shading = gpu::Buffer(ctx, sizeof(shader::ShadingUniforms), B::eUniformBuffer, true, "shading-uniforms");
    status = gpu::Buffer(ctx, 16, B::eStorageBuffer | B::eTransferDst, true, "cast-status");
    if (!layers) return; // the layers mode's bookkeeping; a renderer without layers allocates none of it
    overlap = gpu::Buffer(ctx, overlapBytes(), B::eStorageBuffer | B::eTransferDst, true, "overlap-counter");
    std::uint32_t columns = std::max(options_.castColumns, options_.width);
    if (columns > ctx.limits().maxImageDimension2D)
        deviceLimitError("the guard band casts " + std::to_string(columns) + " left columns for a " +
                         std::to_string(options_.width) + "-pixel eye, but " + ctx.deviceName() +
                         " holds at most " + std::to_string(ctx.limits().maxImageDimension2D) +
                         " per image side (maxImageDimension2D) for their span records; use a larger --near "
                         "or --distance, or a smaller --width or --eye-distance");
    spans = gpu::Image(ctx,
                       {.format = vk::Format::eR32Uint,
                        .extent = {columns, options_.height, 1},
                        // dst: cleared to empty records where the layers cast skips rays (renderer)
                        .usage = vk::ImageUsageFlagBits::eStorage | vk::ImageUsageFlagBits::eTransferDst},
                       "span-records");
    rows = gpu::Buffer(ctx, 8 * vk::DeviceSize(options_.height), B::eStorageBuffer | B::eTransferDst, false,
                       "row-records");
    // Room for every pixel (the composite may doubt all of them) where the device binds that much;
    // a frame that doubts more than fits is refused (Renderer::times).
    vk::DeviceSize range = ctx.limits().maxStorageBufferRange;
    recastCapacity = std::uint32_t(
        std::min<vk::DeviceSize>(vk::DeviceSize(options_.width) * options_.height,
                                 (range - sizeof(shader::RecastHeader)) / sizeof(shader::RecastEntry)));
    recast = gpu::Buffer(
        ctx, sizeof(shader::RecastHeader) + sizeof(shader::RecastEntry) * vk::DeviceSize(recastCapacity),
        B::eStorageBuffer | B::eIndirectBuffer | B::eTransferDst | B::eTransferSrc, false, "recast-list");
}

void StereoTargets::writeSets(const gpu::Context& ctx, PipelineCache& pipelines, const VolumeScene& scene) {
    const gpu::PipelineLayout& cast = pipelines.layout(Program::Raycast);
    std::vector<const gpu::PipelineLayout*> sets{&cast, &cast};
    if (layers)
        sets.insert(sets.end(),
                    {&pipelines.layout(Program::RaycastLayers), &pipelines.layout(Program::Composite),
                     &pipelines.layout(Program::CompositeHybrid), &pipelines.layout(Program::RaycastRecast)});
    if (ring.slots) sets.push_back(&pipelines.layout(Program::Fused));
    pool_ = std::make_unique<gpu::DescriptorPool>(ctx, sets, "stereo-targets");
    auto make = [&](Program program, const gpu::Image* eye, const char* name) {
        const gpu::PipelineLayout& layout = pipelines.layout(program);
        vk::DescriptorSet set = pool_->allocate(layout, name);
        writeSet(ctx, set, layout, program, {scene, *this, eye});
        return set;
    };
    setLeft = make(Program::Raycast, &left, "cast-left");
    setRight = make(Program::Raycast, &reference, "cast-right");
    if (layers) {
        setLayers = make(Program::RaycastLayers, &left, "cast-layers");
        setComposite = make(Program::Composite, nullptr, "composite");
        setCompositeHybrid = make(Program::CompositeHybrid, nullptr, "composite-hybrid");
        setRecast = make(Program::RaycastRecast, &hybridRight, "cast-recast");
    }
    // Fused and sub-pixel fused share one layout (their binding lists are one).
    if (ring.slots) setFused = make(Program::Fused, &left, "fused");
}

} // namespace sc::render
