// Hybrid mode (the default): layers, with the right pixels the composite cannot vouch for ray cast
// for the right eye. Checked against the two-pass right eye and the CPU oracle: the holes the
// paper's early termination leaves are filled, a tolerance below every bound is two-pass, one above
// every bound is the layers mode, the image is deterministic, and shading and skipping keep it.
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "render/cpu_oracle.hpp"
#include "render/renderer.hpp"
#include "scene.hpp"
#include "support.hpp"
#include <cstdlib>
#include <glm/gtc/packing.hpp>
#include <optional>
#include <random>

namespace sc::test {
namespace {

struct HybridFrames {
    ImageRGBA hybrid, layers, reference, oracle;
    std::uint32_t recastPixels = 0;
};

HybridFrames renderHybrid(const Scene& s, bool withOracle = false) {
    SceneSetup setup = setUp(s);
    auto tr = makeRenderer(s, setup, false);
    render::Renderer& r = tr->renderer;
    r.setImprovements(s.improvements);
    HybridFrames f;
    r.render(render::Mode::TwoPass, setup.frame);
    r.render(render::Mode::Layers, setup.frame);
    f.recastPixels = r.render(render::Mode::Hybrid, setup.frame).recastPixels;
    f.hybrid = r.readRight(render::Mode::Hybrid);
    f.layers = r.readRight(render::Mode::Layers);
    f.reference = r.readRight(render::Mode::TwoPass);
    if (withOracle) f.oracle = render::castEyeCpu(setup.frame, 1, setup.volume, setup.tf);
    return f;
}

double holes25(const ImageRGBA& image, const ImageRGBA& reference) {
    return metrics::holes(image, reference).over25;
}

Scene withTolerance(Scene s, float tolerance) {
    s.improvements.recastTolerance = tolerance;
    return s;
}

// Behind the block the paper's rule leaves the right eye a hole where it sees the slab; the left
// rays that stopped at the block mark it, and the composite re-casts those pixels.
TEST_F(GpuTest, HybridFillsTheHolesOfEarlyTermination) {
    Scene s;
    s.custom = occluderScene();
    s.tf = "ct-bone";
    for (double angle : {0.0, 20.0}) {
        s.angle = angle;
        HybridFrames f = renderHybrid(s, true);
        double layersHoles = holes25(f.layers, f.reference), hybridHoles = holes25(f.hybrid, f.reference);
        EXPECT_GT(layersHoles, 0.01) << angle << " deg: the scene must make the layers mode leave holes";
        EXPECT_EQ(hybridHoles, 0.0) << angle << " deg";
        EXPECT_LT(holes25(f.hybrid, f.oracle), 0.002) << angle << " deg, against the CPU oracle";
        EXPECT_GT(f.recastPixels, 0u);
        EXPECT_LT(f.recastPixels, f.reference.pixels.size() / 4) << "only the doubtful pixels are cast";
    }
}

// A tolerance below zero doubts every pixel that any left ray put data in, at its front-most layer:
// each is cast from its start, exactly as the two-pass right eye (same code, same sample grid). The
// pixels no left ray reached stay background: there the right ray can only meet detail finer than
// the left rays' spacing (here at most 0.0034 in 6 pixels).
TEST_F(GpuTest, HybridWithNegativeToleranceIsTwoPass) {
    Scene s = withTolerance(Scene{}, -1.0f);
    s.angle = 40.0;
    HybridFrames f = renderHybrid(s);
    EXPECT_IMAGE_NEAR(f.hybrid, f.reference, 0.004);
    std::uint32_t lit = 0, exact = 0;
    for (std::size_t i = 0; i < f.reference.pixels.size(); ++i) {
        bool isLit = f.reference.pixels[i].a > 0.01f;
        lit += isLit;
        exact += isLit && f.hybrid.pixels[i] == f.reference.pixels[i];
    }
    EXPECT_GT(lit, 100u);
    EXPECT_EQ(exact, lit) << "every lit pixel is cast as two-pass casts it";
    EXPECT_GE(f.recastPixels, lit);
}

// A tolerance of 1 bounds every error: nothing is re-cast and the image is the layers mode's.
TEST_F(GpuTest, HybridWithToleranceOneIsLayers) {
    Scene s = withTolerance(Scene{}, 1.0f);
    s.angle = 40.0;
    HybridFrames f = renderHybrid(s);
    EXPECT_IMAGE_NEAR(f.hybrid, f.layers, 0.0);
    EXPECT_EQ(f.recastPixels, 0u);
}

// The default tolerance on the phantoms: closer to two-pass than layers, no pixel off by > 0.25.
TEST_F(GpuTest, HybridBeatsLayersOnPhantoms) {
    for (const char* volume : {"phantom", "marschner-lobb"})
        for (double angle : {0.0, 63.0, 151.0}) {
            Scene s;
            s.volume = volume;
            s.angle = angle;
            HybridFrames f = renderHybrid(s);
            double dHybrid = metrics::dssim(f.hybrid, f.reference).dssim;
            double dLayers = metrics::dssim(f.layers, f.reference).dssim;
            EXPECT_LE(dHybrid, dLayers) << volume << " at " << angle << " deg";
            EXPECT_LT(dHybrid, 0.005) << volume << " at " << angle << " deg";
            EXPECT_EQ(holes25(f.hybrid, f.reference), 0.0) << volume << " at " << angle << " deg";
        }
}

// The list's order depends on the GPU's scheduling; the image must not.
TEST_F(GpuTest, HybridIsDeterministic) {
    Scene s;
    s.custom = occluderScene();
    s.tf = "ct-bone";
    s.angle = 20.0;
    HybridFrames a = renderHybrid(s), b = renderHybrid(s);
    EXPECT_IMAGE_NEAR(a.hybrid, b.hybrid, 0.0);
    EXPECT_EQ(a.recastPixels, b.recastPixels);
}

// One renderer over several frames: the list, the spans and the rows are reset each frame, so a
// pose rendered after others (in hybrid and layers mode) is the pose rendered first, bit for bit.
TEST_F(GpuTest, HybridFramesDoNotInheritEarlierFrames) {
    Scene s;
    s.custom = occluderScene();
    s.tf = "ct-bone";
    s.angle = 20.0;
    SceneSetup a = setUp(s);
    s.angle = 70.0;
    SceneSetup b = setUp(s);
    auto tr = makeRenderer(s, a, false);
    render::Renderer& r = tr->renderer;
    std::uint32_t first = r.render(render::Mode::Hybrid, a.frame).recastPixels;
    ImageRGBA fresh = r.readRight(render::Mode::Hybrid);
    r.render(render::Mode::Hybrid, b.frame);
    r.render(render::Mode::Layers, b.frame);
    EXPECT_EQ(r.render(render::Mode::Hybrid, a.frame).recastPixels, first);
    EXPECT_IMAGE_NEAR(r.readRight(render::Mode::Hybrid), fresh, 0.0);
}

// Shaded samples and empty-space skipping take the same paths in the re-cast rays.
TEST_F(GpuTest, HybridWithShadingAndSkipping) {
    for (auto model : {render::ShadingModel::Phong, render::ShadingModel::Random})
        for (bool skip : {false, true}) {
            Scene s;
            s.custom = occluderScene();
            s.tf = "ct-bone";
            s.angle = 20.0;
            s.shading = {model, 16};
            s.skipEmpty = skip;
            HybridFrames f = renderHybrid(s);
            EXPECT_EQ(holes25(f.hybrid, f.reference), 0.0)
                << render::shadingModelName(model) << (skip ? " with skipping" : "");
            Scene all = withTolerance(s, -1.0f);
            EXPECT_IMAGE_NEAR(renderHybrid(all).hybrid, f.reference, 0.0);
        }
}

// The casts defer the shading of costly models to a pass the subgroup shares, lanes fetching ahead
// to their next visible sample (shaders/raycast.comp): every mode's image must be the one of the
// casts that shade in step (STEREOCAST_SHADE_IN_STEP), bit for bit: the two-pass eye (the plain
// cast), the layers (the free-running layers cast) and the hybrid frame (the re-cast). The
// Marschner-Lobb ripples under the phantom TF leave most samples transparent and rays of one
// subgroup visible at different samples, which is where the two ways differ. With skipping the
// fetch loops leap over empty cells, past segment ends in the layers cast.
TEST_F(GpuTest, DeferredShadingChangesNothing) {
    using render::ShadingModel;
    auto expectSame = [](Scene s, render::ShadingOptions shading, bool skip) {
        s.shading = shading;
        s.init = render::LayerInit::Spans;
        s.skipEmpty = skip;
        HybridFrames deferred = renderHybrid(s);
        HybridFrames inStep;
        {
            ScopedEnv guard("STEREOCAST_SHADE_IN_STEP", "1");
            inStep = renderHybrid(s);
        }
        std::string name =
            s.volume + ", " + render::shadingModelName(shading.model) + (skip ? " with skipping" : "");
        EXPECT_GT(deferred.recastPixels, 0u) << name << ": the re-cast must run";
        EXPECT_EQ(deferred.recastPixels, inStep.recastPixels) << name;
        EXPECT_IMAGE_NEAR(deferred.reference, inStep.reference, 0.0) << name << ", two-pass";
        EXPECT_IMAGE_NEAR(deferred.layers, inStep.layers, 0.0) << name << ", layers";
        EXPECT_IMAGE_NEAR(deferred.hybrid, inStep.hybrid, 0.0) << name << ", hybrid";
    };
    Scene ripples;
    ripples.volume = "marschner-lobb";
    ripples.angle = 35.0;
    ripples.size = 96;
    // The phantom's rays pass several empty segments in one fetch loop, which the deferred layers
    // cast begins after it (notes-2 §34); Marschner-Lobb's rarely do.
    Scene phantom;
    phantom.volume = "phantom";
    phantom.angle = 40.0;
    phantom.size = 128;
    for (bool skip : {false, true}) {
        for (render::ShadingOptions shading :
             {render::ShadingOptions{ShadingModel::Phong}, render::ShadingOptions{ShadingModel::Shadow},
              render::ShadingOptions{ShadingModel::AmbientOcclusion},
              render::ShadingOptions{ShadingModel::Random, 16}})
            expectSame(ripples, shading, skip);
        for (ShadingModel model : {ShadingModel::Phong, ShadingModel::Shadow})
            expectSame(phantom, render::ShadingOptions{model}, skip);
    }
}

// The casts without skipping pass samples whose values the TF makes exactly transparent without
// the TF lookup (shaders/raycast.comp, passClear): every mode's image must be the one of the casts
// that look every sample up (STEREOCAST_NO_CLEAR_PASS), bit for bit, shaded in step and deferred,
// in every layer initialisation. A range one entry too wide, or a lane passing a visible sample,
// changes them: Marschner-Lobb's ripples take every value of the phantom TF's ramp, and rays of one
// subgroup meet them at different samples.
TEST_F(GpuTest, PassingClearSamplesChangesNothing) {
    using render::ShadingModel;
    if (context().properties().deviceType != vk::PhysicalDeviceType::eCpu)
        GTEST_SKIP() << "the casts pass clear samples on a CPU device only";
    Scene ripples;
    ripples.volume = "marschner-lobb";
    ripples.angle = 35.0;
    ripples.size = 96;
    Scene phantom;
    phantom.angle = 40.0;
    Scene engine = phantom; // an 8-bit volume, sampled as 8-bit voxel cubes on a CPU device
    engine.custom = eightBit(makeBuiltinVolume("phantom", 64));
    engine.tf = "grayscale";
    engine.angle = 200.0;
    struct Case {
        Scene scene;
        render::ShadingOptions shading;
        bool inStep;
        render::LayerInit init;
    };
    std::vector<Case> cases;
    for (const Scene& s : {ripples, phantom, engine}) {
        cases.push_back({s, {}, false, render::LayerInit::Spans});
        cases.push_back({s, {ShadingModel::Phong}, false, render::LayerInit::Spans});
        cases.push_back({s, {ShadingModel::Phong}, true, render::LayerInit::Spans});
    }
    cases.push_back({ripples, {}, false, render::LayerInit::FullWrite});
    cases.push_back({ripples, {}, false, render::LayerInit::Clear});
    cases.push_back({ripples, {ShadingModel::Random, 16}, false, render::LayerInit::Spans});
    cases.push_back({phantom, {ShadingModel::AmbientOcclusion}, false, render::LayerInit::FullWrite});
    for (Case c : cases) {
        c.scene.shading = c.shading;
        c.scene.init = c.init;
        std::string name = c.scene.tf + ", " + render::shadingModelName(c.shading.model) +
                           (c.inStep ? " in step" : "") + ", init " + std::to_string(int(c.init));
        std::optional<ScopedEnv> inStep;
        if (c.inStep) inStep.emplace("STEREOCAST_SHADE_IN_STEP", "1");
        HybridFrames passing = renderHybrid(c.scene);
        HybridFrames lookingUp;
        {
            ScopedEnv guard("STEREOCAST_NO_CLEAR_PASS", "1");
            lookingUp = renderHybrid(c.scene);
        }
        EXPECT_GT(alphaShare(passing.reference, 0.01f), 0.02) << name << ": volume not in view";
        glm::vec2 clear = TransferFunction::load(c.scene.tf).clearRange();
        EXPECT_LE(clear.x, clear.y) << name << ": a TF with transparent entries, so that samples pass";
        EXPECT_EQ(passing.recastPixels, lookingUp.recastPixels) << name;
        EXPECT_IMAGE_NEAR(passing.reference, lookingUp.reference, 0.0) << name << ", two-pass";
        EXPECT_IMAGE_NEAR(passing.layers, lookingUp.layers, 0.0) << name << ", layers";
        EXPECT_IMAGE_NEAR(passing.hybrid, lookingUp.hybrid, 0.0) << name << ", hybrid";
    }
}

// The Vive profile's asymmetric frusta and a guard band: the same guarantees.
TEST_F(GpuTest, HybridInTheViveProfile) {
    Scene s;
    s.hmd = "vive";
    s.custom = occluderScene();
    s.tf = "ct-bone";
    s.angle = 30.0;
    HybridFrames f = renderHybrid(s);
    EXPECT_EQ(holes25(f.hybrid, f.reference), 0.0);
    EXPECT_LT(metrics::dssim(f.hybrid, f.reference).dssim, 0.005);
}

// Every point of the sampled box projects into its eye's rectangle (FrameSetup::eyeRects) with a
// column to spare on each side, which the hybrid composite reads as a neighbour; the left eye's
// guard-band columns included. Far away the rectangles leave most of the image out, so that the
// casts and the composite skip something; with the eye near the box they are the whole image.
TEST(FrameSetup, EyeRectsHoldTheBoxProjection) {
    std::mt19937 random(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (const char* hmd : {"paper", "vive"})
        for (double angle : {0.0, 35.0, 100.0})
            for (std::optional<double> distance : {std::optional<double>(), std::optional<double>(4.0)}) {
                Scene s;
                s.hmd = hmd;
                s.size = 64;
                s.height = 72;
                s.angle = angle;
                s.distance = distance;
                SceneSetup setup = setUp(s);
                const render::FrameSetup& f = setup.frame;
                std::string name = std::string(hmd) + " at " + std::to_string(angle) + " degrees" +
                                   (distance ? ", far" : "");
                for (int eye = 0; eye < 2; ++eye) {
                    glm::ivec4 r = f.eyeRects[eye];
                    const auto& t = setup.rig.tangents(eye);
                    glm::dvec3 lo(f.uniforms.boxMin), hi(f.uniforms.boxMax);
                    for (int n = 0; n < 4000; ++n) {
                        // The corners first, then points inside.
                        glm::dvec3 bits = n < 8 ? glm::dvec3(n & 1, (n >> 1) & 1, (n >> 2) & 1)
                                                : glm::dvec3(unit(random), unit(random), unit(random));
                        glm::dvec3 q = glm::dvec3(f.textureToHead * glm::dvec4(lo + bits * (hi - lo), 1.0)) -
                                       setup.rig.eyePosition(eye);
                        int x = int(std::floor((q.x / q.z - t.left) / (t.right - t.left) * 64.0));
                        int y = int(std::floor((q.y / q.z - t.top) / (t.bottom - t.top) * 72.0));
                        if (y < 0 || y >= 72 || (eye == 1 && (x < 0 || x >= 64))) continue;
                        ASSERT_TRUE(x - 1 >= r.x && x + 1 < r.z && y >= r.y && y < r.w)
                            << name << ", eye " << eye << ": pixel " << x << ", " << y << " outside [" << r.x
                            << ", " << r.z << ") x [" << r.y << ", " << r.w << ")";
                    }
                    double share = double(r.z - r.x) * double(r.w - r.y) / (64.0 * 72.0);
                    if (distance) {
                        EXPECT_LT(share, 0.5) << name << ", eye " << eye;
                    }
                }
            }
    Scene inside;
    inside.distance = 0.5; // the box reaches towards the eye, past the near plane
    inside.size = 64;
    SceneSetup setup = setUp(inside);
    for (int eye = 0; eye < 2; ++eye)
        EXPECT_EQ(setup.frame.eyeRects[eye], glm::ivec4(-(1 << 24), 0, 1 << 24, 64)) << "eye " << eye;
}

// Rays and right pixels outside the box's projection are cleared instead of cast or walked
// (FrameSetup::eyeRects): every image is the one of dispatches over every pixel
// (STEREOCAST_WHOLE_DISPATCH), bit for bit, over a background that is not black, after a frame that
// wrote more, in every mode and layer initialisation, in both profiles (the Vive's asymmetric frusta
// and guard band).
TEST_F(GpuTest, RaysOutsideTheBoxChangeNothing) {
    struct Frames {
        ImageRGBA left, reference, layers, hybrid;
        std::uint32_t recastPixels = 0;
    };
    auto renderAll = [](const Scene& s) {
        SceneSetup setup = setUp(s);
        auto tr = makeRenderer(s, setup, false);
        render::Renderer& r = tr->renderer;
        // First the bar across the view: what its rays wrote outside the next frame's rectangles
        // must not show.
        Scene turned = s;
        turned.angle = 0.0;
        render::FrameSetup wide = setUp(turned).frame;
        for (auto mode : {render::Mode::TwoPass, render::Mode::Layers, render::Mode::Hybrid})
            r.render(mode, wide);
        Frames f;
        r.render(render::Mode::Layers, setup.frame);
        f.left = r.readLeft(); // the layers cast's: the two-pass one comes next
        f.layers = r.readRight(render::Mode::Layers);
        r.render(render::Mode::TwoPass, setup.frame);
        f.reference = r.readRight(render::Mode::TwoPass);
        f.recastPixels = r.render(render::Mode::Hybrid, setup.frame).recastPixels;
        f.hybrid = r.readRight(render::Mode::Hybrid);
        return std::pair(f, setup.frame);
    };
    // A bar, dense to its faces: a ray that meets it writes more than background.
    Volume bar;
    bar.name = "bar";
    bar.dims = glm::uvec3(64, 16, 16);
    bar.texels8.assign(bar.voxelCount(), 160);
    for (const char* hmd : {"paper", "vive"})
        for (render::LayerInit init :
             {render::LayerInit::Spans, render::LayerInit::Clear, render::LayerInit::FullWrite})
            for (auto model : {render::ShadingModel::None, render::ShadingModel::Phong}) {
                Scene s;
                s.custom = bar;
                s.tf = "grayscale";
                s.background = glm::vec3(0.2f, 0.45f, 0.7f);
                s.angle = model == render::ShadingModel::None ? 90.0 : 40.0; // 90: the bar points at the eye
                s.hmd = hmd;
                s.size = 96;
                s.distance = 2.0;
                s.init = init;
                s.shading = {model};
                std::string name = std::string(hmd) + ", init " + std::to_string(int(init)) + ", " +
                                   render::shadingModelName(model);
                auto [parts, frame] = renderAll(s);
                glm::vec3 bg = glm::vec3(frame.uniforms.background);
                EXPECT_EQ(glm::unpackHalf(glm::packHalf(bg)), bg)
                    << name << ": a background exact in float16";
                for (int eye = 0; eye < 2; ++eye) {
                    glm::ivec4 r = frame.eyeRects[eye];
                    EXPECT_LT(double(r.z - r.x) * double(r.w - r.y), 0.5 * 96.0 * 96.0)
                        << name << ", eye " << eye;
                }
                EXPECT_GT(alphaShare(parts.reference, 0.01f), 0.01) << name << ": volume not in view";
                ScopedEnv guard("STEREOCAST_WHOLE_DISPATCH", "1");
                Frames whole = renderAll(s).first;
                EXPECT_EQ(parts.recastPixels, whole.recastPixels) << name;
                EXPECT_IMAGE_NEAR(parts.left, whole.left, 0.0) << name << ", left";
                EXPECT_IMAGE_NEAR(parts.reference, whole.reference, 0.0) << name << ", two-pass";
                EXPECT_IMAGE_NEAR(parts.layers, whole.layers, 0.0) << name << ", layers";
                EXPECT_IMAGE_NEAR(parts.hybrid, whole.hybrid, 0.0) << name << ", hybrid";
            }
}

} // namespace
} // namespace sc::test
