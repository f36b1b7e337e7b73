// Physical geometry and display windows: anisotropic voxels keep the physical aspect, patient
// orientation puts a structure where the file says it is, windows map data units to the TF, and
// --max-dim downsampling averages.
#include "render/cells.hpp"
#include "render/cpu_oracle.hpp"
#include "render/job.hpp"
#include "scene.hpp"
#include "support.hpp"
#include "volume/formats.hpp"
#include <cstring>
#include <fstream>

namespace sc::test {
namespace {

namespace fs = std::filesystem;

Volume boxVolume(glm::uvec3 dims, glm::vec3 spacing) {
    Volume v = makeBuiltinVolume("box", 4);
    v.dims = dims;
    v.spacing = spacing;
    v.texels8.assign(v.voxelCount(), 200);
    return v;
}

ImageRGBA renderLeft(const Volume& v, const std::string& tfName, render::FrameOptions fo = {}) {
    TransferFunction tf = TransferFunction::load(tfName);
    stereo::RigOptions ro;
    ro.width = ro.height = 64;
    ro.distance = 1.6;
    stereo::StereoRig rig(stereo::loadHmdProfile("paper"), ro);
    auto frame = render::makeFrame(rig, v, fo);
    TestRenderer tr(v, tf, {.width = 64, .height = 64});
    render::Renderer& r = tr.renderer;
    r.render(render::Mode::TwoPass, frame);
    return r.readLeft();
}

TEST_F(GpuTest, AnisotropicVoxelsKeepThePhysicalAspect) {
    render::FrameOptions fo;
    fo.angleDeg = 30.0;
    fo.pitchDeg = 20.0;
    ImageRGBA cube = renderLeft(boxVolume({16, 16, 16}, {1, 1, 1}), "grayscale", fo);
    ImageRGBA thick =
        renderLeft(boxVolume({16, 16, 4}, {1, 1, 4}), "grayscale", fo);              // same 16^3 physical box
    ImageRGBA flat = renderLeft(boxVolume({16, 16, 4}, {1, 1, 1}), "grayscale", fo); // a slab
    EXPECT_LT(compareImages(cube, thick, 1.0 / 255.0).meanAbs, 2e-3);
    EXPECT_GT(compareImages(cube, flat, 1.0 / 255.0).meanAbs, 1e-2) << "the control must differ";
}

// A bright blob at the high end of index axis i; with NRRD space directions saying axis i points
// superior, the blob must appear in the upper half of the image (rows grow downwards).
TEST_F(GpuTest, PatientOrientationFromSpaceDirections) {
    fs::path dir = fs::temp_directory_path() / ("stereocast-geometry-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::vector<std::uint8_t> voxels(16 * 16 * 16, 0);
    for (int z = 6; z < 10; ++z)
        for (int y = 6; y < 10; ++y)
            for (int x = 12; x < 16; ++x)
                voxels[(z * 16 + y) * 16 + x] = 255;
    auto write = [&](const char* name, const std::string& extra) {
        std::ofstream f(dir / name, std::ios::binary);
        f << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 16 16 16\nencoding: raw\n" << extra << "\n";
        f.write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size()));
    };
    write("plain.nrrd", "spacings: 1 1 1\n");
    write("up.nrrd", "space: left-posterior-superior\nspace directions: (0,0,1) (1,0,0) (0,1,0)\n");
    Volume plain = loadVolume({.spec = (dir / "plain.nrrd").string()});
    Volume up = loadVolume({.spec = (dir / "up.nrrd").string()});
    EXPECT_FALSE(plain.oriented);
    ASSERT_TRUE(up.oriented);
    EXPECT_EQ(up.axes[0], glm::vec3(0, 0, 1));
    auto centroid = [](const ImageRGBA& img) {
        glm::dvec2 c(0), w(0);
        for (std::uint32_t y = 0; y < img.height; ++y)
            for (std::uint32_t x = 0; x < img.width; ++x) {
                double a = img.at(x, y).a;
                c += a * glm::dvec2(x + 0.5, y + 0.5);
                w += glm::dvec2(a);
            }
        return c / w;
    };
    glm::dvec2 p = centroid(renderLeft(plain, "grayscale")), u = centroid(renderLeft(up, "grayscale"));
    EXPECT_GT(p.x, 36.0) << "unoriented: index x runs to the right";
    EXPECT_LT(u.y, 28.0) << "oriented: axis 0 points superior, i.e. up";
}

TEST_F(GpuTest, WindowMatchesTheOracle) {
    Volume v = makeBuiltinVolume("phantom", 48);
    TransferFunction tf = TransferFunction::load("phantom");
    stereo::RigOptions ro;
    ro.width = ro.height = 64;
    ro.distance = 1.4;
    stereo::StereoRig rig(stereo::loadHmdProfile("paper"), ro);
    render::FrameOptions fo;
    fo.window = glm::dvec2(0.45, 0.5); // data units of the phantom: [0.2, 0.7] spans the TF
    auto frame = render::makeFrame(rig, v, fo);
    EXPECT_FLOAT_EQ(frame.uniforms.classifyMap.x, 2.0f);
    EXPECT_FLOAT_EQ(frame.uniforms.classifyMap.y, -0.4f);
    TestRenderer tr(v, tf, {.width = 64, .height = 64});
    render::Renderer& r = tr.renderer;
    r.render(render::Mode::TwoPass, frame);
    ImageRGBA gpu = r.readLeft(), cpu = render::castEyeCpu(frame, 0, v, tf);
    ImageDiff d = compareImages(gpu, cpu, 1.0 / 255.0);
    EXPECT_LT(d.meanAbs, 5e-4);
    EXPECT_LT(d.fractionOver, 0.002);
    ImageRGBA unwindowed = render::castEyeCpu(render::makeFrame(rig, v, {}), 0, v, tf);
    EXPECT_GT(compareImages(cpu, unwindowed, 0.0).meanAbs, 1e-3) << "the window must change the image";
}

TEST(Window, PriorityGivenThenTfThenFile) {
    Volume v = makeBuiltinVolume("box", 4);
    v.window = glm::dvec2(40, 400);
    TransferFunction plain = TransferFunction::load("grayscale"), bone = TransferFunction::load("ct-bone-hu");
    EXPECT_EQ(*render::chooseWindow(glm::dvec2(1, 2), bone, v), glm::dvec2(1, 2));
    EXPECT_EQ(*render::chooseWindow({}, bone, v), glm::dvec2(500, 2000));
    EXPECT_EQ(*render::chooseWindow({}, plain, v), glm::dvec2(40, 400));
    v.window.reset();
    EXPECT_FALSE(render::chooseWindow({}, plain, v).has_value());
    EXPECT_THROW(
        TransferFunction::fromJson(R"({"window": {"level": 1, "width": 0}, "points": []})", "w.json"), Error);
}

// The occupancy grid is conservative: a cell is empty only when no TF entry a lookup could touch
// has opacity.
TEST(Cells, ClassificationIsConservative) {
    Volume v = makeBuiltinVolume("box", 24);
    for (std::uint32_t z = 0; z < 24; ++z)
        for (std::uint32_t i = 0; i < 24 * 24; ++i)
            v.texels8[z * 24 * 24 + i] = z < 10 ? 10 : 200;
    auto cells = render::buildCellRanges(v);
    ASSERT_EQ(cells.dims, glm::uvec3(3));
    TransferFunction tf = TransferFunction::fromJson(
        R"({"points":[{"value":0,"color":[1,1,1],"alpha":0},{"value":0.5,"color":[1,1,1],"alpha":0},{"value":0.52,"color":[1,1,1],"alpha":0.5},{"value":1,"color":[1,1,1],"alpha":0.5}]})",
        "t.json");
    auto occ = render::classifyCells(cells, tf, {1.0f, 0.0f});
    EXPECT_EQ(occ[0], 0) << "cell z = 0 with its apron (voxels 0..8): values 10/255, transparent";
    EXPECT_EQ(occ[9], 1) << "cell z = 1 (voxels 7..16) reaches the opaque part through its apron";
    EXPECT_EQ(occ[18], 1) << "cell z = 2: values 200/255, opaque";
    auto all = render::classifyCells(cells, tf, {0.0f, 0.9f}); // a window that maps everything to 0.9
    for (auto o : all)
        EXPECT_EQ(o, 1);
}

TEST(Downsample, AveragesBlocks) {
    Volume v = makeBuiltinVolume("box", 4);
    for (std::size_t i = 0; i < v.texels8.size(); ++i)
        v.texels8[i] = std::uint8_t(i % 2 ? 100 : 200);
    Volume d = downsample(v, 2);
    EXPECT_EQ(d.dims, glm::uvec3(2));
    EXPECT_EQ(d.spacing, glm::vec3(2));
    EXPECT_EQ(d.texels8[0], 150);
    EXPECT_EQ(downsample(v, 4).dims, glm::uvec3(4)) << "already fits";
    EXPECT_THROW(downsample(v, 1), Error);
}

} // namespace
} // namespace sc::test
