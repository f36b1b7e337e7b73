// GPU ray caster against the CPU oracle (render/cpu_oracle.cpp), which evaluates the same integral
// with exact trilinear interpolation in plain C++.
//
// Tolerance: the GPU image is stored as RGBA16F (half precision: 2^-11 relative), its float
// arithmetic may contract to FMA, and a sample exactly at a box face can fall on either side of it.
// Measured on lavapipe: max 0.0005, mean < 1e-4. Stated bounds: mean absolute difference < 5e-4,
// at most 0.2% of pixels differ by more than 1/255 in any channel, none by more than 0.05.
#include "render/cpu_oracle.hpp"
#include "render/renderer.hpp"
#include "render/volume_scene.hpp"
#include "scene.hpp"
#include "support.hpp"
#include <cstdlib>
#include <fstream>

namespace sc::test {
namespace {

constexpr double kMeanTolerance = 5e-4;
constexpr double kPixelTolerance = 1.0 / 255.0;
constexpr double kFractionTolerance = 0.002;
constexpr double kMaxTolerance = 0.05;

struct OracleCase {
    std::string volume;
    std::string tf;
    double angle;
    std::optional<double> distance; // volume centre depth; nullopt: sphere touching the near plane
    std::uint32_t size;
    render::ShadingOptions shading = {};
    std::string tfJson = {};      // when set, the TF itself (and `tf` names it)
    std::uint32_t volumeSize = 0; // the built-in's grid (0: its own; the phantom 64)
    bool eightBit = false;        // the built-in rounded to 8 bits: sampled as 8-bit voxel cubes
};

void PrintTo(const OracleCase& c, std::ostream* os) {
    *os << c.volume << "/" << c.tf << "/" << c.angle << "deg/"
        << (c.distance ? std::to_string(*c.distance) : "touch") << "/"
        << render::shadingModelName(c.shading.model) << c.shading.samples
        << (c.eightBit ? "/8-bit" + std::to_string(c.volumeSize) : "");
}

struct Rendered {
    ImageRGBA gpuLeft, gpuRight, cpuLeft, cpuRight;
};

// An 8-bit slab under the top face of a volume: slices 20-22 dense, the top slice 23 empty, the rest
// faint. Phong's gradient and the probes fetch past the top face, where clamp-to-edge gives the
// empty top slice (in the packed layout, the top texels' clamped z + 1) and a wrong clamp the dense
// ones below it.
Volume topSlab() {
    Volume v;
    v.name = "top-slab";
    v.dims = glm::uvec3(24);
    v.texels8.resize(v.voxelCount());
    for (std::uint32_t z = 0; z < 24; ++z)
        for (std::uint32_t y = 0; y < 24; ++y)
            for (std::uint32_t x = 0; x < 24; ++x)
                v.texels8[v.index(x, y, z)] = z == 23 ? 0 : z >= 20 ? std::uint8_t(150 + 4 * x) : 40;
    return v;
}

// Both eyes of `volume` cast two-pass on the GPU and by the CPU oracle, seen as case c says.
Rendered renderVolume(const Volume& volume, const OracleCase& c, glm::vec3 background = glm::vec3(0.0f)) {
    TransferFunction tf =
        c.tfJson.empty() ? TransferFunction::load(c.tf) : TransferFunction::fromJson(c.tfJson, c.tf);
    stereo::RigOptions ro;
    ro.width = c.size;
    ro.height = c.size;
    ro.distance = c.distance;
    stereo::StereoRig rig(stereo::loadHmdProfile("paper"), ro);
    render::FrameOptions fo;
    fo.angleDeg = c.angle;
    fo.background = background;
    fo.shading = c.shading;
    auto frame = render::makeFrame(rig, volume, fo);
    TestRenderer tr(volume, tf, {.width = rig.width(), .height = rig.height()});
    render::Renderer& r = tr.renderer;
    r.render(render::Mode::TwoPass, frame);
    Rendered out;
    out.gpuLeft = r.readLeft();
    out.gpuRight = r.readRight(render::Mode::TwoPass);
    out.cpuLeft = render::castEyeCpu(frame, 0, volume, tf);
    out.cpuRight = render::castEyeCpu(frame, 1, volume, tf);
    return out;
}

Rendered renderBoth(const OracleCase& c, glm::vec3 background = glm::vec3(0.0f)) {
    Volume volume = c.volume == "top-slab" ? topSlab()
                                           : makeBuiltinVolume(c.volume, c.volumeSize ? c.volumeSize
                                                                         : c.volume == "phantom" ? 64
                                                                                                 : 0);
    if (c.eightBit) volume = eightBit(volume);
    return renderVolume(volume, c, background);
}

bool cpuDevice() {
    return context().properties().deviceType == vk::PhysicalDeviceType::eCpu;
}

struct Eyes {
    ImageRGBA left, right;
};

class OracleTest : public GpuTest, public ::testing::WithParamInterface<OracleCase> {};

void expectGpuMatchesCpu(const Rendered& r) {
    for (int eye = 0; eye < 2; ++eye) {
        const auto& g = eye ? r.gpuRight : r.gpuLeft;
        const auto& c = eye ? r.cpuRight : r.cpuLeft;
        ImageDiff d = compareImages(g, c, kPixelTolerance);
        EXPECT_LT(d.meanAbs, kMeanTolerance) << "eye " << eye;
        EXPECT_LT(d.fractionOver, kFractionTolerance) << "eye " << eye;
        EXPECT_IMAGE_NEAR(g, c, kMaxTolerance) << "eye " << eye;
        EXPECT_GT(alphaShare(c, 0.01f), 0.02) << "eye " << eye << ": volume not in view";
    }
}

TEST_P(OracleTest, GpuMatchesCpu) {
    expectGpuMatchesCpu(renderBoth(GetParam()));
}

// Opacity from 0 to 1 between two neighbouring table entries (127 and 128): there the TF texture's
// filter of log2 transmittance (TransferFunction::gpuTable) and a filter of opacity differ most.
// Interpolated between log2(1) = 0 and an opaque entry, a sample is opaque past the first 1/1000 of
// the texel: interpolating opacity would give 1/1000 there, and an image far from the oracle's.
TEST_F(GpuTest, OpacityStepBetweenTableEntriesMatchesCpu) {
    const std::string step =
        R"({"points":[{"value":0.4985,"color":[1,0.8,0.6],"alpha":0},{"value":0.5005,"color":[1,0.8,0.6],"alpha":1}]})";
    TransferFunction tf = TransferFunction::fromJson(step, "step.json");
    ASSERT_EQ(tf.table()[127].a, 0.0f);
    ASSERT_EQ(tf.table()[128].a, 1.0f);
    for (auto shading : {render::ShadingOptions{}, render::ShadingOptions{render::ShadingModel::Random, 16}})
        expectGpuMatchesCpu(renderBoth({"marschner-lobb", "step", 30.0, 1.3, 64, shading, step}));
}

using render::ShadingModel;
INSTANTIATE_TEST_SUITE_P(
    Shading, OracleTest,
    ::testing::Values(OracleCase{"phantom", "phantom", 20.0, 1.4, 64, {ShadingModel::Phong}},
                      OracleCase{"phantom", "phantom", 20.0, 1.4, 64, {ShadingModel::Shadow}},
                      OracleCase{
                          "marschner-lobb", "phantom", 50.0, 1.3, 64, {ShadingModel::AmbientOcclusion}},
                      OracleCase{"phantom", "phantom", 80.0, 1.4, 64, {ShadingModel::Random, 0}},
                      OracleCase{"phantom", "phantom", 80.0, 1.4, 64, {ShadingModel::Random, 16, 7}},
                      OracleCase{"box", "grayscale", 30.0, 1.6, 64, {ShadingModel::Random, 64}}));

INSTANTIATE_TEST_SUITE_P(Volumes, OracleTest,
                         ::testing::Values(OracleCase{"phantom", "phantom", 0.0, 1.4, 96},
                                           OracleCase{"phantom", "phantom", 37.0, 1.4, 96},
                                           OracleCase{"phantom", "grayscale", 120.0, std::nullopt, 96},
                                           OracleCase{"box", "grayscale", 0.0, 2.0, 64},
                                           OracleCase{"box", "ct-bone", 45.0, 1.6, 64},
                                           OracleCase{"marschner-lobb", "phantom", 10.0, 1.3, 96},
                                           OracleCase{"marschner-lobb", "mri", 200.0, 1.3, 64},
                                           OracleCase{"sphere", "ct-soft-tissue", 0.0, 0.5, 96}));

// On a CPU device 8-bit volumes are sampled from voxel cubes (shaders/volume.glsl), filtered in
// float: grids whose depth and sides end in odd and even voxels, probes that leave the volume
// (shadow, AO, random) and gradients at its faces (Phong), against the oracle's exact trilinear
// interpolation, within OracleTest's bounds. The R8 3D texture they replace (STEREOCAST_VOLUME_3D)
// returns filtered 8-bit values in steps of 1/255 or coarser (llvmpipe's 16-lane filter), and
// Phong's central differences divide those steps by a voxel: it misses these bounds on the phantom
// under Phong (1.4 % of pixels over 1/255 at 4 and 8 lanes, 2.4 % at 16). The cubes must be at
// least as close to the oracle as it is.
class EightBitTest : public GpuTest, public ::testing::WithParamInterface<OracleCase> {};

TEST_P(EightBitTest, PackedVolumeMatchesCpuAndIsAsCloseAsTheVolumeTexture) {
    if (!cpuDevice()) GTEST_SKIP() << "the voxel cubes are a CPU device's layout";
    Rendered packed = renderBoth(GetParam()), texture;
    {
        ScopedEnv volume3d("STEREOCAST_VOLUME_3D", "1");
        texture = renderBoth(GetParam());
    }
    expectGpuMatchesCpu(packed);
    for (int eye = 0; eye < 2; ++eye) {
        const auto& c = eye ? packed.cpuRight : packed.cpuLeft;
        ImageDiff dp = compareImages(eye ? packed.gpuRight : packed.gpuLeft, c, kPixelTolerance);
        ImageDiff dt = compareImages(eye ? texture.gpuRight : texture.gpuLeft, c, kPixelTolerance);
        EXPECT_LE(dp.meanAbs, dt.meanAbs + 2e-6) << "eye " << eye;
        EXPECT_LE(dp.fractionOver, dt.fractionOver + 0.001) << "eye " << eye;
    }
}

INSTANTIATE_TEST_SUITE_P(
    Volumes, EightBitTest,
    ::testing::Values(
        OracleCase{"phantom", "phantom", 20.0, 1.4, 64, {ShadingModel::Phong}, {}, 64, true},
        OracleCase{"marschner-lobb", "phantom", 50.0, 1.3, 64, {ShadingModel::Shadow}, {}, 41, true},
        OracleCase{"phantom", "phantom", 80.0, 1.4, 64, {ShadingModel::AmbientOcclusion}, {}, 48, true},
        OracleCase{"sphere", "ct-soft-tissue", 0.0, 0.5, 96, {}, {}, 47, true},
        OracleCase{
            "phantom", "grayscale", 120.0, std::nullopt, 96, {ShadingModel::Random, 16, 7}, {}, 36, true},
        OracleCase{"top-slab", "grayscale", 180.0, 1.6, 64, {ShadingModel::Phong}, {}, 0, true},
        OracleCase{"top-slab", "grayscale", 150.0, 1.6, 64, {ShadingModel::AmbientOcclusion}, {}, 0, true}));

// shaders/volume.glsl reads a sample's eight corners from texel (8 x0 + z0 % 8, y0, z0 / 8) of the
// packed array: each texel must hold its voxel and the ones at x + 1, z + 1, both, and the same four
// at y + 1, clamped to the volume's last column, row and slice, for every size down to one voxel and
// across a run of eight slices, 8-bit (a byte each) and 16-bit (little-endian pairs); the slices of
// the last layer past the volume are zero.
TEST(PackVoxelCubes, EveryTexelHoldsItsCubeOfVoxels) {
    for (bool wide : {false, true})
        for (std::uint32_t depth : {1u, 2u, 3u, 8u, 9u, 17u})
            for (std::uint32_t width = 1; width <= 3; ++width)
                for (std::uint32_t height = 1; height <= 3; height += 2) {
                    Volume v;
                    v.name = "cubes";
                    v.dims = glm::uvec3(width, height, depth);
                    v.format = wide ? TexelFormat::R16 : TexelFormat::R8;
                    auto value = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
                        std::uint32_t low = 60 * x + 20 * y + z;        // under 256
                        return wide ? (low << 8) | (low ^ 0x5Au) : low; // both bytes tell in 16 bits
                    };
                    for (std::uint32_t z = 0; z < depth; ++z)
                        for (std::uint32_t y = 0; y < height; ++y)
                            for (std::uint32_t x = 0; x < width; ++x) {
                                if (wide)
                                    v.texels16.push_back(std::uint16_t(value(x, y, z)));
                                else
                                    v.texels8.push_back(std::uint8_t(value(x, y, z)));
                            }
                    std::uint32_t layers = (depth + 7) / 8, bytes = wide ? 2 : 1;
                    ASSERT_EQ(render::voxelCubesBytes(v),
                              std::uint64_t(8) * 8 * width * height * layers * bytes);
                    std::vector<std::uint8_t> packed(render::voxelCubesBytes(v), 0xAB);
                    render::packVoxelCubes(v, std::as_writable_bytes(std::span(packed)));
                    // The upload packs runs of layers (VolumeScene): one layer at a time gives the same.
                    std::vector<std::uint8_t> runs(packed.size(), 0xCD);
                    std::size_t layerBytes = packed.size() / layers;
                    for (std::uint32_t l = 0; l < layers; ++l)
                        render::packVoxelCubeLayers(
                            v, l, 1,
                            std::as_writable_bytes(std::span(runs).subspan(l * layerBytes, layerBytes)));
                    EXPECT_EQ(runs, packed);
                    auto at = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z, int corner) {
                        std::size_t texel = (std::size_t(z / 8) * height + y) * (8 * width) + 8 * x + z % 8;
                        const std::uint8_t* b = &packed[(texel * 8 + std::size_t(corner)) * bytes];
                        return wide ? std::uint32_t(b[0] | (b[1] << 8)) : std::uint32_t(b[0]);
                    };
                    for (std::uint32_t z = 0; z < layers * 8; ++z)
                        for (std::uint32_t y = 0; y < height; ++y)
                            for (std::uint32_t x = 0; x < width; ++x) {
                                SCOPED_TRACE(std::to_string(width) + "x" + std::to_string(height) + "x" +
                                             std::to_string(depth) + (wide ? " 16-bit" : " 8-bit") + " at " +
                                             std::to_string(x) + "," + std::to_string(y) + "," +
                                             std::to_string(z));
                                std::uint32_t x1 = std::min(x + 1, width - 1),
                                              y1 = std::min(y + 1, height - 1),
                                              z1 = std::min(z + 1, depth - 1);
                                const std::uint32_t want[8] = {
                                    value(x, y, z),  value(x1, y, z),  value(x, y, z1),  value(x1, y, z1),
                                    value(x, y1, z), value(x1, y1, z), value(x, y1, z1), value(x1, y1, z1)};
                                for (int c = 0; c < 8; ++c)
                                    EXPECT_EQ(at(x, y, z, c), z < depth ? want[c] : 0u) << "corner " << c;
                            }
                }
}

// Volumes of 1 to 3 voxels a side (and one of 9 slices, two runs of the cubes' array) through the
// cubes' shaders, 8- and 16-bit: every corner of a sample clamped at both faces of each axis, where
// one or two voxels make the whole axis, against the oracle.
TEST_F(GpuTest, TinyVolumesMatchCpu) {
    const glm::uvec3 sizes[] = {{1, 1, 1}, {1, 2, 3}, {2, 1, 2}, {3, 2, 1},
                                {2, 2, 2}, {1, 3, 2}, {2, 3, 1}, {2, 2, 9}};
    std::uint32_t seed = 12345;
    for (bool wide : {false, true})
        for (glm::uvec3 dims : sizes) {
            Volume v;
            v.name = "tiny";
            v.dims = dims;
            v.format = wide ? TexelFormat::R16 : TexelFormat::R8;
            for (std::size_t i = 0; i < v.voxelCount(); ++i) {
                seed = seed * 1664525u + 1013904223u;
                std::uint32_t value = 64 + (seed >> 24) % 192;
                if (wide)
                    v.texels16.push_back(std::uint16_t(value * 256 + (seed >> 8) % 256));
                else
                    v.texels8.push_back(std::uint8_t(value));
            }
            for (auto shading : {render::ShadingOptions{}, render::ShadingOptions{ShadingModel::Phong}})
                for (double angle : {0.0, 35.0, 100.0}) {
                    SCOPED_TRACE(std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                                 std::to_string(dims.z) + (wide ? " 16-bit " : " 8-bit ") +
                                 render::shadingModelName(shading.model) + " " + std::to_string(angle));
                    expectGpuMatchesCpu(renderVolume(v, {"tiny", "grayscale", angle, 1.6, 64, shading}));
                }
        }
}

// The cubes take eight texels of the array's width a voxel: a volume as wide as the device's 2D
// images allow in eight packs, one voxel wider goes up as the 3D texture, and both render as the
// oracle does, 8- and 16-bit (the R8 texture within its 8-bit filter's bounds, as
// PackedVolumeMatchesTheVolumeTextureInEveryMode: 4 % of the pixels past 1/255 at 16 lanes).
TEST_F(GpuTest, VolumesPastTheCubesWidthFallBackToTheTexture) {
    if (!cpuDevice()) GTEST_SKIP() << "the voxel cubes are a CPU device's layout";
    std::uint32_t widest = context().limits().maxImageDimension2D / 8;
    if (widest + 1 > context().limits().maxImageDimension3D) GTEST_SKIP() << "no 3D texture that wide";
    for (bool wide : {false, true})
        for (std::uint32_t width : {widest, widest + 1}) {
            SCOPED_TRACE(std::to_string(width) + (wide ? " 16-bit" : " 8-bit"));
            Volume v;
            v.name = "wide";
            v.dims = glm::uvec3(width, 3, 3);
            v.spacing = glm::vec3(1.0f, float(width) / 3.0f, float(width) / 3.0f); // a cube in view
            v.format = wide ? TexelFormat::R16 : TexelFormat::R8;
            for (std::size_t i = 0; i < v.voxelCount(); ++i) {
                std::uint32_t value = 64 + (i * 37) % 192;
                if (wide)
                    v.texels16.push_back(std::uint16_t(value * 256));
                else
                    v.texels8.push_back(std::uint8_t(value));
            }
            TestRenderer tr(v, TransferFunction::load("grayscale"), {.width = 64, .height = 64});
            EXPECT_EQ(tr.scene.packed(), width == widest);
            Rendered r = renderVolume(v, {"wide", "grayscale", 20.0, 1.6, 64});
            if (wide || width == widest) {
                expectGpuMatchesCpu(r);
                continue;
            }
            for (int eye = 0; eye < 2; ++eye) {
                const auto& g = eye ? r.gpuRight : r.gpuLeft;
                const auto& c = eye ? r.cpuRight : r.cpuLeft;
                ImageDiff d = compareImages(g, c, kPixelTolerance);
                EXPECT_LT(d.meanAbs, kMeanTolerance) << "eye " << eye;
                EXPECT_LT(d.fractionOver, 0.06) << "eye " << eye;
                EXPECT_IMAGE_NEAR(g, c, 0.1) << "eye " << eye;
                EXPECT_GT(alphaShare(c, 0.01f), 0.02) << "eye " << eye << ": volume not in view";
            }
        }
}

// The voxel cubes against the 3D texture they replace, whose trilinear filter is the sampler's
// (STEREOCAST_VOLUME_3D): every mode, skipping, and the probes of shadow and random shading, for 8-
// and 16-bit volumes. The R8 texture's filter returns 8-bit values (coarser at llvmpipe's 16 lanes),
// the 8-bit cubes' a float, so images differ by a few 1/255 where gradients tilt (Phong): at 16
// lanes on up to 2.7 % of the pixels, under 2 % at 4 and 8. The 16-bit cubes filter as the R16
// texture's sampler does, step by step: within half a float16 step but for a few pixels.
TEST_F(GpuTest, PackedVolumeMatchesTheVolumeTextureInEveryMode) {
    struct Case {
        std::string volume;
        std::uint32_t grid;
        render::Mode mode;
        render::ShadingOptions shading;
        bool skip;
        bool subpixel = false;
    };
    const Case cases[] = {{"phantom", 40, render::Mode::TwoPass, {ShadingModel::Phong}, false},
                          {"phantom", 40, render::Mode::Layers, {}, false},
                          {"phantom", 40, render::Mode::Hybrid, {ShadingModel::Phong}, true},
                          {"marschner-lobb", 41, render::Mode::Fused, {ShadingModel::Shadow}, false},
                          {"phantom", 48, render::Mode::Hybrid, {ShadingModel::Random, 16, 3}, false},
                          {"phantom", 40, render::Mode::Fused, {}, false, true}};
    for (const auto& c : cases)
        for (bool wide : {false, true}) {
            SCOPED_TRACE(c.volume + " " + std::to_string(c.grid) + " " + render::modeName(c.mode) +
                         (wide ? " 16-bit" : " 8-bit"));
            Scene s;
            s.custom =
                wide ? makeBuiltinVolume(c.volume, c.grid) : eightBit(makeBuiltinVolume(c.volume, c.grid));
            ASSERT_EQ(s.custom->format, wide ? TexelFormat::R16 : TexelFormat::R8);
            s.angle = 30.0;
            s.shading = c.shading;
            s.skipEmpty = c.skip;
            s.improvements.subpixel = c.subpixel;
            SceneSetup setup = setUp(s);
            bool fused = c.mode == render::Mode::Fused;
            auto render = [&](bool packed) {
                std::optional<ScopedEnv> texture;
                if (!packed) texture.emplace("STEREOCAST_VOLUME_3D", "1");
                auto r = makeRenderer(s, setup, fused);
                EXPECT_EQ(r->scene.packed(), packed && cpuDevice());
                r->renderer.render(c.mode, setup.frame);
                return Eyes{r->renderer.readLeft(), r->renderer.readRight(c.mode)};
            };
            Eyes packed = render(true), texture = render(false);
            for (int eye = 0; eye < 2; ++eye) {
                const auto& p = eye ? packed.right : packed.left;
                const auto& t = eye ? texture.right : texture.left;
                if (wide) {
                    ImageDiff d = compareImages(p, t, 1.0 / 1024.0);
                    EXPECT_LT(d.fractionOver, 0.002) << "eye " << eye;
                    EXPECT_IMAGE_NEAR(p, t, 0.02) << "eye " << eye;
                    continue;
                }
                ImageDiff d = compareImages(p, t, kPixelTolerance);
                EXPECT_LT(d.meanAbs, kMeanTolerance) << "eye " << eye;
                EXPECT_LT(d.fractionOver, 0.04) << "eye " << eye;
                EXPECT_IMAGE_NEAR(p, t, 0.1) << "eye " << eye;
            }
        }
    Scene s16;
    SceneSetup setup16 = setUp(s16);
    auto r16 = makeRenderer(s16, setup16, false);
    EXPECT_EQ(r16->scene.packed(), cpuDevice());
    // The shaders take the volume's depth from the frame: a frame set up for another depth is refused.
    Scene other = s16;
    other.volumeSize = 40;
    SceneSetup otherSetup = setUp(other);
    EXPECT_THROW(r16->renderer.render(render::Mode::Layers, otherSetup.frame), Error);
}

// Camera inside the volume: rays start at the near plane, inside the box.
TEST_F(GpuTest, CameraInsideVolumeMatchesCpu) {
    Rendered r = renderBoth({"phantom", "phantom", 15.0, 0.25, 64});
    ImageDiff d = compareImages(r.gpuLeft, r.cpuLeft, kPixelTolerance);
    EXPECT_LT(d.meanAbs, kMeanTolerance);
    EXPECT_LT(d.fractionOver, kFractionTolerance);
    EXPECT_IMAGE_NEAR(r.gpuLeft, r.cpuLeft, kMaxTolerance);
    EXPECT_GT(alphaShare(r.cpuLeft, 0.01f), 0.5) << "inside the volume most rays see it";
}

// Rays that miss leave exactly the background; rays that graze the box's edges (45 degrees, the
// silhouette through pixel rows) still match the oracle.
TEST_F(GpuTest, MissesShowBackgroundAndGrazingRaysMatch) {
    glm::vec3 bg(0.25f, 0.5f, 0.75f); // exact in half precision
    Rendered r = renderBoth({"box", "grayscale", 45.0, 3.0, 64}, bg);
    std::size_t misses = 0;
    for (std::size_t i = 0; i < r.cpuLeft.pixels.size(); ++i) {
        if (r.cpuLeft.pixels[i].a != 0.0f) continue;
        // A grazing ray may keep one sample on one side and none on the other by float rounding,
        // so exact background is required where the GPU also saw nothing.
        ++misses;
        const auto& g = r.gpuLeft.pixels[i];
        if (g.a == 0.0f) {
            EXPECT_EQ(g.r, bg.r);
            EXPECT_EQ(g.g, bg.g);
            EXPECT_EQ(g.b, bg.b);
        }
    }
    EXPECT_GT(misses, r.cpuLeft.pixels.size() / 4);
    ImageDiff d = compareImages(r.gpuLeft, r.cpuLeft, kPixelTolerance);
    EXPECT_LT(d.fractionOver, kFractionTolerance);
    EXPECT_LT(d.meanAbs, kMeanTolerance);
    EXPECT_IMAGE_NEAR(r.gpuLeft, r.cpuLeft, kMaxTolerance);
}

// Early ray termination: with an opaque TF no ray accumulates past the threshold by more than one
// sample's opacity, and every ray through the solid box terminates (alpha >= 0.99).
TEST_F(GpuTest, EarlyRayTerminationInvariant) {
    Volume box = makeBuiltinVolume("box");
    TransferFunction opaque = TransferFunction::fromJson(
        R"({"points":[{"value":0,"color":[1,1,1],"alpha":0.3},{"value":1,"color":[1,1,1],"alpha":0.3}]})",
        "opaque");
    stereo::RigOptions ro;
    ro.width = ro.height = 64;
    ro.distance = 1.2;
    stereo::StereoRig rig(stereo::loadHmdProfile("paper"), ro);
    auto frame = render::makeFrame(rig, box, {});
    TestRenderer tr(box, opaque, {.width = 64, .height = 64});
    render::Renderer& r = tr.renderer;
    r.render(render::Mode::TwoPass, frame);
    ImageRGBA g = r.readLeft();
    ImageRGBA c = render::castEyeCpu(frame, 0, box, opaque);
    std::size_t terminated = 0;
    for (std::size_t i = 0; i < g.pixels.size(); ++i) {
        EXPECT_LE(g.pixels[i].a, 1.0f + 1e-3f);
        if (c.pixels[i].a > 0.0f) {
            // Ray through >= 2 voxels of the box: after n samples of 0.3, 1 - 0.7^n.
            if (c.pixels[i].a >= 0.99f) {
                ++terminated;
                EXPECT_GE(g.pixels[i].a, 0.99f - 2e-3f);
                EXPECT_LT(c.pixels[i].a, 0.99f + 0.3f * 0.01f + 1e-4f) << "oracle went past one extra sample";
            }
        }
    }
    EXPECT_GT(terminated, g.pixels.size() / 10);
}

// Shading changes the image (so the oracle comparison above means something for it), and the
// random directions depend on the seed only.
TEST_F(GpuTest, ShadingModelsDifferAndAreSeeded) {
    Rendered none = renderBoth({"phantom", "phantom", 20.0, 1.4, 64});
    for (auto model : {ShadingModel::Phong, ShadingModel::Shadow, ShadingModel::AmbientOcclusion}) {
        Rendered shaded = renderBoth({"phantom", "phantom", 20.0, 1.4, 64, {model}});
        EXPECT_GT(compareImages(shaded.cpuLeft, none.cpuLeft, 0.0).meanAbs, 1e-4)
            << render::shadingModelName(model);
    }
    Rendered a = renderBoth({"phantom", "phantom", 20.0, 1.4, 64, {ShadingModel::Random, 16, 3}});
    Rendered b = renderBoth({"phantom", "phantom", 20.0, 1.4, 64, {ShadingModel::Random, 16, 3}});
    Rendered c = renderBoth({"phantom", "phantom", 20.0, 1.4, 64, {ShadingModel::Random, 16, 4}});
    EXPECT_IMAGE_NEAR(a.gpuLeft, b.gpuLeft, 0.0);
    EXPECT_GT(compareImages(a.gpuLeft, c.gpuLeft, 0.0).maxAbs, 0.0);
    EXPECT_THROW(render::extraSamples({ShadingModel::Random, 6}), Error);
    EXPECT_EQ(render::extraSamples({ShadingModel::Random, 64}), 64u);
    EXPECT_EQ(render::extraSamples({ShadingModel::Shadow}), 24u);
    EXPECT_EQ(render::extraSamples({ShadingModel::AmbientOcclusion}), 14u);
}

// The step is half the smallest voxel extent, in metres after scaling to the rig radius.
TEST(FrameSetup, StepIsHalfTheSmallestVoxel) {
    Volume v = makeBuiltinVolume("box", 16);
    v.spacing = glm::vec3(1.0f, 0.5f, 2.0f);
    stereo::RigOptions ro;
    stereo::StereoRig rig(stereo::loadHmdProfile("paper"), ro);
    auto f = render::makeFrame(rig, v, {});
    double diag = std::sqrt(16.0 * 16.0 + 8.0 * 8.0 + 32.0 * 32.0);
    double metresPerUnit = 1.0 / (0.5 * diag);
    EXPECT_NEAR(f.stepMetres, 0.5 * 0.5 * metresPerUnit, 1e-9);
    EXPECT_FLOAT_EQ(f.uniforms.march.w, 1.0f) << "no opacity correction at the reference step";
    render::FrameOptions fo;
    fo.stepFactor = 2.0;
    auto f2 = render::makeFrame(rig, v, fo);
    EXPECT_NEAR(f2.stepMetres, 2.0 * f.stepMetres, 1e-12);
    EXPECT_FLOAT_EQ(f2.uniforms.march.w, 2.0f);
}

} // namespace
} // namespace sc::test

namespace sc::test {
namespace {

// On llvmpipe: `s` at step factor `fine` is refused in two-pass and layers mode before its rays are
// cut short, and at `coarse` its left eye (cast in `mode`) matches the oracle.
void expectRefusedFineAndExactCoarse(Scene s, double fine, double coarse, render::Mode mode) {
    s.stepFactor = fine;
    SceneSetup fineSetup = setUp(s);
    auto tr = makeRenderer(s, fineSetup, false);
    for (auto m : {render::Mode::TwoPass, render::Mode::Layers})
        expectError(ErrorKind::DeviceLimit, [&] { tr->renderer.render(m, fineSetup.frame); },
                    {"loop passes", "65535", "--step-factor"});
    s.stepFactor = coarse;
    SceneSetup coarseSetup = setUp(s);
    auto ok = makeRenderer(s, coarseSetup, false);
    ok->renderer.render(mode, coarseSetup.frame);
    ImageRGBA cpu = render::castEyeCpu(coarseSetup.frame, 0, coarseSetup.volume, coarseSetup.tf);
    EXPECT_IMAGE_NEAR(ok->renderer.readLeft(), cpu, 0.02);
}

// Review defect (issue 11): llvmpipe ends an invocation's loops after 65535 iterations, and the
// shading probes' loops were not counted: a faint TF with shadows and a fine step cut rays short
// (left maximum 0.625 where the oracle has 0.755), exit 0. The casters now count their iterations
// and the frame is refused; a coarser step still renders and matches the oracle.
TEST_F(GpuTest, ProbeLoopsPastLlvmpipesLimitAreRefused) {
    if (context().driverId() != vk::DriverId::eMesaLlvmpipe) GTEST_SKIP() << "llvmpipe's loop limit only";
    auto tfPath = tempDir("faint") / "faint.json";
    std::ofstream(tfPath) << R"({"name": "faint", "points": [{"value": 0, "color": [1, 1, 1], "alpha": 0.01},
                                  {"value": 1, "color": [1, 1, 1], "alpha": 0.01}]})";
    Scene s;
    s.volume = "box";
    s.tf = tfPath.string();
    s.size = 24;
    s.shading.model = render::ShadingModel::Shadow;
    expectRefusedFineAndExactCoarse(s, 0.04, 0.5, render::Mode::Layers);
}

// Review defect (issue 11, found with fused mode's count, docs/notes.md §20): llvmpipe runs a probe
// loop once for a sample no lane shades, and those passes were not counted. Transparent samples in
// front of a slab, random directions (two idle passes each): the count said 1 per sample, llvmpipe ran
// 3, and part of the slab vanished, exit 0 (the commit before: a third of the image's brightness gone
// at step factor 0.0055). Now the worst case before the dispatch counts them and refuses the frame
// (the count during the frame counts them too), and a coarser one matches the oracle.
TEST_F(GpuTest, IdleProbeLoopPassesCountTowardsLlvmpipesLimit) {
    if (context().driverId() != vk::DriverId::eMesaLlvmpipe) GTEST_SKIP() << "llvmpipe's loop limit only";
    Scene s;
    s.custom = occluderScene();
    s.tf = "ct-bone";
    s.size = 24;
    s.shading.model = render::ShadingModel::Random;
    s.shading.samples = 64;
    s.stepFactor = 0.0055; // rays of tens of thousands of samples, nearly all transparent
    // A bound the old count let through (a pass per sample), with a third of it past the limit.
    std::uint32_t bound = setUp(s).frame.maxSamplesPerRay;
    ASSERT_LT(bound, 60000u);
    ASSERT_GT(bound, 3 * 65535u / 4);
    expectRefusedFineAndExactCoarse(s, 0.0055, 0.03, render::Mode::TwoPass);
}

// A 32x32 profile with a 20° field of view, written to tempDir(folder): the rays cross the whole
// volume, so a step near llvmpipe's loop limit is a step every ray takes to the end.
std::filesystem::path narrowHmd(const std::string& folder) {
    auto path = tempDir(folder) / "narrow.json";
    std::ofstream(path) << R"({"name": "narrow", "width": 32, "height": 32, "refresh_hz": 90,
                               "eye_distance_m": 0.065, "fov_deg": 20})";
    return path;
}

// The frame as the casts that shade in step render it (STEREOCAST_SHADE_IN_STEP).
Eyes renderInStep(const Scene& s, const SceneSetup& setup, render::Mode mode) {
    ScopedEnv inStep("STEREOCAST_SHADE_IN_STEP", "1");
    auto renderer = makeRenderer(s, setup, false);
    renderer->renderer.render(mode, setup.frame);
    return {renderer->renderer.readLeft(), renderer->renderer.readRight(mode)};
}

// Noise whose macro cells are all occupied (a voxel at 0 in nearly every one, under a TF that shows
// only values near 0) while nearly every sample is transparent, and an opaque slab at the back.
Volume speckledNoise() {
    Volume v;
    v.name = "speckled";
    v.dims = glm::uvec3(48);
    v.texels8.resize(v.voxelCount());
    std::uint32_t state = 12345u;
    for (auto& t : v.texels8) {
        state = state * 1664525u + 1013904223u; // a fixed LCG: the same volume on every host
        std::uint32_t r = state >> 8;
        t = r % 200u == 0u ? 0 : std::uint8_t(100u + r % 155u);
    }
    for (std::uint32_t y = 0; y < 48; ++y)
        for (std::uint32_t x = 0; x < 48; ++x)
            v.texels8[v.index(x, y, 44)] = 0;
    return v;
}

// Review defect (issue 11, notes-2 §31): with skipping, the casts take their samples in chunks
// (SC_SKIP_CHUNK), and Mesa keeps a chunk a loop where classify() has probe loops inside. The count
// left out each chunk's leaving pass with its idle probe loops, and counted each lane's own
// skipEmpty() passes where llvmpipe runs the busiest lane's. Through the speckled noise, AO at step
// factor 0.004 cut the rays short: both eyes black, exit 0, where the cast without skipping was
// intact. With skipping, a frame must now be refused or be the frame without skipping.
TEST_F(GpuTest, SkippingCountsItsChunksTowardsLlvmpipesLimit) {
    if (context().driverId() != vk::DriverId::eMesaLlvmpipe) GTEST_SKIP() << "llvmpipe's loop limit only";
    auto tfPath = tempDir("speckled") / "speckled.json";
    std::ofstream(tfPath)
        << R"({"name": "speckled", "points": [{"value": 0, "color": [1, 0.8, 0.6], "alpha": 0.9},
                                  {"value": 0.006, "color": [1, 1, 1], "alpha": 0}, {"value": 1, "color": [1, 1, 1], "alpha": 0}]})";
    // A narrow frustum: the rays cross the whole volume, and their worst case stays under the limit.
    auto hmdPath = narrowHmd("speckled");
    struct Case {
        render::ShadingModel model;
        render::Mode mode;
        double stepFactor;
    };
    for (Case c : {Case{render::ShadingModel::AmbientOcclusion, render::Mode::TwoPass, 0.004},
                   Case{render::ShadingModel::Shadow, render::Mode::Layers, 0.0046}}) {
        SCOPED_TRACE(std::string(render::shadingModelName(c.model)) + ", step factor " +
                     std::to_string(c.stepFactor));
        Scene s;
        s.custom = speckledNoise();
        s.tf = tfPath.string();
        s.hmd = hmdPath.string();
        s.size = 32;
        s.nearPlane.reset();
        s.shading.model = c.model;
        s.stepFactor = c.stepFactor;
        SceneSetup plainSetup = setUp(s);
        auto plain = makeRenderer(s, plainSetup, false);
        plain->renderer.render(c.mode, plainSetup.frame); // within the limit without skipping
        ImageRGBA left = plain->renderer.readLeft();
        ASSERT_GT(compareImages(left, ImageRGBA(left.width, left.height), 0.0).maxAbs, 0.05)
            << "the slab shows";
        s.skipEmpty = true;
        SceneSetup skipSetup = setUp(s);
        auto skipping = makeRenderer(s, skipSetup, false);
        bool refused = false;
        try {
            skipping->renderer.render(c.mode, skipSetup.frame);
        } catch (const Error& e) {
            EXPECT_EQ(e.kind(), ErrorKind::DeviceLimit) << e.what();
            refused = true;
        }
        if (!refused) {
            EXPECT_IMAGE_NEAR(skipping->renderer.readLeft(), left, 0.0);
        }
    }
}

// The deferred casts spend more loop passes on a visible sample than the casts in step, and the
// layers cast's fill loop runs in every pass (notes-2 §33). Near llvmpipe's limit a frame must then
// either shade in step or be counted in full: wherever the casts in step render, the default ones
// render the same image, and never an image that llvmpipe cut short. A faint TF that every sample
// shows, Phong, no ERT: every sample of the box is visible and shaded.
TEST_F(GpuTest, DeferredShadingNearLlvmpipesLimitIsTheImageInStep) {
    if (context().driverId() != vk::DriverId::eMesaLlvmpipe) GTEST_SKIP() << "llvmpipe's loop limit only";
    auto tfPath = tempDir("faint") / "faint.json";
    std::ofstream(tfPath)
        << R"({"name": "faint", "points": [{"value": 0, "color": [1, 0.8, 0.6], "alpha": 0.01},
                                  {"value": 1, "color": [1, 1, 1], "alpha": 0.01}]})";
    auto hmdPath = narrowHmd("faint");
    struct Case {
        render::Mode mode;
        bool skip;
        double stepFactor;
    };
    for (Case c : {Case{render::Mode::Layers, false, 0.007}, Case{render::Mode::Layers, false, 0.008},
                   Case{render::Mode::TwoPass, false, 0.0065}, Case{render::Mode::TwoPass, true, 0.02},
                   Case{render::Mode::Layers, true, 0.02}}) {
        SCOPED_TRACE(std::string(c.mode == render::Mode::Layers ? "layers" : "two-pass") +
                     (c.skip ? " with skipping" : "") + ", step factor " + std::to_string(c.stepFactor));
        Scene s;
        s.volume = "box";
        s.tf = tfPath.string();
        s.hmd = hmdPath.string();
        s.size = 32;
        s.nearPlane.reset();
        s.shading.model = render::ShadingModel::Phong;
        s.termination = 1.0f;
        s.init = render::LayerInit::Spans;
        s.skipEmpty = c.skip;
        s.stepFactor = c.stepFactor;
        SceneSetup setup = setUp(s);
        Eyes inStep = renderInStep(s, setup, c.mode); // the old casts render it
        auto deferred = makeRenderer(s, setup, false);
        deferred->renderer.render(c.mode, setup.frame);
        EXPECT_IMAGE_NEAR(deferred->renderer.readLeft(), inStep.left, 0.0);
        EXPECT_IMAGE_NEAR(deferred->renderer.readRight(c.mode), inStep.right, 0.0);
    }
}

// The deferred layers cast begins the empty segments its fetch loop passed in a loop of their own
// (notes-2 §34), whose passes count towards llvmpipe's limit too. Forced to defer near the limit, a
// frame must be refused or equal the casts in step. The TF's bands leave empty segments between the
// faint ones; without ERT every ray marches through the whole volume.
TEST_F(GpuTest, DeferredLayersCountTheSegmentsTheyPass) {
    if (context().driverId() != vk::DriverId::eMesaLlvmpipe) GTEST_SKIP() << "llvmpipe's loop limit only";
    auto dir = tempDir("bands");
    std::ofstream tf(dir / "bands.json");
    tf << R"({"name": "bands", "points": [)";
    for (int b = 0; b <= 20; ++b)
        tf << (b ? ", " : "") << R"({"value": )" << b * 0.05 << R"(, "color": [1, 0.8, 0.6], "alpha": )"
           << (b % 2 ? 0.01 : 0.0) << "}";
    tf << "]}";
    tf.close();
    int rendered = 0;
    for (double stepFactor : {0.010, 0.0105, 0.0125}) {
        SCOPED_TRACE("step factor " + std::to_string(stepFactor));
        Scene s;
        s.volume = "marschner-lobb";
        s.tf = (dir / "bands.json").string();
        s.hmd = narrowHmd("bands").string();
        s.size = 32;
        s.nearPlane.reset();
        s.shading.model = render::ShadingModel::Phong;
        s.termination = 1.0f;
        s.init = render::LayerInit::Spans;
        s.stepFactor = stepFactor;
        SceneSetup setup = setUp(s);
        Eyes inStep = renderInStep(s, setup, render::Mode::Layers); // the casts in step render it
        auto deferred = makeRenderer(s, setup, false);
        bool refused = false;
        try {
            ScopedEnv always("STEREOCAST_DEFER_ALWAYS", "1");
            deferred->renderer.render(render::Mode::Layers, setup.frame);
        } catch (const Error& e) {
            EXPECT_EQ(e.kind(), ErrorKind::DeviceLimit) << e.what();
            refused = true;
        }
        if (refused) continue;
        ++rendered;
        EXPECT_IMAGE_NEAR(deferred->renderer.readLeft(), inStep.left, 0.0);
        EXPECT_IMAGE_NEAR(deferred->renderer.readRight(render::Mode::Layers), inStep.right, 0.0);
    }
    EXPECT_GT(rendered, 0) << "the coarsest step must fit";
}

} // namespace
} // namespace sc::test
