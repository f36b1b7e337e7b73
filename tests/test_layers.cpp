// Re-projection layers (paper §3): quality against the two-pass right eye, disparity against the
// closed form, the layer estimate against the overlap counter, determinism, guard band, and the
// three ways of initialising the layers agreeing bit for bit.
#include "metrics/dssim.hpp"
#include "render/renderer.hpp"
#include "scene.hpp"
#include "support.hpp"
#include <cmath>
#include <cstring>

namespace sc::test {
namespace {

struct Pair {
    ImageRGBA left, right, reference; // reference: two-pass right eye
    ImageRGBA leftTwoPass;
    render::FrameTimes layersTimes;
    std::uint64_t layerBytes = 0;
};

Pair renderPair(const Scene& s) {
    SceneSetup setup = setUp(s);
    auto tr = makeRenderer(s, setup, false);
    render::Renderer& r = tr->renderer;
    Pair p;
    r.render(render::Mode::TwoPass, setup.frame);
    p.leftTwoPass = r.readLeft();
    p.layersTimes = r.render(render::Mode::Layers, setup.frame);
    p.left = r.readLeft();
    p.right = r.readRight(render::Mode::Layers);
    p.reference = r.readRight(render::Mode::TwoPass);
    p.layerBytes = r.layerMemoryBytes();
    return p;
}

class LayersQuality : public GpuTest,
                      public ::testing::WithParamInterface<std::tuple<const char*, double>> {};

TEST_P(LayersQuality, DssimBelowOnePercent) {
    auto [volume, angle] = GetParam();
    Scene s;
    s.volume = volume;
    s.tf = std::string(volume) == "box" ? "grayscale" : "phantom";
    s.angle = angle;
    Pair p = renderPair(s);
    double d = metrics::dssim(p.right, p.reference).dssim;
    EXPECT_LT(d, 0.01) << volume << " at " << angle << " deg";
    // Not trivially zero: the right eye must differ from the left (it is another view).
    EXPECT_GT(metrics::dssim(p.left, p.reference).dssim, d);
}

INSTANTIATE_TEST_SUITE_P(Phantoms, LayersQuality,
                         ::testing::Combine(::testing::Values("phantom", "marschner-lobb", "box"),
                                            ::testing::Values(0.0, 63.0, 151.0)));

// The right eye reuses the left's shaded samples; with shading the result still matches.
TEST_F(GpuTest, ShadedLayersQuality) {
    for (auto model :
         {render::ShadingModel::Phong, render::ShadingModel::Shadow, render::ShadingModel::Random}) {
        Scene s;
        s.angle = 40.0;
        s.shading = {model, 16};
        Pair p = renderPair(s);
        EXPECT_LT(metrics::dssim(p.right, p.reference).dssim, 0.01) << render::shadingModelName(model);
    }
}

TEST_F(GpuTest, ViveProfileQuality) {
    Scene s;
    s.hmd = "vive";
    s.size = 128;
    s.angle = 30.0;
    Pair p = renderPair(s);
    EXPECT_LT(metrics::dssim(p.right, p.reference).dssim, 0.01);
}

// A small dense sphere at depth z appears shifted left in the right eye by k (e / z + c) pixels;
// for the symmetric paper profile that is e w / (2 z tan a). A sphere of radius R off the axis by x
// projects to an ellipse centred at x z / (z^2 - R^2) rather than x / z, so the expected value
// carries that factor (2% here: R = 0.115 m, z >= 0.8 m); the sphere stays 6+ pixels wide so its
// centroid is measured to a fraction of a pixel.
void expectDisparity(const std::string& hmd, double z) {
    Scene s;
    s.volume = "sphere";
    s.tf = "ct-bone";
    s.hmd = hmd;
    s.size = 128;
    s.distance = z;
    Pair p = renderPair(s);
    stereo::HmdProfile prof = stereo::loadHmdProfile(hmd);
    double k = 128.0 / (prof.eyes[0].right - prof.eyes[0].left);
    double c = prof.eyes[1].left - prof.eyes[0].left;
    double R = 0.2 / std::sqrt(3.0); // built-in sphere: 0.2 of the half-box, box diagonal scaled to 2 m
    double expected = k * (0.065 * z / (z * z - R * R) + c);
    if (hmd == "paper") {
        EXPECT_NEAR(k * 0.065 / z, 0.065 * 128 / (2 * z * std::tan(55.0 * M_PI / 180.0)), 1e-9);
    }
    double xl = alphaCentroidX(p.left), xr = alphaCentroidX(p.reference), xs = alphaCentroidX(p.right);
    ASSERT_GT(xl, 0);
    EXPECT_NEAR(xl - xr, expected, 0.5) << "two-pass right eye";
    EXPECT_NEAR(xl - xs, expected, 0.5) << "re-projected right eye";
}

TEST_F(GpuTest, DisparityOfASphereMatchesTheClosedForm) {
    for (double z : {0.8, 1.0, 1.3})
        expectDisparity("paper", z);
}

TEST_F(GpuTest, AsymmetricProfileDisparityIncludesPrincipalShift) {
    for (double z : {0.8, 1.1})
        expectDisparity("vive", z);
}

// With L at the estimate no texel is written by two rays; below it the debug counter sees overlaps,
// so the estimate matters. The box is dense everywhere, and rotated so its diagonal spans the depth.
TEST_F(GpuTest, OverlapCounterValidatesTheEstimate) {
    for (auto init : {render::LayerInit::Clear, render::LayerInit::FullWrite, render::LayerInit::Spans}) {
        Scene s;
        s.volume = "box";
        s.tf = "grayscale";
        s.size = 96;
        s.angle = 45.0;
        s.init = init;
        s.countOverlap = true;
        s.nearPlane = 0.15; // wide disparities: the estimate is about 20 layers at 96^2
        stereo::StereoRig rig(stereo::loadHmdProfile("paper"), [&] {
            stereo::RigOptions o;
            o.width = o.height = 96;
            o.nearPlane = s.nearPlane;
            return o;
        }());
        ASSERT_GE(rig.estimatedLayers(), 10u);
        s.layers = rig.estimatedLayers();
        // The box's front edge touches the near plane: its rays span nearly the whole window.
        s.distance = *s.nearPlane + std::sqrt(2.0 / 3.0) + 1e-3;
        EXPECT_EQ(renderPair(s).layersTimes.overlappingWrites, 0u) << render::layerInitName(init);
        s.layers = rig.estimatedLayers() * 2 / 3;
        EXPECT_GT(renderPair(s).layersTimes.overlappingWrites, 0u) << render::layerInitName(init);
    }
}

// The layers pass casts the same left rays as the two-pass baseline: its left eye is the same image.
TEST_F(GpuTest, LayersLeftEyeEqualsTwoPassLeftEye) {
    Scene s;
    s.angle = 33.0;
    s.shading = {render::ShadingModel::Phong};
    Pair p = renderPair(s);
    EXPECT_EQ(0, std::memcmp(p.left.pixels.data(), p.leftTwoPass.pixels.data(),
                             p.left.pixels.size() * sizeof(glm::vec4)));
}

// Empty-space skipping leaps only over samples of opacity exactly 0: both eyes, both modes, shaded
// or not, the images are bit-identical with and without it.
TEST_F(GpuTest, EmptySpaceSkippingChangesNothing) {
    for (auto shading : {render::ShadingOptions{}, render::ShadingOptions{render::ShadingModel::Shadow}}) {
        Scene s;
        s.angle = 40.0;
        s.shading = shading;
        s.skipEmpty = false;
        Pair off = renderPair(s);
        s.skipEmpty = true;
        Pair on = renderPair(s);
        for (auto [a, b] :
             {std::pair{&off.left, &on.left}, {&off.right, &on.right}, {&off.reference, &on.reference}})
            EXPECT_EQ(0,
                      std::memcmp(a->pixels.data(), b->pixels.data(), a->pixels.size() * sizeof(glm::vec4)))
                << render::shadingModelName(shading.model);
    }
}

TEST_F(GpuTest, BitIdenticalAcrossRuns) {
    Scene s;
    s.angle = 20.0;
    Pair a = renderPair(s), b = renderPair(s);
    ASSERT_EQ(a.right.pixels.size(), b.right.pixels.size());
    EXPECT_EQ(0, std::memcmp(a.right.pixels.data(), b.right.pixels.data(),
                             a.right.pixels.size() * sizeof(glm::vec4)));
    EXPECT_EQ(
        0, std::memcmp(a.left.pixels.data(), b.left.pixels.data(), a.left.pixels.size() * sizeof(glm::vec4)));
    EXPECT_EQ(0, std::memcmp(a.reference.pixels.data(), b.reference.pixels.data(),
                             a.reference.pixels.size() * sizeof(glm::vec4)));
}

TEST_F(GpuTest, LayerInitModesAgreeBitForBit) {
    Scene s;
    s.angle = 75.0;
    s.init = render::LayerInit::Clear;
    Pair clear = renderPair(s);
    for (auto init : {render::LayerInit::FullWrite, render::LayerInit::Spans}) {
        s.init = init;
        Pair other = renderPair(s);
        EXPECT_EQ(0, std::memcmp(clear.right.pixels.data(), other.right.pixels.data(),
                                 clear.right.pixels.size() * sizeof(glm::vec4)))
            << render::layerInitName(init);
    }
}

// The guard band: rays cast beyond the left image's right edge feed the right eye's last columns.
// The volume fills the view, so the right-most columns have content; without the guard band they
// would be empty. They must match the reference as closely as the left-most columns do (oblique
// rays at both edges differ a little more than the interior; the left edge needs no guard band).
TEST_F(GpuTest, GuardBandKeepsTheRightEdge) {
    Scene s;
    s.volume = "box"; // dense to its faces, scaled up around the camera: it fills the view
    s.tf = "grayscale";
    s.radius = 2.0;
    s.distance = 1.2;
    s.size = 96;
    Pair p = renderPair(s);
    const std::uint32_t n = 6, W = p.right.width;
    auto columnsError = [&](std::uint32_t x0, std::uint32_t x1) {
        double err = 0;
        for (std::uint32_t y = 0; y < p.right.height; ++y)
            for (std::uint32_t x = x0; x < x1; ++x) {
                for (int c = 0; c < 3; ++c)
                    err += std::abs(p.right.at(x, y)[c] - p.reference.at(x, y)[c]);
                EXPECT_NEAR(p.right.at(x, y).a, p.reference.at(x, y).a, 0.05)
                    << "column " << x << " row " << y;
            }
        return err / double((x1 - x0) * p.right.height);
    };
    double content = 0;
    for (std::uint32_t y = 0; y < p.right.height; ++y)
        for (std::uint32_t x = W - n; x < W; ++x)
            content += p.reference.at(x, y).a;
    EXPECT_GT(content / double(n * p.right.height), 0.2)
        << "the edge must show the volume for this test to mean anything";
    double right = columnsError(W - n, W), left = columnsError(0, n);
    EXPECT_LE(right, 2.0 * left + 1.0 / 255.0) << "right edge " << right << " vs left edge " << left;
}

TEST_F(GpuTest, LayerMemoryIsTheRealAllocation) {
    Scene s;
    s.size = 64;
    s.layers = 16;
    s.nearPlane = 0.3;
    Pair p = renderPair(s);
    std::uint64_t formula = 64ull * 64 * 16 * 8;
    EXPECT_GE(p.layerBytes, formula);
    EXPECT_LT(double(p.layerBytes), 1.25 * double(formula));
}

// The layer array read back (Renderer::readLayers, one image per layer, as `--dump-layers` writes
// it) blended on the CPU, front to back from each pixel's entry layer (paper §3.3), is the right eye
// the composite wrote. It fails where the read-back and the shaders disagree on where a pixel's
// layers lie.
TEST_F(GpuTest, ReadBackLayersComposeToTheRightEye) {
    for (double angle : {0.0, 40.0}) {
        Scene s; // the phantom, layers cleared: every texel no segment reached reads 0
        s.angle = angle;
        s.size = 100;
        SceneSetup setup = setUp(s);
        auto tr = makeRenderer(s, setup, false);
        render::Renderer& r = tr->renderer;
        r.render(render::Mode::Layers, setup.frame);
        ImageRGBA right = r.readRight(render::Mode::Layers);
        std::vector<ImageRGBA> layers = r.readLayers();
        const auto& u = setup.frame.uniforms;
        int L = int(layers.size());
        ASSERT_EQ(L, u.size.z);
        ASSERT_GT(L, 1);
        std::uint32_t lit = 0, wrong = 0;
        for (std::uint32_t y = 0; y < right.height; ++y)
            for (int c = 0; c < int(right.width); ++c) {
                glm::vec4 acc(0.0f);
                int first = std::min(c - u.window.x, u.window.w - 1),
                    last = std::max(c - u.window.y, u.window.z);
                for (int i = first; i >= last; --i) {
                    glm::vec4 t =
                        layers[std::size_t(((i % L) + L) % L)].pixels[y * right.width + std::uint32_t(c)];
                    acc += (1.0f - acc.a) * t;
                    if (acc.a >= u.march.z) break;
                }
                glm::vec4 want(glm::vec3(acc) + (1.0f - acc.a) * glm::vec3(u.background), acc.a);
                glm::vec4 got = right.pixels[y * right.width + std::uint32_t(c)];
                lit += acc.a > 1e-4f;
                glm::vec4 d = glm::abs(got - want);
                wrong += std::max(std::max(d.r, d.g), std::max(d.b, d.a)) > 2e-3f;
            }
        EXPECT_GT(lit, 200u) << angle << " deg: the phantom must be in view";
        EXPECT_EQ(wrong, 0u) << angle << " deg";
    }
}

} // namespace
} // namespace sc::test
