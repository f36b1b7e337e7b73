// Scene set-up shared by the GPU tests: one description of volume, TF, rig and frame, the renderer
// built from it on the shared context and pipeline cache, and image expectations that keep the
// images of a failure (actual, expected, diff) next to the message.
#pragma once
#include "render/renderer.hpp"
#include "support.hpp"
#include <memory>
#include <optional>

namespace sc::test {

// The paper's geometry (768^2, L = 32 -> h) carried to the small test images, so that disparities
// relative to the image width are those of the paper's experiments (L comes out near 6 at 128^2).
double paperNearPlane();

struct Scene {
    std::string volume = "phantom", tf = "phantom", hmd = "paper";
    std::uint32_t size = 128, volumeSize = 64;
    std::optional<std::uint32_t> height; // nothing: size x size
    double angle = 0.0, radius = 1.0;
    glm::vec3 background{0.0f}; // FrameOptions::background
    std::optional<double> distance, nearPlane = paperNearPlane();
    std::optional<std::uint32_t> layers;
    render::LayerInit init = render::LayerInit::Clear;
    bool countOverlap = false;
    render::ShadingOptions shading = {};
    bool skipEmpty = false;
    float termination = 0.99f; // early ray termination opacity
    double stepFactor = 1.0;
    render::Improvements improvements = {};
    std::uint32_t maxWindow = 0;  // fused: 0 for the rig's bounding window
    std::optional<Volume> custom; // instead of the built-in `volume`
    render::ClipOptions clip;     // cuts, in the volume's physical frame
    bool surfaces = false;        // frames draw meshes (render/surfaces.hpp)
};

// The scene's volume, TF, rig and the frame at its angle.
struct SceneSetup {
    Volume volume;
    TransferFunction tf;
    stereo::StereoRig rig;
    render::FrameSetup frame;
};
SceneSetup setUp(const Scene& s);

// An opaque block in front of an opaque slab: the right eye sees a strip of the slab that the
// block hides from the left eye (a disocclusion), reachable only by left rays that pass the block.
Volume occluderScene();

// The volume's 16-bit texels rounded to 8 bits (its value range kept): an 8-bit volume, which the
// renderer samples as 8-bit voxel cubes on a CPU device (shaders/volume.glsl), with the features of a
// built-in one.
Volume eightBit(const Volume& volume);

// The pipelines every test of a binary shares (they live as long as context()).
render::PipelineCache& pipelines();

// A renderer with its own VolumeScene.
struct TestRenderer {
    render::VolumeScene scene;
    render::Renderer renderer;
    TestRenderer(const Volume& volume, const TransferFunction& tf, const render::RendererOptions& options)
        : scene(context(), volume, tf), renderer(context(), pipelines(), scene, options) {}
};
// Layers (and fused when `fused`) sized for the setup's rig.
std::unique_ptr<TestRenderer> makeRenderer(const Scene& s, const SceneSetup& setup, bool fused);

// EXPECT_IMAGE_NEAR(actual, expected, tol): every channel within tol. On failure the message names
// file and line and the PNGs written (actual, expected, |difference| scaled to full range).
struct ImageNear {
    const char* file;
    int line;
    ::testing::AssertionResult operator()(const char* actualExpr, const char* expectedExpr,
                                          const char* tolExpr, const ImageRGBA& actual,
                                          const ImageRGBA& expected, double tol) const;
};
#define EXPECT_IMAGE_NEAR(actual, expected, tol)                                                             \
    EXPECT_PRED_FORMAT3((::sc::test::ImageNear{__FILE__, __LINE__}), actual, expected, tol)

} // namespace sc::test
