// Fused mode against llvmpipe's loop limit: gallivm ends all the loops of an invocation, silently,
// after 65535 passes in all, and a fused invocation marches many rays. fused.comp counts its passes
// as the limiter does (docs/notes.md §20); these tests hold that count against the limiter itself,
// and check that a frame past the budget is cast again with narrower spans, from its own count, and
// comes out as if there were no limit.
#include "metrics/dssim.hpp"
#include "render/renderer.hpp"
#include "scene.hpp"
#include "shaders/frame.h"
#include "support.hpp"
#include <cstdlib>
#include <fstream>
#include <string>

namespace sc::test {
namespace {

using FusedLoopsTest = GpuTest;

bool llvmpipe() {
    return context().driverId() == vk::DriverId::eMesaLlvmpipe;
}

// STEREOCAST_FUSED_UNBOUNDED for one scope: spans as requested, no second cast.
struct Unbounded : ScopedEnv {
    Unbounded() : ScopedEnv("STEREOCAST_FUSED_UNBOUNDED", "1") {}
};

struct LoopCase {
    const char* name;
    render::ShadingModel model;
    std::uint32_t samples = 0; // random directions: extra samples per sample
    bool skip = false, subpixel = false;
    std::uint32_t width = 512; // whole rows of it well past the limit
};

// A faint TF (opacity 0.01 everywhere): no ray terminates early and every sample is shaded, so the
// probe loops' passes dominate and a whole row of rays is far past the limit.
Scene loopScene(const LoopCase& c, std::uint32_t width) {
    static const std::filesystem::path tf = [] {
        auto p = tempDir("fused-loops") / "faint.json";
        std::ofstream(p) << R"({"name": "faint", "points": [{"value": 0, "color": [1, 1, 1], "alpha": 0.01},
                                  {"value": 1, "color": [1, 1, 1], "alpha": 0.01}]})";
        return p;
    }();
    Scene s;
    s.volume = "box";
    s.tf = tf.string();
    s.size = width;
    s.height = 16;
    s.shading.model = c.model;
    s.shading.samples = c.samples;
    s.skipEmpty = c.skip;
    s.improvements.subpixel = c.subpixel;
    s.stepFactor = 0.5;
    return s;
}

const LoopCase kCases[] = {
    {"random 64", render::ShadingModel::Random, 64, false, false, 320},
    {"shadow", render::ShadingModel::Shadow},
    {"ao", render::ShadingModel::AmbientOcclusion},
    {"random 16, skipping", render::ShadingModel::Random, 16, true, false, 768},
    {"random 16, sub-pixel", render::ShadingModel::Random, 16, false, true, 768},
};

// A loop case's scene, a renderer for it and the two-pass eyes it is held against.
struct LoopRun {
    Scene scene;
    SceneSetup setup;
    std::unique_ptr<TestRenderer> tr;
    ImageRGBA left, right;
    explicit LoopRun(const LoopCase& c) : scene(loopScene(c, c.width)), setup(setUp(scene)) {
        tr = makeRenderer(scene, setup, true);
        tr->renderer.render(render::Mode::TwoPass, setup.frame);
        left = tr->renderer.readLeft();
        right = tr->renderer.readRight(render::Mode::TwoPass);
    }
};

// The count must bound the limiter: wherever llvmpipe cut a ray short (a left pixel differs from the
// two-pass left eye), the shader counted past 65535. The spans sweep from far below the limit to
// whole rows far past it, so both kinds of frame occur. Before each fused frame the left image holds
// another view, so that the pixels of chunks a cut invocation never reached show as wrong too; the
// right eye of an intact frame stays as close to two-pass as the method allows.
TEST_F(FusedLoopsTest, CountBoundsLlvmpipesLoopLimiter) {
    if (!llvmpipe()) GTEST_SKIP() << "llvmpipe's loop limit";
    Unbounded unbounded;
    for (const LoopCase& c : kCases) {
        LoopRun run(c);
        const Scene& s = run.scene;
        render::Renderer& r = run.tr->renderer;
        Scene other = s; // cheap: unshaded, coarse
        other.angle = 45.0;
        other.shading = {};
        other.stepFactor = 2.0;
        SceneSetup otherSetup = setUp(other);
        int cut = 0, whole = 0;
        for (std::uint32_t span : {8u, 32u, 96u, c.width / 2, c.width}) {
            render::Improvements im = s.improvements;
            im.fusedSpan = span;
            r.setImprovements(im);
            r.render(render::Mode::TwoPass, otherSetup.frame); // the left image: another view
            render::FrameTimes t = r.render(render::Mode::Fused, run.setup.frame);
            double diff = compareImages(r.readLeft(), run.left, 0.01).maxAbs;
            bool wasCut = diff > 0.01; // sub-pixel chunks take other depth grids: within 0.005
            (wasCut ? cut : whole)++;
            if (wasCut)
                EXPECT_GT(t.fusedInvocationPasses, std::uint32_t(SC_LOOP_LIMIT))
                    << c.name << ", span " << span << ": rays cut short (left eye off by " << diff
                    << ") where the shader counted fewer passes than llvmpipe's limit";
            else {
                EXPECT_LE(diff, c.subpixel ? 0.005 : 0.0) << c.name << ", span " << span;
                EXPECT_LT(metrics::dssim(r.readRight(render::Mode::Fused), run.right).dssim, 0.002)
                    << c.name << ", span " << span;
            }
            EXPECT_EQ(t.fusedRetries, 0u) << "unbounded: no second cast";
        }
        EXPECT_GT(cut, 0) << c.name << ": no span reached the limit; the test shows nothing";
        EXPECT_GT(whole, 0) << c.name << ": every span was cut";
    }
}

// Bounded (the product): the first frame of a pipeline guesses its span without probe counts, runs
// past the budget, and is cast again; the next frame takes its span from that count at once. Both
// give the left eye that two-pass casts and a right eye as close to two-pass as whole rows give.
TEST_F(FusedLoopsTest, FramePastTheBudgetIsCastAgainWithNarrowerSpans) {
    if (!llvmpipe()) GTEST_SKIP() << "llvmpipe's loop limit";
    for (const LoopCase& c : {kCases[0], kCases[4]}) {
        LoopRun run(c);
        render::Renderer& r = run.tr->renderer;
        const SceneSetup& setup = run.setup;
        const ImageRGBA &left = run.left, &right = run.right;
        double leftTolerance = c.subpixel ? 0.005 : 0.0; // sub-pixel chunks: other depth grids
        r.setImprovements(run.scene.improvements);
        render::FrameTimes first = r.render(render::Mode::Fused, setup.frame);
        EXPECT_GE(first.fusedRetries, 1u) << c.name;
        EXPECT_LT(r.fusedSpanUsed(), c.width) << c.name;
        EXPECT_IMAGE_NEAR(r.readLeft(), left, leftTolerance);
        EXPECT_LT(metrics::dssim(r.readRight(render::Mode::Fused), right).dssim, 0.002) << c.name;
        render::FrameTimes next = r.render(render::Mode::Fused, setup.frame);
        EXPECT_EQ(next.fusedRetries, 0u) << c.name << ": the measured count sizes the next frame";
        EXPECT_IMAGE_NEAR(r.readLeft(), left, leftTolerance);
    }
}

// Unshaded frames take the span of their worst case (fine steps make it narrower than the row): it
// holds, so they need no count and no second cast, and the left eye is two-pass's.
TEST_F(FusedLoopsTest, UnshadedWorstCaseHoldsWhereItBinds) {
    if (!llvmpipe()) GTEST_SKIP() << "llvmpipe's loop limit";
    Scene s;
    s.size = 128;
    s.volumeSize = 128;
    s.angle = 30.0;
    s.stepFactor = 0.25;
    SceneSetup setup = setUp(s);
    auto tr = makeRenderer(s, setup, true);
    tr->renderer.render(render::Mode::TwoPass, setup.frame);
    ImageRGBA left = tr->renderer.readLeft();
    render::FrameTimes t = tr->renderer.render(render::Mode::Fused, setup.frame);
    EXPECT_LT(tr->renderer.fusedSpanUsed(), 128u) << "the worst case binds here";
    EXPECT_EQ(t.fusedRetries, 0u);
    EXPECT_IMAGE_NEAR(tr->renderer.readLeft(), left, 0.0);
}

} // namespace
} // namespace sc::test
