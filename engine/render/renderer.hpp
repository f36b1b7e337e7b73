// The GPU side of a stereo frame, and the only place that knows the order of passes:
//   two-pass: ray cast the left eye, ray cast the right eye (the baseline, V = 0);
//   layers:   clear the layer array (or let the rays write every texel), ray cast the left eye while
//             re-projecting segments into the layers, composite the right eye from the layers;
//   fused:    one dispatch: left rays re-project into right-pixel accumulators in shared memory and
//             write the right eye directly (no layer array, no composite).
#pragma once
#include "core/image.hpp"
#include "render/cells.hpp"
#include "render/frame_setup.hpp"
#include "shaders/frame.h"
#include "vk/pipeline.hpp"
#include "vk/timer.hpp"
#include "volume/transfer_function.hpp"
#include <array>
#include <map>
#include <memory>
#include <optional>

namespace sc::render {

enum class Mode { TwoPass, Layers, Fused };
const char* modeName(Mode m);
Mode parseMode(const std::string& text);

// How layer texels that no segment reaches become transparent each frame.
enum class LayerInit {
    Clear,     // vkCmdClearColorImage over the whole array before the cast
    FullWrite, // every ray writes zeros to the texels of its window that it has no segment for
    Spans,     // no clear: each ray records the columns it wrote; the composite reads only those
};
LayerInit parseLayerInit(const std::string& text);
const char* layerInitName(LayerInit i);

struct RendererOptions {
    std::uint32_t width = 0, height = 0; // per eye
    std::uint32_t layers = 0;            // 0: no layer array (two-pass only)
    std::uint32_t castColumns = 0;       // most left columns a layers frame casts (guard bands included)
    LayerInit layerInit = LayerInit::Spans;
    bool countOverlap = false;           // debug: count layer texels written by two rays
    // Fused mode: created when maxWindow > 0, the widest re-projection window (window.y - window.x + 1)
    // a frame may have; it sizes the shared-memory accumulators.
    std::uint32_t maxWindow = 0;
};

// Switches beyond the paper, per frame.
struct Improvements {
    bool stereoErt = true;       // fused: a ray stops when its pixel and the right pixels it feeds are opaque
    // layers, fused: segment opacity corrected for the right ray's path length. Off by default: it
    // changed DSSIM by under 0.005 percentage points on every dataset (docs/notes.md §11).
    bool pathCorrection = false;
    std::uint32_t fusedSpan = 0; // fused: right columns per workgroup (0: the whole row, no halo rays)
    bool subpixel = false;       // fused: right samples interpolated between neighbouring left rays
};

// GPU times of one frame in milliseconds (from timestamps), and the debug counter.
struct FrameTimes {
    double leftMs = 0, rightMs = 0;                  // two-pass
    double clearMs = 0, castMs = 0, compositeMs = 0; // layers
    double stereoMs = 0; // layers: clear + cast + composite, end to end; fused: its one dispatch
    std::uint32_t overlappingWrites = 0;
    std::vector<gpu::GpuTimer::Section> sections; // for traces
};

class Renderer {
public:
    Renderer(const gpu::Context& ctx, const Volume& volume, const TransferFunction& tf, const RendererOptions& options);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    void setTransferFunction(const TransferFunction& tf);
    void setImprovements(const Improvements& improvements) { improvements_ = improvements; }
    const Improvements& improvements() const { return improvements_; }
    // Records, submits and waits; returns the frame's GPU times.
    FrameTimes render(Mode mode, const FrameSetup& frame);
    // For callers that submit themselves (the preview): writes the frame's uniforms and records the
    // passes into `cmd`; the previous frame must have completed. After completion, times() reads the
    // timestamps. The eye images stay in GENERAL layout.
    void record(vk::CommandBuffer cmd, Mode mode, const FrameSetup& frame);
    FrameTimes times(Mode mode);
    gpu::Image& leftImage() { return left_; }
    gpu::Image& rightImage(Mode mode);

    ImageRGBA readLeft(); // the left eye of the last frame (the same rays in both modes)
    // The right eye of the last frame rendered in `mode`: each mode keeps its own image, so a frame
    // can render several modes and read them all afterwards.
    ImageRGBA readRight(Mode mode);
    std::vector<ImageRGBA> readLayers();       // one image per layer (layers mode)
    std::uint64_t layerMemoryBytes() const;    // the layer array's real allocation
    std::uint64_t spanMemoryBytes() const;     // the span records' allocation (spans mode)
    // Device memory a stereo mode adds to the two-pass renderer's (layers, spans, row and debug
    // records; zero for fused mode), from the real allocations.
    std::uint64_t extraMemoryBytes() const;
    // Fused mode: shared memory per workgroup (no device memory beyond the eye images).
    std::uint32_t fusedSharedBytes() const { return fusedRing_ * (fusedHalfSlots_ ? 8u : 16u); }
    std::uint32_t fusedRing() const { return fusedRing_; }
    // Right columns per fused workgroup in the last fused frame (llvmpipe may lower the request).
    std::uint32_t fusedSpanUsed() const { return fusedSpanUsed_; }
    const RendererOptions& options() const { return options_; }

private:
    void recordTwoPass(vk::CommandBuffer cmd);
    void recordLayers(vk::CommandBuffer cmd, const shader::FrameUniforms& frame);
    void recordFused(vk::CommandBuffer cmd);
    // llvmpipe ends an invocation's loops after 65535 iterations in all: refuse frames whose rays
    // could exceed it (two-pass, layers) and size fused spans to stay below it (throws when none fits).
    void checkLoopBudget(const FrameSetup& setup) const;
    std::uint32_t fusedSpanFor(const FrameSetup& setup) const;
    ImageRGBA read(gpu::Image& image);

    const gpu::Context& ctx_;
    RendererOptions options_;
    vk::raii::Sampler sampler_{nullptr}, nearest_{nullptr};
    void updateCells(glm::vec2 classifyMap);
    CellRanges cellRanges_;
    TransferFunction tfCopy_;
    std::optional<glm::vec2> cellsMap_; // the map the occupancy grid was classified for
    gpu::Image cells_;
    gpu::Image volume_, tf_, left_, right_, reference_, fusedRight_;
    Improvements improvements_;
    std::uint32_t fusedRing_ = 0, fusedSpanUsed_ = 0;
    bool loopLimited_ = false; // llvmpipe
    bool fusedHalfSlots_ = false;
    std::optional<gpu::Image> layers_;
    gpu::Buffer frame_, shading_, overlap_, spans_, rows_;
    // Ray-cast pipelines per shading variant (model, random directions, steps), created on first use.
    struct CastPipelines {
        std::unique_ptr<gpu::ComputePipeline> plain, layers, fused, fusedSubpixel;
    };
    using ShadingKey = std::array<int, 4>; // model, random directions, steps, empty-space skipping
    CastPipelines& castPipelines(const ShadingKey& key);
    std::unique_ptr<gpu::ComputePipeline> makeFusedPipeline(const ShadingKey& key, bool subpixel);
    std::map<ShadingKey, CastPipelines> cast_;
    ShadingKey shadingKey_{0, 1, 0, 0}; // variant of the frame being recorded
    std::unique_ptr<gpu::ComputePipeline> composite_;
    std::unique_ptr<gpu::DescriptorPool> pool_;
    vk::DescriptorSet setLeft_{}, setRight_{}, setLayers_{}, setComposite_{}, setFused_{};
    gpu::GpuTimer timer_;
    vk::raii::CommandPool cmdPool_{nullptr}; // before cmds_: destroyed after them
    vk::raii::CommandBuffers cmds_{nullptr};
    vk::raii::Fence fence_{nullptr};
};

} // namespace sc::render
