// Fused workgroups (issue 11, item 3): rows of 8 lanes that follow the device's subgroup size, the
// subgroup size the pipeline requires, the shared-memory fallback where the workgroup cannot be one
// subgroup, every row layout giving the same image, and spans that give a GPU enough workgroups.
// Runs at lavapipe's three subgroup sizes (4, 8, 16 lanes: tests/CMakeLists.txt).
#include "render/renderer.hpp"
#include "scene.hpp"
#include "shaders/fused.h"
#include "support.hpp"
#include <cstdlib>
#include <string>

namespace sc::test {
namespace {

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
class ForcedRows {
  public:
    explicit ForcedRows(unsigned rows) {
        if (rows) setenv("STEREOCAST_FUSED_ROWS", std::to_string(rows).c_str(), 1);
    }
    ~ForcedRows() { unsetenv("STEREOCAST_FUSED_ROWS"); }
    ForcedRows(const ForcedRows&) = delete;
    ForcedRows& operator=(const ForcedRows&) = delete;
};

struct FusedRun {
    ImageRGBA left, right, layersRight;
    render::FusedRing ring;
};

FusedRun renderFused(const Scene& s, unsigned rows) {
    ForcedRows forced(rows);
    SceneSetup setup = setUp(s);
    auto tr = makeRenderer(s, setup, true);
    render::Renderer& r = tr->renderer;
    FusedRun run;
    r.render(render::Mode::Layers, setup.frame);
    run.layersRight = r.readRight(render::Mode::Layers);
    r.setImprovements(s.improvements);
    r.render(render::Mode::Fused, setup.frame);
    run.left = r.readLeft();
    run.right = r.readRight(render::Mode::Fused);
    run.ring = r.fusedWorkgroup();
    return run;
}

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
        FusedRun device = renderFused(s, 0);
        EXPECT_LT(compareImages(device.right, device.layersRight, 0.1).fractionOver, 0.01) << c.name;
        for (unsigned rows : {1u, 2u, 4u, 8u}) {
            FusedRun forced = renderFused(s, rows);
            EXPECT_EQ(forced.ring.rows, rows);
            EXPECT_TRUE(forced.ring.workgroupSync);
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
