// Cuts (issue 13): a clip box and clip planes in the volume's physical frame. Checked against the
// CPU oracle, which tests every sample against the half-spaces (the GPU clips each ray's interval
// instead); against closed-form positions of voxels in a file's frame; and in the synthesized right
// eye of every stereo mode against the two-pass right eye of the same cut.
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "render/clipping.hpp"
#include "render/cpu_oracle.hpp"
#include "scene.hpp"
#include "support.hpp"
#include "volume/load.hpp"
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>

namespace sc::test {
namespace {

namespace fs = std::filesystem;

// The phantom is 64^3 voxels of spacing 1, index x spacing: its physical frame spans [0, 64).
render::ClipOptions obliqueCut() {
    render::ClipOptions clip;
    clip.box = render::ClipBox{{2.0, 6.0, 0.0}, {62.0, 64.0, 58.0}};
    clip.planes.push_back(glm::dvec4(1.0, -0.5, 0.8, -42.0)); // through the phantom's centre, oblique
    return clip;
}

double litShare(const ImageRGBA& image) {
    return alphaShare(image, 0.005f);
}

// The GPU's interval clipping equals the oracle's per-sample test, in both eyes, unshaded and lit,
// and the cut removes a real part of the image.
TEST_F(GpuTest, CutsMatchTheCpuOracle) {
    for (auto model : {render::ShadingModel::None, render::ShadingModel::Phong}) {
        Scene s;
        s.size = 96;
        s.angle = 30.0;
        s.shading.model = model;
        s.clip = obliqueCut();
        SceneSetup setup = setUp(s);
        auto tr = makeRenderer(s, setup, false);
        tr->renderer.render(render::Mode::TwoPass, setup.frame);
        Scene uncut = s;
        uncut.clip = {};
        ImageRGBA whole = render::castEyeCpu(setUp(uncut).frame, 0, setup.volume, setup.tf);
        for (int eye = 0; eye < 2; ++eye) {
            ImageRGBA gpu = eye ? tr->renderer.readRight(render::Mode::TwoPass) : tr->renderer.readLeft();
            ImageRGBA cpu = render::castEyeCpu(setup.frame, eye, setup.volume, setup.tf);
            ImageDiff d = compareImages(gpu, cpu, 1.0 / 255.0);
            EXPECT_LT(d.meanAbs, 5e-4) << "eye " << eye;
            EXPECT_LT(d.fractionOver, 0.004) << "eye " << eye;
            EXPECT_IMAGE_NEAR(gpu, cpu, 0.05) << "eye " << eye;
            EXPECT_GT(litShare(cpu), 0.02) << "the cut volume must be in view";
        }
        ImageRGBA cutLeft = render::castEyeCpu(setup.frame, 0, setup.volume, setup.tf);
        EXPECT_LT(litShare(cutLeft), 0.85 * litShare(whole)) << "the cut removes part of the phantom";
        EXPECT_GT(litShare(cutLeft), 0.25 * litShare(whole)) << "and keeps part of it";
        EXPECT_GT(compareImages(cutLeft, whole, 0.05).fractionOver, 0.01);
    }
}

// Every stereo mode synthesizes the right eye of the cut volume: against the two-pass right eye of
// the same cut, the default path's fidelity (DSSIM, holes) holds as it does uncut.
TEST_F(GpuTest, EveryModeCutsBothEyesAlike) {
    Scene s;
    s.size = 128;
    s.angle = 20.0;
    s.clip = obliqueCut();
    SceneSetup setup = setUp(s);
    for (bool fused : {false, true}) {
        auto tr = makeRenderer(s, setup, fused);
        render::Renderer& r = tr->renderer;
        r.render(render::Mode::TwoPass, setup.frame);
        ImageRGBA reference = r.readRight(render::Mode::TwoPass);
        ASSERT_GT(litShare(reference), 0.02);
        auto modes = fused ? std::vector<render::Mode>{render::Mode::Fused}
                           : std::vector<render::Mode>{render::Mode::Layers, render::Mode::Hybrid};
        for (render::Mode mode : modes) {
            r.render(mode, setup.frame);
            ImageRGBA right = r.readRight(mode);
            double dssim = metrics::dssim(right, reference).dssim;
            double holes = metrics::holes(right, reference).over25;
            EXPECT_LT(dssim, mode == render::Mode::Hybrid ? 0.005 : 0.02) << render::modeName(mode);
            EXPECT_LT(holes, mode == render::Mode::Hybrid ? 0.002 : 0.03) << render::modeName(mode);
        }
    }
}

// A file's frame: the half-space a plane keeps, mapped into texture space, holds exactly the voxels
// whose centres (origin + directions * index, computed here by hand) it keeps in the file's frame.
TEST(Clipping, PlanesFollowTheFilesFrame) {
    Volume v = makeBuiltinVolume("sphere", 16);
    // An NRRD-like frame: axes permuted and flipped, anisotropic spacing, an origin.
    glm::dvec3 origin(-120.0, 35.5, 10.0);
    glm::dvec3 di(0.0, -0.8, 0.0), dj(1.2, 0.0, 0.0), dk(0.0, 0.0, 2.5);
    v.indexToPhysical =
        glm::dmat4(glm::dvec4(di, 0), glm::dvec4(dj, 0), glm::dvec4(dk, 0), glm::dvec4(origin, 1));
    render::ClipOptions clip;
    clip.planes.push_back(glm::dvec4(0.3, -1.0, 0.2, 65.0));
    clip.box = render::ClipBox{{-112.0, 30.0, 12.0}, {-100.0, 36.0, 40.0}};
    auto planes = render::clipPlanesInTexture(v, clip);
    ASSERT_EQ(planes.size(), 7u);
    int kept = 0, cut = 0;
    for (std::uint32_t k = 0; k < v.dims.z; ++k)
        for (std::uint32_t j = 0; j < v.dims.y; ++j)
            for (std::uint32_t i = 0; i < v.dims.x; ++i) {
                glm::dvec3 x = origin + double(i) * di + double(j) * dj + double(k) * dk;
                bool keepPhysical = glm::dot(glm::dvec3(clip.planes[0]), x) + clip.planes[0].w >= 0.0;
                for (int a = 0; a < 3; ++a)
                    keepPhysical = keepPhysical && x[a] >= clip.box->lo[a] && x[a] <= clip.box->hi[a];
                glm::vec3 u = (glm::vec3(i, j, k) + 0.5f) / glm::vec3(v.dims);
                bool keepTexture = true;
                for (const auto& p : planes)
                    keepTexture = keepTexture && glm::dot(glm::vec3(p), u) + p.w >= -1e-5f;
                EXPECT_EQ(keepTexture, keepPhysical) << i << "," << j << "," << k;
                (keepPhysical ? kept : cut)++;
            }
    EXPECT_GT(kept, 20);
    EXPECT_GT(cut, 20);
}

// The frame a file's header gives: NRRD space directions and origin as written (an RAS space stays
// RAS); the chest CT series' first and last slice positions (README: z 85.91 ... 484.91 mm, LPS).
TEST(Clipping, LoadersReadTheFilesFrame) {
    fs::path d = tempDir("frame");
    for (const char* space : {"left-posterior-superior", "right-anterior-superior"}) {
        fs::path file = d / (std::string(space) + ".nrrd");
        std::ofstream out(file, std::ios::binary);
        out << "NRRD0004\ntype: uint8\ndimension: 3\nspace: " << space
            << "\nsizes: 4 4 4\nspace directions: (0,-0.8,0) (1.2,0,0) (0,0,2.5)\nspace origin: "
               "(-120,35.5,10)\nencoding: raw\n\n"
            << std::string(64, '\x40');
        out.close();
        Volume v = loadVolume({.spec = file.string()});
        EXPECT_EQ(v.physicalFrame, space);
        glm::dvec4 expected[4] = {{0, -0.8, 0, 0}, {1.2, 0, 0, 0}, {0, 0, 2.5, 0}, {-120, 35.5, 10, 1}};
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r)
                EXPECT_NEAR(v.indexToPhysical[c][r], expected[c][r], 1e-6) << space << " " << c << "," << r;
    }
    std::string data = sharedDataDir();
    if (data.empty()) GTEST_SKIP() << "no ../shared/data";
    Volume ct = loadVolume({.spec = data + "/ct_chest_pancreas_dicom/series"});
    EXPECT_EQ(ct.physicalFrame, "LPS");
    double first = ct.indexToPhysical[3].z, last = (ct.indexToPhysical * glm::dvec4(0, 0, 133, 1)).z;
    EXPECT_NEAR(std::min(first, last), 85.91, 0.01);
    EXPECT_NEAR(std::max(first, last), 484.91, 0.01);
}

// The preview's moved and tilted plane: moved along its own normal, by the given distance.
TEST(Clipping, MovedPlaneShiftsAlongItsNormal) {
    glm::dvec4 p(0.0, 0.0, 2.0, -10.0); // z >= 5
    glm::dvec4 moved = render::movedPlane(p, 3.0, glm::dvec2(0.0));
    EXPECT_NEAR(moved.z, 1.0, 1e-12);
    EXPECT_NEAR(-moved.w / moved.z, 8.0, 1e-9); // z >= 8
    glm::dvec4 tilted = render::movedPlane(p, 0.0, glm::dvec2(90.0, 0.0));
    EXPECT_NEAR(std::abs(tilted.z), 0.0, 1e-9) << "a quarter turn lays the normal in the xy plane";
}

// Bad cuts are input errors naming the option (exit 2 through the CLI).
TEST(Clipping, BadCutsAreInputErrors) {
    expectInputError([] { render::parseClipBox("0,0,0,1,1"); }, {"--clip-box", "X0,Y0,Z0,X1,Y1,Z1"});
    expectInputError([] { render::parseClipBox("0,0,0,1,nan,1"); }, {"--clip-box", "finite"});
    expectInputError([] { render::parseClipBox("0,0,5,1,1,5"); }, {"--clip-box", "below"});
    expectInputError([] { render::parseClipPlane("0,0,0,1"); }, {"--clip-plane", "normal"});
    expectInputError([] { render::parseClipPlane("1,0,0,inf"); }, {"--clip-plane", "finite"});
    expectInputError([] { render::parseClipPlane("1,0,0,2,3"); }, {"--clip-plane", "A,B,C,D"});
    render::ClipOptions many;
    many.planes.assign(7, glm::dvec4(1, 0, 0, 0));
    expectInputError([&] { render::validateClip(many); }, {"7 clip planes", "at most 6"});
    auto r = runCommand(std::string(STEREOCAST_BIN_DIR) +
                        "/stereocast-render --width 16 --height 16 --clip-plane 1,2 --quiet --out " +
                        tempDir("clip").string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--clip-plane '1,2'"), std::string::npos) << r.output;
}

} // namespace
} // namespace sc::test
