#include "scene.hpp"
#include "io/image_io.hpp"
#include <cmath>

namespace sc::test {

double paperNearPlane() {
    return stereo::StereoRig::nearPlaneForLayers(stereo::loadHmdProfile("paper"), 1.0, 32);
}

Volume eightBit(const Volume& volume) {
    Volume v = volume;
    if (v.format == TexelFormat::R8) return v;
    v.format = TexelFormat::R8;
    v.texels8.resize(v.voxelCount());
    for (std::size_t i = 0; i < v.texels8.size(); ++i)
        v.texels8[i] = std::uint8_t((std::uint32_t(v.texels16[i]) * 255u + 32767u) / 65535u);
    v.texels16.clear();
    return v;
}

Volume occluderScene() {
    Volume v;
    v.name = "occluder";
    v.dims = glm::uvec3(64);
    v.texels8.assign(v.voxelCount(), 0);
    for (std::uint32_t z = 0; z < 64; ++z)
        for (std::uint32_t y = 8; y < 56; ++y)
            for (std::uint32_t x = 8; x < 56; ++x) {
                bool block = z >= 6 && z < 16 && x >= 26 && x < 38 && y >= 20 && y < 44;
                bool slab = z >= 46 && z < 58;
                if (block || slab) v.texels8[v.index(x, y, z)] = 255;
            }
    return v;
}

render::PipelineCache& pipelines() {
    static render::PipelineCache cache(context());
    return cache;
}

SceneSetup setUp(const Scene& s) {
    Volume volume = s.custom ? *s.custom : makeBuiltinVolume(s.volume, s.volume == "box" ? 0 : s.volumeSize);
    TransferFunction tf = TransferFunction::load(s.tf);
    stereo::RigOptions ro;
    ro.width = s.size;
    ro.height = s.height.value_or(s.size);
    ro.distance = s.distance;
    ro.nearPlane = s.nearPlane;
    ro.layers = s.layers;
    ro.radius = s.radius;
    stereo::StereoRig rig(stereo::loadHmdProfile(s.hmd), ro);
    render::FrameOptions fo;
    fo.angleDeg = s.angle;
    fo.background = s.background;
    fo.shading = s.shading;
    fo.skipEmpty = s.skipEmpty;
    fo.terminationOpacity = s.termination;
    fo.stepFactor = s.stepFactor;
    fo.clip = s.clip;
    fo.surfaces = s.surfaces;
    render::FrameSetup frame = render::makeFrame(rig, volume, fo);
    return {std::move(volume), std::move(tf), std::move(rig), frame};
}

std::unique_ptr<TestRenderer> makeRenderer(const Scene& s, const SceneSetup& setup, bool fused) {
    auto options = render::rendererOptionsFor(setup.rig, true, fused, s.init, s.countOverlap);
    if (fused && s.maxWindow) options.maxWindow = s.maxWindow;
    return std::make_unique<TestRenderer>(setup.volume, setup.tf, options);
}

::testing::AssertionResult ImageNear::operator()(const char* actualExpr, const char* expectedExpr,
                                                 const char*, const ImageRGBA& actual,
                                                 const ImageRGBA& expected, double tol) const {
    if (actual.width != expected.width || actual.height != expected.height)
        return ::testing::AssertionFailure()
               << actualExpr << " is " << actual.width << "x" << actual.height << ", " << expectedExpr << " "
               << expected.width << "x" << expected.height;
    ImageDiff d = compareImages(actual, expected, tol);
    if (d.maxAbs <= tol) return ::testing::AssertionSuccess();
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string stem = std::string(info ? info->test_suite_name() : "test") + "." +
                       (info ? info->name() : "") + "-" + std::filesystem::path(file).stem().string() + "-" +
                       std::to_string(line);
    for (char& c : stem)
        if (c == '/') c = '_';
    auto dir = tempDir("image-failures");
    ImageRGBA diff(actual.width, actual.height);
    for (std::size_t i = 0; i < diff.pixels.size(); ++i) {
        glm::vec4 e = glm::abs(actual.pixels[i] - expected.pixels[i]) / float(std::max(d.maxAbs, 1e-6));
        diff.pixels[i] = glm::vec4(glm::vec3(e) * (1.0f - e.a) + glm::vec3(e.a), 1.0f);
    }
    io::writePng(dir / (stem + "-actual.png"), actual);
    io::writePng(dir / (stem + "-expected.png"), expected);
    io::writePng(dir / (stem + "-diff.png"), diff);
    return ::testing::AssertionFailure()
           << file << ":" << line << ": " << actualExpr << " differs from " << expectedExpr << " by up to "
           << d.maxAbs << " (tolerance " << tol << ", " << 100.0 * d.fractionOver
           << "% of pixels over it); images: " << (dir / (stem + "-{actual,expected,diff}.png")).string();
}

} // namespace sc::test
