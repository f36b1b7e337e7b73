// The GPU side of a stereo frame, and the only place that knows the order of passes:
//   two-pass: ray cast the left eye, ray cast the right eye (the baseline, V = 0);
//   layers:   clear the layer array (or let the rays write every texel), ray cast the left eye while
//             re-projecting segments into the layers, composite the right eye from the layers;
//   fused:    one dispatch: left rays re-project into right-pixel accumulators in shared memory and
//             write the right eye directly (no layer array, no composite).
// Lifetimes: the PipelineCache lives with the context, the VolumeScene with the loaded volume, the
// StereoTargets with the size, L and modes (resize() rebuilds them alone).
#pragma once
#include "core/image.hpp"
#include "render/frame_setup.hpp"
#include "render/pipeline_cache.hpp"
#include "render/stereo_targets.hpp"
#include "render/surfaces.hpp"
#include "render/volume_scene.hpp"
#include "vk/timer.hpp"
#include <functional>
#include <memory>

namespace sc::render {

// Hybrid (the default): layers, and the right pixels whose blend the composite cannot vouch for
// (a left ray stopped early before reaching them, or an edge between neighbouring left rays) are
// ray cast for the right eye, as two-pass would.
enum class Mode { TwoPass, Layers, Fused, Hybrid };
inline constexpr Mode kDefaultMode = Mode::Hybrid;
// Layers and hybrid: the modes that cast into the layer array and composite it.
inline bool usesLayers(Mode m) {
    return m == Mode::Layers || m == Mode::Hybrid;
}
const char* modeName(Mode m);
Mode parseMode(const std::string& text);
LayerInit parseLayerInit(const std::string& text);
const char* layerInitName(LayerInit i);

// Switches beyond the paper, per frame.
struct Improvements {
    bool stereoErt = true; // fused: a ray stops when its pixel and the right pixels it feeds are opaque
    // layers, fused: segment opacity corrected for the right ray's path length. Off by default: it
    // changed DSSIM by under 0.005 percentage points on every dataset (docs/notes.md §11).
    bool pathCorrection = false;
    std::uint32_t fusedSpan = 0; // fused: right columns per workgroup (0: the whole row, no halo rays)
    bool subpixel = false;       // fused: right samples interpolated between neighbouring left rays
    // hybrid: a right pixel is re-cast once the estimate of its blend's error passes this (in colour and
    // opacity units, 0..1; composite.comp). 0 re-casts every pixel with any doubt, 1 none.
    float recastTolerance = 0.1f;
};

// The timed sections of a frame (GPU timestamps).
enum class Pass : std::uint32_t {
    Left,
    Right,
    Stereo,
    Clear,
    CastLayers,
    Composite,
    Fused,
    Recast,
    Mesh,
    Count
};

// GPU times of one frame in milliseconds (from timestamps), and the debug counter.
struct FrameTimes {
    double leftMs = 0, rightMs = 0;                  // two-pass
    double clearMs = 0, castMs = 0, compositeMs = 0; // layers
    double stereoMs =
        0; // layers: clear + cast + composite (hybrid: + recast), end to end; fused: its one dispatch
    double recastMs = 0;            // hybrid: the right-eye cast of the doubtful pixels
    std::uint32_t recastPixels = 0; // hybrid: right pixels ray cast
    double meshMs = 0;              // the surface pass (both eyes, every mode), outside the times above
    std::uint32_t overlappingWrites = 0;
    // Fused on llvmpipe (loop-limited): the most loop passes one chunk of 8 rays and one invocation
    // took, as the shader counted them, and how often render() cast the frame again with narrower
    // spans because an invocation passed the budget.
    std::uint32_t fusedChunkPasses = 0, fusedInvocationPasses = 0, fusedRetries = 0;
    // The frame's rays were cut short by llvmpipe's loop limit. render() casts such a frame again; a
    // caller of record() and times() gets narrower spans from the next record() on, but must cast
    // this frame again itself (the preview renders through render() where rendersAgainWhenCut).
    bool loopLimitCut = false;
    std::vector<gpu::GpuTimer::Section> sections; // for traces
};

// V of the paper's eq. 10.
inline double speedup(double tStereo, double tLeft, double tRight) {
    return 1.0 - (tStereo - tLeft) / tRight;
}

// The renderer options a rig implies: its size, layers when `layers` and a fused window when `fused`.
RendererOptions rendererOptionsFor(const stereo::StereoRig& rig, bool layers, bool fused,
                                   LayerInit init = LayerInit::Spans, bool countOverlap = false);
// The same for the rig's volume at any distance from its near plane h on (the preview's zoom moves
// the rig, not the targets): the guard band and the fused window of depths h to infinity.
RendererOptions rendererOptionsForAnyDistance(const stereo::StereoRig& rig, bool layers, bool fused);

class Renderer {
  public:
    Renderer(const gpu::Context& ctx, PipelineCache& pipelines, VolumeScene& scene,
             const RendererOptions& options);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // New size, layer count or modes: waits for the device and rebuilds the targets only.
    void resize(const RendererOptions& options);
    void setImprovements(const Improvements& improvements) { improvements_ = improvements; }
    // Meshes drawn into both eyes before the casts (frames with FrameOptions::surfaces); the
    // targets must have been built with RendererOptions::surfaces. Not owned.
    void setSurfaces(SurfaceScene* surfaces) { surfaces_ = surfaces; }
    const Improvements& improvements() const { return improvements_; }
    // Records, submits and waits; returns the frame's GPU times. A fused frame that llvmpipe's loop
    // limit cut short is cast again with narrower spans (FrameTimes::fusedRetries).
    FrameTimes render(Mode mode, const FrameSetup& frame);
    // For callers that submit themselves (the preview): writes the frame's uniforms and records the
    // passes into `cmd`; the previous frame must have completed. After completion, times() reads the
    // timestamps. The eye images stay in GENERAL layout.
    void record(vk::CommandBuffer cmd, Mode mode, const FrameSetup& frame);
    FrameTimes times(Mode mode);
    // The surface pass of `frame` submitted alone, wall-clock milliseconds to its completion (0 without
    // meshes). lavapipe rasterizes draws after the timestamps around them, so FrameTimes::meshMs
    // reads near 0 there; this measures it.
    double surfacePassWallMs(const FrameSetup& frame);
    gpu::Image& leftImage() { return targets_->left; }
    gpu::Image& rightImage(Mode mode);

    ImageRGBA readLeft(); // the left eye of the last frame (the same rays in both modes)
    // The right eye of the last frame rendered in `mode`: each mode keeps its own image, so a frame
    // can render several modes and read them all afterwards.
    ImageRGBA readRight(Mode mode);
    std::vector<ImageRGBA> readLayers(); // one image per layer (layers mode)
    std::uint64_t layerMemoryBytes() const { return targets_->layerMemoryBytes(); }
    std::uint64_t spanMemoryBytes() const { return targets_->spans.allocationSize(); } // span records
    // Device memory a stereo mode adds to the two-pass renderer's (layers, spans, row and debug
    // records, hybrid: the re-cast list; zero for fused mode), from the real allocations.
    std::uint64_t extraMemoryBytes(Mode mode) const;
    // Fused mode: shared memory per workgroup (no device memory beyond the eye images).
    std::uint32_t fusedSharedBytes() const { return targets_->ring.bytes(); }
    std::uint32_t fusedRing() const { return targets_->ring.slots; }
    // Fused mode: the workgroup this device gets (rows of 8 lanes, required subgroup size, sync path).
    const FusedRing& fusedWorkgroup() const { return targets_->ring; }
    // Whether render() is the way to draw `mode` here: it casts a fused frame again when llvmpipe's
    // loop limit cut it, which a caller recording its own command buffer cannot.
    bool rendersAgainWhenCut(Mode mode) const { return mode == Mode::Fused && loopLimited_; }
    // Fused on llvmpipe, over the renderer's frames: the most loop passes of a chunk and of an
    // invocation, and the frames cast again with narrower spans.
    struct FusedLoopStats {
        std::uint32_t chunkPassesMax = 0, invocationPassesMax = 0, retries = 0;
    };
    const FusedLoopStats& fusedLoopStats() const { return fusedLoopStats_; }
    // Right columns per fused workgroup in the last fused frame (llvmpipe may lower the request).
    std::uint32_t fusedSpanUsed() const { return fusedSpanUsed_; }
    const RendererOptions& options() const { return targets_->options(); }

  private:
    void checkDevice() const;
    bool subgroupShuffleRelative() const;
    void checkFrame(Mode mode, const FrameSetup& setup) const;
    void preparePipelines(Mode mode, const FrameSetup& setup);
    void resetStatus(vk::CommandBuffer cmd);
    int castFlags(Program program, const FrameSetup& setup, bool hybrid) const;
    PipelineKey castKeyFor(Program program, const FrameSetup& setup, bool hybrid) const;
    PipelineKey fusedKey(const CastVariant& variant) const;
    void recordTwoPass(vk::CommandBuffer cmd, const FrameSetup& setup);
    void recordLayers(vk::CommandBuffer cmd, const FrameSetup& setup, bool hybrid);
    void recordComposite(vk::CommandBuffer cmd, const FrameSetup& setup, bool hybrid);
    struct Part {
        glm::ivec4 rect; // x0, y0, x1, y1
        bool whole;
        bool empty() const { return rect.z <= rect.x || rect.w <= rect.y; }
    };
    static Part partOf(glm::ivec4 rect, glm::ivec4 bounds);
    static vk::ClearColorValue background(const FrameSetup& setup);
    struct Clear {
        gpu::Image* image;
        vk::ClearColorValue value;
    };
    static void clearImages(vk::CommandBuffer cmd, const std::vector<Clear>& clears);
    void resetRecast(vk::CommandBuffer cmd);
    void recordRecast(vk::CommandBuffer cmd, const FrameSetup& setup);
    void recordFused(vk::CommandBuffer cmd, const CastVariant& variant);
    void recordSurfaces(vk::CommandBuffer cmd, const FrameSetup& setup);
    double submitAndWait(const std::function<void(vk::CommandBuffer)>& recordInto);
    // llvmpipe ends an invocation's loops after 65535 iterations in all: refuse frames whose rays
    // could exceed it (two-pass, layers) and size fused spans to stay below it (throws when none fits).
    void checkLoopBudget(const FrameSetup& setup) const;
    std::uint64_t loopPassesPerRay(const FrameSetup& setup, std::uint64_t extraPerSample) const;
    bool deferredShadingFits(Program program, const FrameSetup& setup) const;
    // Whether the casts pass transparent samples without the TF lookup (RAYCAST_FLAG_NO_CLEAR_PASS);
    // `deferred`: the cast defers its shading.
    bool clearPassFits(Program program, const FrameSetup& setup, bool deferred) const;
    std::uint32_t fusedSpanFor(const FrameSetup& setup) const;
    ImageRGBA read(gpu::Image& image);

    const gpu::Context& ctx_;
    PipelineCache& pipelines_;
    VolumeScene& scene_;
    std::unique_ptr<StereoTargets> targets_;
    SurfaceScene* surfaces_ = nullptr;
    Improvements improvements_;
    std::uint32_t fusedSpanUsed_ = 0;
    bool loopLimited_ = false; // llvmpipe
    // Fused on llvmpipe: the chunk passes the last frame measured, with its key and samples per ray
    // (the span of the next frame with probe shading follows from them), the same of the frame
    // record() last recorded, and a cap on the span while a frame is cast again after a cut (0: none).
    struct FusedMeasureKey {
        PipelineKey pipeline;
        bool stereoErt = false, pathCorrection = false;
        auto operator<=>(const FusedMeasureKey&) const = default;
    };
    FusedMeasureKey fusedMeasureKey(const CastVariant& variant) const;
    std::uint32_t fusedChunkPasses_ = 0, fusedSpanCap_ = 0;
    FusedMeasureKey fusedMeasuredKey_, lastFusedKey_;
    std::uint32_t fusedMeasuredSamples_ = 0, lastFusedSamples_ = 0;
    FusedLoopStats fusedLoopStats_;
    gpu::GpuTimer timer_;
    vk::raii::CommandPool cmdPool_{nullptr}; // before cmds_: destroyed after them
    vk::raii::CommandBuffers cmds_{nullptr};
    vk::raii::Fence fence_{nullptr};
};

} // namespace sc::render
