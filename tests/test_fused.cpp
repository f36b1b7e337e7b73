// Fused mode (fused.comp): the right eye against the two-pass right eye and the CPU oracle, against
// the layers mode, with and without each improvement; the left eye is the layers mode's; halo spans,
// packed accumulators, determinism, the guard band, disparity, limits and memory; workgroups of
// rows that follow the subgroup size.
#include "metrics/dssim.hpp"
#include "render/cpu_oracle.hpp"
#include "render/renderer.hpp"
#include "scene.hpp"
#include "shaders/fused.h"
#include "support.hpp"
#include <cstdlib>
#include <cstring>
#include <string>

namespace sc::test {
namespace {

struct Frames {
    ImageRGBA left, right, reference, layersLeft, layersRight;
    ImageRGBA oracleLeft, oracleRight; // filled by withOracle
    std::uint32_t sharedBytes = 0, ring = 0, span = 0;
    render::FusedRing workgroup;
    std::uint64_t extraBytes = 0;
};

Frames renderFused(const Scene& s, bool withOracle = false) {
    SceneSetup setup = setUp(s);
    auto tr = makeRenderer(s, setup, true);
    render::Renderer& r = tr->renderer;
    Frames f;
    r.render(render::Mode::TwoPass, setup.frame);
    f.reference = r.readRight(render::Mode::TwoPass);
    r.render(render::Mode::Layers, setup.frame);
    f.layersLeft = r.readLeft();
    f.layersRight = r.readRight(render::Mode::Layers);
    r.setImprovements(s.improvements);
    r.render(render::Mode::Fused, setup.frame);
    f.left = r.readLeft();
    f.right = r.readRight(render::Mode::Fused);
    f.sharedBytes = r.fusedSharedBytes();
    f.ring = r.fusedRing();
    f.workgroup = r.fusedWorkgroup();
    f.span = r.fusedSpanUsed();
    if (withOracle) {
        f.oracleLeft = render::castEyeCpu(setup.frame, 0, setup.volume, setup.tf);
        f.oracleRight = render::castEyeCpu(setup.frame, 1, setup.volume, setup.tf);
    }
    return f;
}

// The subgroup sizes a compute pipeline may require, read from the device itself.
struct DeviceSizes {
    bool control = false;
    std::uint32_t min = 0, max = 0;
};

DeviceSizes deviceSizes() {
    const auto& physical = context().physicalDevice();
    auto props =
        physical
            .getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceSubgroupSizeControlProperties>();
    auto features = physical.getFeatures2<vk::PhysicalDeviceFeatures2, vk::PhysicalDeviceVulkan13Features>();
    const auto& p = props.get<vk::PhysicalDeviceSubgroupSizeControlProperties>();
    bool control = features.get<vk::PhysicalDeviceVulkan13Features>().subgroupSizeControl &&
                   bool(p.requiredSubgroupSizeStages & vk::ShaderStageFlagBits::eCompute);
    return {control, p.minSubgroupSize, p.maxSubgroupSize};
}

// STEREOCAST_FUSED_ROWS for the renderers built in one scope (0: unset, the device decides).
struct ForcedRows : ScopedEnv {
    explicit ForcedRows(unsigned rows)
        : ScopedEnv("STEREOCAST_FUSED_ROWS", rows ? std::to_string(rows) : "") {}
};

Frames renderForcedRows(const Scene& s, unsigned rows) {
    ForcedRows forced(rows);
    return renderFused(s);
}

double dssim(const ImageRGBA& a, const ImageRGBA& b) {
    return metrics::dssim(a, b).dssim;
}

// Every fused test runs at lavapipe's three subgroup sizes (tests/CMakeLists.txt): at 8 and 16 lanes
// the workgroup is one subgroup, at 4 it takes the shared-memory collectives (fused.h).
using FusedTest = GpuTest;

TEST_F(GpuTest, NarrowSubgroupsTakeTheWorkgroupCollectives) {
    Scene s;
    s.size = 64;
    SceneSetup setup = setUp(s);
    auto tr = makeRenderer(s, setup, true);
    EXPECT_EQ(render::fusedRingFor(context(), 40).workgroupSync, subgroupSize() < FUSED_WG_X);
    EXPECT_EQ(tr->renderer.fusedWorkgroup().workgroupSync, subgroupSize() < FUSED_WG_X);
    tr->renderer.render(render::Mode::Fused, setup.frame);
    tr->renderer.render(render::Mode::Layers, setup.frame);
    EXPECT_LT(
        dssim(tr->renderer.readRight(render::Mode::Fused), tr->renderer.readRight(render::Mode::Layers)),
        0.002);
}

render::Improvements with(bool stereoErt, bool subpixel) {
    render::Improvements im;
    im.stereoErt = stereoErt;
    im.subpixel = subpixel;
    return im;
}

class FusedQuality : public FusedTest,
                     public ::testing::WithParamInterface<std::tuple<const char*, double, bool, bool>> {};

// The synthesized right eye stays within 1% DSSIM of the two-pass right eye for every switch, and
// close to the layers mode's.
TEST_P(FusedQuality, CloseToTwoPassAndToLayers) {
    auto [volume, angle, stereoErt, subpixel] = GetParam();
    Scene s;
    s.volume = volume;
    s.tf = std::string(volume) == "box" ? "grayscale" : "phantom";
    s.angle = angle;
    s.improvements = with(stereoErt, subpixel);
    Frames f = renderFused(s);
    double toReference = dssim(f.right, f.reference);
    EXPECT_LT(toReference, 0.01);
    // Whole-pixel segments are the layers mode's (fp32 accumulators instead of fp16 layers); sub-pixel
    // resampling moves edges by up to half a pixel.
    EXPECT_LT(dssim(f.right, f.layersRight), subpixel ? 0.015 : 0.002);
    EXPECT_GT(dssim(f.left, f.reference), toReference) << "the right eye must be another view";
}

INSTANTIATE_TEST_SUITE_P(Phantoms, FusedQuality,
                         ::testing::Combine(::testing::Values("phantom", "marschner-lobb", "box"),
                                            ::testing::Values(0.0, 151.0), ::testing::Bool(),
                                            ::testing::Bool()));

// Against the CPU oracle's right eye (an independent ray cast of the right view).
TEST_F(FusedTest, FusedRightEyeMatchesTheCpuOracle) {
    for (bool subpixel : {false, true}) {
        Scene s;
        s.size = 96;
        s.angle = 70.0;
        s.improvements = with(true, subpixel);
        Frames f = renderFused(s, true);
        EXPECT_LT(dssim(f.right, f.oracleRight), 0.01) << "subpixel " << subpixel;
    }
}

// Fused mode casts the left rays exactly as the layers mode does (same tiles, same samples, same
// termination): the left eyes are the same image. Sub-pixel chunks have their own depth grid.
TEST_F(FusedTest, FusedLeftEyeEqualsLayersLeftEye) {
    for (bool stereoErt : {false, true}) {
        Scene s;
        s.angle = 33.0;
        s.shading = {render::ShadingModel::Phong};
        s.improvements = with(stereoErt, false);
        Frames f = renderFused(s);
        EXPECT_IMAGE_NEAR(f.left, f.layersLeft, 0.0) << "stereo ERT " << stereoErt;
    }
}

// Heavy shading (random directions, up to the most directions) leaves the left eye as the layers
// mode's and the CPU oracle's.
TEST_F(FusedTest, FusedShadedLeftEyeMatchesLayersAndOracle) {
    for (std::uint32_t samples : {16u, 60u, 64u}) {
        Scene s;
        s.size = 96;
        s.nearPlane = std::nullopt; // eq. 9 for L = 32 at 96 columns: a wide window
        s.volumeSize = 128;
        s.shading = {render::ShadingModel::Random, samples};
        Frames f = renderFused(s, true);
        EXPECT_IMAGE_NEAR(f.left, f.layersLeft, 0.0) << samples;
        ImageDiff d = compareImages(f.left, f.oracleLeft, 1.0 / 255.0);
        EXPECT_LT(d.maxAbs, 0.05) << samples;
        ImageDiff l = compareImages(f.layersLeft, f.oracleLeft, 1.0 / 255.0);
        EXPECT_LT(l.maxAbs, 0.05) << samples << " (layers)";
        EXPECT_LT(dssim(f.right, f.reference), 0.01) << samples;
    }
}

// Sub-pixel re-projection resamples each right pixel at its centre: on the phantom's thin shells it
// must come closer to the two-pass right eye than whole-pixel segments do.
TEST_F(FusedTest, SubpixelIsCloserToTwoPass) {
    for (double angle : {0.0, 30.0, 120.0}) {
        Scene s;
        s.angle = angle;
        s.improvements = with(true, false);
        Frames whole = renderFused(s);
        s.improvements = with(true, true);
        Frames sub = renderFused(s);
        double dWhole = dssim(whole.right, whole.reference), dSub = dssim(sub.right, sub.reference);
        EXPECT_LT(dSub, dWhole) << angle << " deg: sub-pixel " << dSub << " whole-pixel " << dWhole;
    }
}

// Stereo-aware termination keeps the rays that still feed unsaturated right pixels going: behind the
// block, the paper's rule leaves a hole where the right eye sees the slab; stereo-aware ERT fills it.
TEST_F(FusedTest, StereoAwareTerminationFillsHoles) {
    Scene s;
    s.custom = occluderScene();
    s.tf = "ct-bone";
    s.improvements = with(false, false);
    Frames paper = renderFused(s);
    s.improvements = with(true, false);
    Frames aware = renderFused(s);
    double dPaper = dssim(paper.right, paper.reference), dAware = dssim(aware.right, aware.reference);
    EXPECT_LT(dAware, 0.5 * dPaper) << "stereo-aware " << dAware << " paper " << dPaper;
    // Without stereo-aware termination fused mode follows the layers mode's rule.
    EXPECT_LT(dssim(paper.right, paper.layersRight), 0.001);
}

// Spans of right columns per workgroup with halo rays: the paper's termination rule makes halo rays
// behave as in whole rows, so the image is the same bit for bit, sub-pixel too (its chunks of 7 stay
// on the whole row's grid: before, a span's chunks began at its own last ray, and their depth grids
// moved with the span); with stereo ERT a halo segment may stop once its right pixel is opaque, a
// change below visibility.
TEST_F(FusedTest, HaloSpansMatchWholeRows) {
    Scene s;
    s.angle = 50.0;
    for (bool subpixel : {false, true}) {
        s.improvements = with(false, subpixel);
        Frames rows = renderFused(s);
        for (std::uint32_t span : {16u, 40u}) {
            s.improvements.fusedSpan = span;
            Frames spans = renderFused(s);
            EXPECT_IMAGE_NEAR(rows.right, spans.right, 0.0) << "span " << span << ", sub-pixel " << subpixel;
            EXPECT_IMAGE_NEAR(rows.left, spans.left, 0.0) << "span " << span << ", sub-pixel " << subpixel;
        }
    }
    s.improvements = with(true, false);
    Frames awareRows = renderFused(s);
    s.improvements.fusedSpan = 24;
    EXPECT_LT(dssim(awareRows.right, renderFused(s).right), 0.001);
}

// Review defect (issue 11): a chunk's write-out bound rose past the span's right end, so columns of
// the neighbouring span (stale, unzeroed ring slots) or past the image edge were written. Spans of 36
// columns over the Vive window, and llvmpipe's automatic span over a 3001-column row.
TEST_F(FusedTest, SpansWriteOnlyTheirOwnColumns) {
    struct Case {
        std::uint32_t width, span;
        double angle;
    };
    for (Case c : {Case{256, 36, 0.0}, Case{3001, 0, 33.0}}) {
        Scene s;
        s.hmd = "vive";
        s.nearPlane.reset();
        s.size = c.width;
        s.height = 9;
        s.volumeSize = 0; // the built-in's own size, as stereocast-render uses it
        s.angle = c.angle;
        s.improvements = with(false, false);
        Frames rows = renderFused(s);
        s.improvements.fusedSpan =
            c.span ? c.span : c.width; // 0 width: llvmpipe lowers it to fit its loop limit
        Frames spans = renderFused(s);
        EXPECT_IMAGE_NEAR(spans.right, rows.right, 0.0) << c.width << " columns, span " << spans.span;
        EXPECT_IMAGE_NEAR(spans.right, spans.layersRight, 0.02) << c.width << " columns, span " << spans.span;
        s.improvements = with(true, false);
        s.improvements.fusedSpan = c.span;
        Frames aware = renderFused(s);
        EXPECT_IMAGE_NEAR(aware.right, aware.layersRight, 0.1) << c.width << " columns, stereo ERT";
    }
}

// Review defect (issue 11): without early termination (--termination 1) a left ray's accumulated
// opacity reaches 1, and the layers mode's segment (acc - before) / (1 - before.a) lost its digits:
// layers and fused (which accumulates segments directly) differed by 0.014.
TEST_F(FusedTest, NoTerminationKeepsSegmentsExact) {
    for (const char* volume : {"phantom", "marschner-lobb", "box", "sphere"}) {
        Scene s;
        s.volume = volume;
        s.size = 96;
        s.angle = 20.0;
        s.termination = 1.0f;
        s.stepFactor = 0.25;
        s.hmd = "vive";
        s.nearPlane.reset();
        s.volumeSize = 0;
        s.improvements = with(false, false);
        Frames f = renderFused(s);
        EXPECT_IMAGE_NEAR(f.layersRight, f.right, 0.0015) << volume; // half-float rounding of the layers
    }
}

// A window too wide for float accumulators in shared memory switches to packed halves; past that the
// renderer stops with a device-limit error naming the limit.
TEST_F(FusedTest, SharedMemoryLimitPicksTheSlotFormat) {
    std::uint32_t limit = context().limits().maxComputeSharedMemorySize;
    Scene s;
    s.size = 64;
    s.angle = 20.0;
    Frames floats = renderFused(s);
    // Rows of 8 lanes, each with its ring (FusedWorkgroup.RowsFollowTheSubgroupSize checks the rows).
    std::uint32_t rows = floats.workgroup.rows;
    EXPECT_EQ(floats.sharedBytes,
              rows * (floats.ring * 16u + FUSED_WG_X * FUSED_COLLECTIVE_BYTES_PER_INVOCATION));
    s.maxWindow = limit / 16 - 32; // ring = limit / 16 slots: floats do not fit beside the collectives
    Frames halves = renderFused(s);
    // Even one row of floats does not fit: one row of halves.
    EXPECT_EQ(halves.workgroup.rows, 1u);
    EXPECT_EQ(halves.sharedBytes, halves.ring * 8u + FUSED_WG_X * FUSED_COLLECTIVE_BYTES_PER_INVOCATION);
    EXPECT_LE(halves.sharedBytes, limit);
    EXPECT_LT(dssim(halves.right, floats.right), 0.001);
    s.maxWindow = limit; // ring = 2 * limit slots of 8 bytes: too big
    expectError(ErrorKind::DeviceLimit, [&] { renderFused(s); }, {"maxComputeSharedMemorySize"});
}

// llvmpipe ends an invocation's loops after 65535 iterations in all. Fused invocations march many
// rays, so long rays split rows into spans (and the image stays the layers mode's); rays too long
// even for one ray per invocation are refused instead of rendered wrong.
TEST_F(FusedTest, LoopLimitSplitsRowsOrRefuses) {
    if (context().driverId() != vk::DriverId::eMesaLlvmpipe) GTEST_SKIP() << "llvmpipe's limit";
    Scene s;
    s.size = 128;
    s.volumeSize = 128;
    s.angle = 30.0;
    s.stepFactor = 0.25; // 4x the samples
    Frames f = renderFused(s);
    EXPECT_LT(f.span, 128u) << "whole rows would exceed the loop limit";
    EXPECT_IMAGE_NEAR(f.left, f.layersLeft, 0.0);
    EXPECT_LT(dssim(f.right, f.layersRight), 0.002);
    s.stepFactor = 0.005;
    expectError(ErrorKind::DeviceLimit, [&] { renderFused(s); }, {"65535"});
}

TEST_F(FusedTest, FusedBitIdenticalAcrossRuns) {
    for (bool subpixel : {false, true}) {
        Scene s;
        s.angle = 20.0;
        s.improvements = with(true, subpixel);
        Frames a = renderFused(s), b = renderFused(s);
        EXPECT_IMAGE_NEAR(a.right, b.right, 0.0) << subpixel;
        EXPECT_IMAGE_NEAR(a.left, b.left, 0.0) << subpixel;
    }
}

// Empty-space skipping stays exact in fused mode; with sub-pixel re-projection it is refused.
TEST_F(FusedTest, FusedSkippingChangesNothing) {
    Scene s;
    s.angle = 40.0;
    Frames off = renderFused(s);
    s.skipEmpty = true;
    Frames on = renderFused(s);
    EXPECT_IMAGE_NEAR(off.right, on.right, 0.0);
    EXPECT_IMAGE_NEAR(off.left, on.left, 0.0);
    s.improvements.subpixel = true;
    expectInputError([&] { renderFused(s); }, {"sub-pixel", "skipping"});
}

// Disparity: a small dense sphere at depth z moves left by k e / z pixels in the right eye.
TEST_F(FusedTest, FusedDisparityMatchesTheClosedForm) {
    for (bool subpixel : {false, true})
        for (double z : {0.8, 1.3}) {
            Scene s;
            s.volume = "sphere";
            s.tf = "ct-bone";
            s.distance = z;
            s.improvements = with(true, subpixel);
            Frames f = renderFused(s);
            double R = 0.2 / std::sqrt(3.0);
            double expected = 128.0 / (2 * std::tan(55.0 * M_PI / 180.0)) * 0.065 * z / (z * z - R * R);
            EXPECT_NEAR(alphaCentroidX(f.left) - alphaCentroidX(f.right), expected, 0.5)
                << z << " " << subpixel;
        }
}

// The right-most columns come from guard-band rays beyond the left image (as in layers mode).
TEST_F(FusedTest, FusedGuardBandKeepsTheRightEdge) {
    for (bool subpixel : {false, true}) {
        Scene s;
        s.volume = "box";
        s.tf = "grayscale";
        s.radius = 2.0;
        s.distance = 1.2;
        s.size = 96;
        s.improvements = with(true, subpixel);
        Frames f = renderFused(s);
        const std::uint32_t n = 6, W = f.right.width;
        auto columnsError = [&](std::uint32_t x0, std::uint32_t x1) {
            double err = 0;
            for (std::uint32_t y = 0; y < f.right.height; ++y)
                for (std::uint32_t x = x0; x < x1; ++x)
                    for (int c = 0; c < 4; ++c)
                        err += std::abs(f.right.at(x, y)[c] - f.reference.at(x, y)[c]);
            return err / double((x1 - x0) * f.right.height);
        };
        double right = columnsError(W - n, W), left = columnsError(0, n);
        EXPECT_LE(right, 2.0 * left + 1.0 / 255.0) << "subpixel " << subpixel;
    }
}

// Fused workgroups (issue 11, item 3): rows of 8 lanes that follow the device's subgroup size, the
// subgroup size the pipeline requires, the shared-memory fallback where the workgroup cannot be one
// subgroup, every row layout giving the same image, and spans that give a GPU enough workgroups.
using FusedWorkgroup = GpuTest;

// Rows follow the widest subgroup (up to 64 lanes) the pipeline can require; the workgroup is then
// one subgroup and needs no shared-memory collectives. Where no size of 8 or more can be required
// (lavapipe at 4 lanes) it is one row that synchronises through shared memory.
TEST_F(FusedWorkgroup, RowsFollowTheSubgroupSize) {
    DeviceSizes sizes = deviceSizes();
    std::uint32_t widest = 0;
    for (std::uint32_t lanes : {64u, 32u, 16u, 8u})
        if (!widest && sizes.control && lanes >= sizes.min && lanes <= sizes.max) widest = lanes;
    render::FusedRing ring = render::fusedRingFor(context(), 40);
    if (widest) {
        EXPECT_EQ(ring.rows, widest / FUSED_WG_X);
        EXPECT_EQ(ring.subgroups.size, widest);
        EXPECT_TRUE(ring.subgroups.fullSubgroups);
        EXPECT_FALSE(ring.workgroupSync);
    } else {
        EXPECT_EQ(ring.rows, 1u);
        EXPECT_EQ(ring.subgroups.size, 0u);
        EXPECT_TRUE(ring.workgroupSync);
    }
    if (context().driverId() == vk::DriverId::eMesaLlvmpipe) {
        // lavapipe: one size per LP_NATIVE_VECTOR_WIDTH (4, 8 or 16 lanes).
        EXPECT_EQ(ring.rows, std::max(subgroupSize() / FUSED_WG_X, 1u));
        EXPECT_EQ(ring.workgroupSync, subgroupSize() < FUSED_WG_X);
    }
    EXPECT_EQ(ring.bytes(),
              ring.rows * ring.slots * 16u + ring.invocations() * FUSED_COLLECTIVE_BYTES_PER_INVOCATION);
}

// Each row of a workgroup has its own ring and the rows march in step, so 1, 2, 4 or 8 rows per
// workgroup (through shared memory, as a 16-, 32- or 64-lane GPU would take them as one subgroup)
// give the device's own layout's image bit for bit: plain, sub-pixel, skipping and halo spans, at a
// height no row count divides.
TEST_F(FusedWorkgroup, EveryRowLayoutGivesTheSameImage) {
    struct Case {
        const char* name;
        bool subpixel, skip;
        std::uint32_t span;
    };
    for (Case c : {Case{"plain", false, false, 0}, Case{"sub-pixel", true, false, 0},
                   Case{"skipping, spans of 24", false, true, 24}}) {
        Scene s;
        s.size = 96;
        s.height = 61;
        s.angle = 35.0;
        s.skipEmpty = c.skip;
        s.improvements.subpixel = c.subpixel;
        s.improvements.fusedSpan = c.span;
        Frames device = renderFused(s);
        EXPECT_LT(compareImages(device.right, device.layersRight, 0.1).fractionOver, 0.01) << c.name;
        for (unsigned rows : {1u, 2u, 4u, 8u}) {
            Frames forced = renderForcedRows(s, rows);
            EXPECT_EQ(forced.workgroup.rows, rows);
            EXPECT_TRUE(forced.workgroup.workgroupSync);
            EXPECT_IMAGE_NEAR(forced.right, device.right, 0.0) << c.name << ", " << rows << " rows";
            EXPECT_IMAGE_NEAR(forced.left, device.left, 0.0) << c.name << ", " << rows << " rows";
        }
    }
}

// More rows than the shared memory holds: the rows halve before the accumulators become packed
// halves, and a bad STEREOCAST_FUSED_ROWS is an input error naming it.
TEST_F(FusedWorkgroup, SharedMemoryLimitsTheRows) {
    std::uint32_t limit = context().limits().maxComputeSharedMemorySize;
    {
        ForcedRows forced(FUSED_MAX_ROWS);
        // 8 rows of floats for a window of limit / 64 slots do not fit; 2 rows do.
        render::FusedRing ring = render::fusedRingFor(context(), limit / 64 - 2 * FUSED_WG_X);
        EXPECT_EQ(ring.slots, limit / 64);
        EXPECT_LT(ring.rows, unsigned(FUSED_MAX_ROWS));
        EXPECT_FALSE(ring.halfSlots);
        EXPECT_LE(ring.bytes(), limit);
        render::FusedRing twice = ring;
        twice.rows *= 2;
        EXPECT_GT(twice.bytes(), limit) << "the rows halved one step too far";
    }
    ForcedRows bad(3);
    expectError(ErrorKind::Input, [&] { render::fusedRingFor(context(), 40); }, {"STEREOCAST_FUSED_ROWS=3"});
}

// The GPU span: the widest that puts kFusedTargetInvocations in flight, never under 4 windows nor
// over the row; by hand from the rule.
TEST(FusedOccupancy, SpansGiveAGpuEnoughWorkgroups) {
    // Vive, 1080 x 1200, 4 rows (a 32-lane GPU): 300 row groups of 32 = 9600 invocations per span
    // column; 65536 / 9600 -> 7 spans of 155 columns, raised to 4 windows of 40.
    EXPECT_EQ(render::fusedOccupancySpan(1080, 1200, 4, 40), 160u);
    // 8 rows (64 lanes), window 30: 150 x 64 = 9600 again; 7 spans of 155 stay (4 x 30 = 120).
    EXPECT_EQ(render::fusedOccupancySpan(1080, 1200, 8, 30), 155u);
    // A small image cannot reach the target: spans of 4 windows.
    EXPECT_EQ(render::fusedOccupancySpan(128, 128, 2, 10), 40u);
    // A window wider than a quarter of the row: whole rows.
    EXPECT_EQ(render::fusedOccupancySpan(100, 64, 1, 40), 100u);
    // A tall image fills the GPU with whole rows: 8192 rows x 8 lanes = 65536.
    EXPECT_EQ(render::fusedOccupancySpan(512, 8192, 1, 10), 512u);
}

} // namespace
} // namespace sc::test
