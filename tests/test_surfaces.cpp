// Surfaces (issue 13): meshes drawn into both eyes stop the rays there. Checked against the CPU
// oracle (rays intersected with every triangle), the synthesized right eye against the two-pass
// right eye with a mesh in front of, inside and behind the volume, and a sphere's disparity against
// the closed form of the rig's geometry.
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "render/cpu_oracle.hpp"
#include "render/surfaces.hpp"
#include "scene.hpp"
#include "support.hpp"
#include <glm/gtc/constants.hpp>

namespace sc::test {
namespace {

// A UV sphere in the volume's physical frame (the phantom's: index x 1).
mesh::Mesh sphereMesh(glm::vec3 centre, float radius, glm::vec4 color, int stacks = 24, int slices = 48) {
    mesh::Mesh m;
    m.file = "sphere";
    for (int a = 0; a <= stacks; ++a)
        for (int b = 0; b <= slices; ++b) {
            float theta = glm::pi<float>() * float(a) / float(stacks);
            float phi = 2.0f * glm::pi<float>() * float(b) / float(slices);
            glm::vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
            m.vertices.push_back({centre + radius * n, n, glm::vec2(0.0f)});
        }
    for (int a = 0; a < stacks; ++a)
        for (int b = 0; b < slices; ++b) {
            std::uint32_t i0 = std::uint32_t(a * (slices + 1) + b), i1 = i0 + 1,
                          i2 = i0 + std::uint32_t(slices + 1), i3 = i2 + 1;
            m.indices.insert(m.indices.end(), {i0, i2, i1, i1, i2, i3});
        }
    m.materials.push_back({"sphere", color});
    m.draws.push_back({0, std::uint32_t(m.indices.size()), 0});
    m.boundsLo = glm::dvec3(centre - radius), m.boundsHi = glm::dvec3(centre + radius);
    return m;
}

struct SurfaceFrames {
    ImageRGBA left, reference, layers, hybrid, fused, fusedLeft, oracleLeft, oracleRight;
};

SurfaceFrames renderWithMeshes(Scene s, const std::vector<mesh::Mesh>& meshes, bool oracle) {
    s.surfaces = true;
    SceneSetup setup = setUp(s);
    auto options = render::rendererOptionsFor(setup.rig, true, true, s.init);
    options.surfaces = true;
    TestRenderer tr(setup.volume, setup.tf, options);
    render::SurfaceScene surfaces(context(), meshes);
    tr.renderer.setSurfaces(&surfaces);
    SurfaceFrames f;
    tr.renderer.render(render::Mode::TwoPass, setup.frame);
    tr.renderer.render(render::Mode::Layers, setup.frame);
    tr.renderer.render(render::Mode::Hybrid, setup.frame);
    tr.renderer.render(render::Mode::Fused, setup.frame);
    f.fused = tr.renderer.readRight(render::Mode::Fused);
    f.fusedLeft = tr.renderer.readLeft();
    tr.renderer.render(render::Mode::TwoPass, setup.frame); // readLeft below: the two-pass left eye
    f.left = tr.renderer.readLeft();
    f.reference = tr.renderer.readRight(render::Mode::TwoPass);
    f.layers = tr.renderer.readRight(render::Mode::Layers);
    f.hybrid = tr.renderer.readRight(render::Mode::Hybrid);
    if (oracle) {
        f.oracleLeft = render::castEyeCpu(setup.frame, 0, setup.volume, setup.tf, meshes);
        f.oracleRight = render::castEyeCpu(setup.frame, 1, setup.volume, setup.tf, meshes);
    }
    return f;
}

// Where the driver would crash drawing (llvmpipe, LLVM 15, 512-bit vectors), the reason to skip.
std::optional<std::string> drawingRefused() {
    try {
        context().requireDrawing("the surface tests");
    } catch (const Error& e) {
        return std::string(e.what());
    }
    return std::nullopt;
}

#define SKIP_WHERE_DRAWING_CRASHES()                                                                         \
    do {                                                                                                     \
        if (auto why = drawingRefused()) GTEST_SKIP() << *why;                                               \
    } while (false)

double opaqueShare(const ImageRGBA& image) {
    return alphaShare(image, 0.999f);
}

// Spheres in front of the phantom and inside it (cutting its shells), unshaded, lit, and cut with
// --clip-meshes: both eyes of the two-pass frame agree with the oracle, up to the pixels on a
// silhouette, where rasterization and the oracle's exact intersection may take either side.
TEST_F(GpuTest, SurfacesMatchTheCpuOracle) {
    SKIP_WHERE_DRAWING_CRASHES();
    std::vector<mesh::Mesh> meshes = {sphereMesh({24, 30, -6}, 8, {0.9f, 0.5f, 0.3f, 1}),
                                      sphereMesh({38, 34, 32}, 14, {0.3f, 0.7f, 0.9f, 1})};
    for (int variant = 0; variant < 3; ++variant) {
        Scene s;
        s.size = 96;
        s.angle = 20.0;
        s.shading.model = variant == 1 ? render::ShadingModel::Phong : render::ShadingModel::None;
        if (variant == 2) { // --clip-meshes: the cut opens the volume and the spheres alike
            s.clip.planes.push_back(glm::dvec4(-1.0, 0.2, 0.0, 33.0));
            s.clip.meshes = true;
        }
        SurfaceFrames f = renderWithMeshes(s, meshes, true);
        for (int eye = 0; eye < 2; ++eye) {
            const ImageRGBA& gpu = eye ? f.reference : f.left;
            const ImageRGBA& cpu = eye ? f.oracleRight : f.oracleLeft;
            ImageDiff d = compareImages(gpu, cpu, 0.02);
            EXPECT_LT(d.fractionOver, 0.02) << "eye " << eye;
            EXPECT_LT(d.meanAbs, 0.004) << "eye " << eye;
            EXPECT_GT(opaqueShare(cpu), 0.015) << "the spheres must be in view";
        }
    }
}

// The synthesized right eye stops at the right eye's own surfaces: against the two-pass right eye
// with the same mesh in front of, inside and behind the volume, the default path keeps its fidelity,
// and the layers and fused modes theirs; the fused left eye is the two-pass left eye.
TEST_F(GpuTest, SynthesizedEyeStopsAtItsOwnSurface) {
    SKIP_WHERE_DRAWING_CRASHES();
    const glm::vec3 centres[] = {{30, 32, -8}, {36, 30, 30}, {32, 32, 76}};
    for (const auto& c : centres) {
        Scene s;
        s.size = 128;
        s.angle = 0.0;
        SurfaceFrames f = renderWithMeshes(s, {sphereMesh(c, 12, {0.8f, 0.8f, 0.7f, 1})}, false);
        double hybridHoles = metrics::holes(f.hybrid, f.reference).over25;
        double hybridDssim = metrics::dssim(f.hybrid, f.reference).dssim;
        double layersHoles = metrics::holes(f.layers, f.reference).over25;
        EXPECT_LT(hybridHoles, 0.002) << "sphere at z " << c.z;
        EXPECT_LT(hybridDssim, 0.005) << "sphere at z " << c.z;
        EXPECT_LT(layersHoles, 0.05) << "sphere at z " << c.z;
        EXPECT_LT(metrics::holes(f.fused, f.reference).over25, 0.05) << "fused, sphere at z " << c.z;
        EXPECT_LT(metrics::dssim(f.fused, f.reference).dssim, 0.03) << "fused, sphere at z " << c.z;
        EXPECT_LT(compareImages(f.fusedLeft, f.left, 0.02).fractionOver, 0.001)
            << "fused left eye, z " << c.z;
        EXPECT_GT(opaqueShare(f.reference), 0.002) << "sphere at z " << c.z;
    }
}

// A sphere alone (a transparent volume): its centre's column in each eye, measured as the centroid of
// its opaque pixels, is where the rig's geometry puts it (eye position, tangents), within half a pixel.
TEST_F(GpuTest, SphereDisparityIsTheClosedForm) {
    SKIP_WHERE_DRAWING_CRASHES();
    Scene s;
    s.size = 128;
    s.custom = makeBuiltinVolume("phantom", 64);
    std::fill(s.custom->texels8.begin(), s.custom->texels8.end(), 0); // empty: the sphere alone
    glm::vec3 centre(32, 32, 8);
    SurfaceFrames f = renderWithMeshes(s, {sphereMesh(centre, 6, {1, 1, 1, 1}, 48, 96)}, false);
    s.surfaces = true;
    SceneSetup setup = setUp(s);
    for (int eye = 0; eye < 2; ++eye) {
        const ImageRGBA& img = eye ? f.reference : f.left;
        double sum = 0, count = 0;
        for (std::uint32_t y = 0; y < img.height; ++y)
            for (std::uint32_t x = 0; x < img.width; ++x)
                if (img.at(x, y).a > 0.999f) sum += x + 0.5, count += 1;
        ASSERT_GT(count, 20.0);
        // Closed form: the centre in head space, seen from the eye's position through its tangents.
        glm::dvec3 head =
            glm::dvec3(setup.frame.textureToHead * glm::dvec4((glm::dvec3(centre) + 0.5) / 64.0, 1.0)) -
            setup.rig.eyePosition(eye);
        const auto& t = setup.rig.tangents(eye);
        double column = (head.x / head.z - t.left) / (t.right - t.left) * double(img.width);
        // A sphere's image is an ellipse whose centroid lies off the projected centre by about
        // (r/z)^2 of its offset from the axis: well under a pixel here.
        EXPECT_NEAR(sum / count, column, 0.5) << "eye " << eye;
    }
}

} // namespace
} // namespace sc::test
