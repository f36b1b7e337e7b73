// What a renderer writes, with the lifetime of its size, layer count and modes: the eye images, the
// layer array with its span and row records, the per-frame uniform buffers and the descriptor sets
// that tie them to a VolumeScene. Changing L, size or mode rebuilds these alone (Renderer::resize).
#pragma once
#include "render/pipeline_cache.hpp"
#include "render/volume_scene.hpp"
#include "shaders/fused.h"
#include "vk/pipeline.hpp"
#include <memory>
#include <optional>

namespace sc::render {

// How layer texels that no segment reaches become transparent each frame.
enum class LayerInit {
    Clear,     // vkCmdClearColorImage over the whole array before the cast
    FullWrite, // every ray writes zeros to the texels of its window that it has no segment for
    Spans,     // no clear: each ray records the columns it wrote; the composite reads only those
};

struct RendererOptions {
    std::uint32_t width = 0, height = 0; // per eye
    std::uint32_t layers = 0;            // 0: no layer array (two-pass only)
    std::uint32_t castColumns = 0;       // most left columns a layers frame casts (guard bands included)
    LayerInit layerInit = LayerInit::Spans;
    bool countOverlap = false; // debug: count layer texels written by two rays
    // Fused mode: created when maxWindow > 0, the widest re-projection window (window.y - window.x + 1)
    // a frame may have; it sizes the shared-memory accumulators.
    std::uint32_t maxWindow = 0;
    bool surfaces = false; // meshes are drawn: eye-sized surface images (render/surfaces.hpp)
};

// Shared-memory accumulators of a fused workgroup for a window of `maxWindow` columns: ring slots
// (a power of two) per image row and their format, checked against the device's limit; how many
// image rows a workgroup holds, and how its invocations synchronise on this device.
struct FusedRing {
    std::uint32_t slots = 0;
    bool halfSlots = false;         // packed 16-bit pairs (8 bytes) instead of floats (16 bytes)
    std::uint32_t rows = 1;         // image rows per workgroup: 8 x rows invocations (FUSED_SPEC_INVOCATIONS)
    bool workgroupSync = false;     // the workgroup may span several subgroups: shared-memory collectives
    gpu::SubgroupRequest subgroups; // the subgroup size the pipeline requires (0: none)
    std::uint32_t invocations() const { return FUSED_WG_X * rows; }
    FusedSpec spec() const {
        return {.ring = int(slots),
                .halfSlots = halfSlots ? 1 : 0,
                .workgroupSync = workgroupSync ? 1 : 0,
                .invocations = int(invocations()),
                .subgroupSize = int(subgroups.size),
                .fullSubgroups = subgroups.fullSubgroups ? 1 : 0};
    }
    // Shared memory per workgroup: the rows' rings and the collectives' scratch (fused.h).
    std::uint32_t bytes() const {
        return rows * slots * (halfSlots ? 8u : 16u) + invocations() * FUSED_COLLECTIVE_BYTES_PER_INVOCATION;
    }
};
FusedRing fusedRingFor(const gpu::Context& ctx, std::uint32_t maxWindow);

// Invocations a fused dispatch should have in flight on a GPU ("tens of thousands").
inline constexpr std::uint32_t kFusedTargetInvocations = 65536;
// Right columns per fused workgroup on a GPU. Whole rows make height / rows workgroups (1200 at the
// Vive size, 300 with 4 rows), far too few for a large GPU. Spans of S columns make ceil(width / S)
// times as many, and each casts the rays that reach its columns from outside too, about `window`
// more. The widest span that reaches kFusedTargetInvocations, but never under 4 windows (at most a
// quarter more rays) nor wider than the row.
std::uint32_t fusedOccupancySpan(std::uint32_t width, std::uint32_t height, std::uint32_t rows,
                                 std::uint32_t window);

class StereoTargets {
  public:
    StereoTargets(const gpu::Context& ctx, PipelineCache& pipelines, const VolumeScene& scene,
                  const RendererOptions& options);
    StereoTargets(const StereoTargets&) = delete;
    StereoTargets& operator=(const StereoTargets&) = delete;

    const RendererOptions& options() const { return options_; }
    // right: the layers mode's, hybridRight: the hybrid mode's (both with the layer array),
    // reference: two-pass
    gpu::Image left, right, hybridRight, reference, fusedRight;
    std::optional<gpu::Image> layers;
    // Both eyes' surfaces, layer = eye (mesh.h: rgb colour, a eye depth), and the pass's depth buffer.
    gpu::Image surfaces, surfaceDepth;
    // One 2D view per eye of each (the surface pass without multiview, render/surfaces.cpp).
    std::vector<vk::raii::ImageView> surfaceEyeViews, depthEyeViews;
    // recast: the hybrid mode's re-cast list (recast.h), with the layer array
    gpu::Buffer frame, shading, status, overlap, rows, recast;
    // Span records (raycast.h), one texel per cast column and row: an image, since llvmpipe loads
    // 32-bit texels of a vector with one gather and a storage buffer lane by lane (notes-2 §36).
    gpu::Image spans;
    FusedRing ring; // slots == 0 without fused mode
    vk::DescriptorSet setLeft{}, setRight{}, setLayers{}, setComposite{}, setFused{};
    vk::DescriptorSet setCompositeHybrid{}, setRecast{};

    std::uint64_t layerMemoryBytes() const { return layers ? layers->allocationSize() : 0; }
    std::uint64_t recastMemoryBytes() const { return recast.allocationSize(); }
    // Entries of the re-cast list: every pixel, unless the device binds less (maxStorageBufferRange).
    std::uint32_t recastCapacity = 0;
    // The bookkeeping of the layers mode: span, row and overlap records.
    std::uint64_t recordMemoryBytes() const {
        return spans.allocationSize() + rows.allocationSize() + overlap.allocationSize();
    }

  private:
    void checkOverlapCounter(const gpu::Context& ctx) const;
    vk::DeviceSize overlapBytes() const;
    void createImages(const gpu::Context& ctx);
    void createBuffers(const gpu::Context& ctx);
    void writeSets(const gpu::Context& ctx, PipelineCache& pipelines, const VolumeScene& scene);
    RendererOptions options_;
    std::unique_ptr<gpu::DescriptorPool> pool_;
};

} // namespace sc::render
