// The pipeline layer: every embedded SPIR-V variant declares exactly the bindings of its program's
// one list (read back by reflection), the writer and pipeline creation refuse mismatches, the cache
// creates each key once, and a renderer resized to another L or size keeps its scene and pipelines
// and renders what a new renderer renders. Also the image expectation's failure output.
#include "scene.hpp"
#include "vk/spirv_reflect.hpp"
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <gtest/gtest-spi.h>
#include <map>
#include <optional>
#include <set>

namespace sc::test {
namespace {

using render::Program;

// The bindings each program's GLSL declares, by its header's numbers (an independent statement of
// raycast.comp, fused.comp and composite.comp).
std::map<std::uint32_t, vk::DescriptorType> declared(Program p) {
    using D = vk::DescriptorType;
    switch (p) {
    case Program::Raycast:
        return {{0, D::eUniformBuffer},  {1, D::eCombinedImageSampler}, {2, D::eCombinedImageSampler},
                {3, D::eStorageImage},   {8, D::eUniformBuffer},        {9, D::eCombinedImageSampler},
                {10, D::eStorageBuffer}, {12, D::eStorageImage},        {13, D::eStorageImage}};
    case Program::RaycastLayers:
        return {{0, D::eUniformBuffer},        {1, D::eCombinedImageSampler}, {2, D::eCombinedImageSampler},
                {3, D::eStorageImage},         {4, D::eStorageImage},         {5, D::eStorageBuffer},
                {6, D::eStorageImage},         {7, D::eStorageBuffer},        {8, D::eUniformBuffer},
                {9, D::eCombinedImageSampler}, {10, D::eStorageBuffer},       {12, D::eStorageImage},
                {13, D::eStorageImage}};
    case Program::Fused:
    case Program::FusedSubpixel:
        return {{0, D::eUniformBuffer}, {1, D::eCombinedImageSampler}, {2, D::eCombinedImageSampler},
                {3, D::eStorageImage},  {4, D::eUniformBuffer},        {5, D::eCombinedImageSampler},
                {6, D::eStorageImage},  {7, D::eStorageImage},         {8, D::eStorageBuffer},
                {9, D::eStorageImage}};
    case Program::Composite:
        return {{0, D::eUniformBuffer}, {1, D::eStorageImage},  {2, D::eStorageImage},
                {3, D::eStorageImage},  {4, D::eStorageBuffer}, {6, D::eStorageImage}};
    case Program::RaycastRecast:
        return {{0, D::eUniformBuffer},  {1, D::eCombinedImageSampler}, {2, D::eCombinedImageSampler},
                {3, D::eStorageImage},   {8, D::eUniformBuffer},        {9, D::eCombinedImageSampler},
                {10, D::eStorageBuffer}, {11, D::eStorageBuffer},       {12, D::eStorageImage},
                {13, D::eStorageImage}};
    case Program::CompositeHybrid:
        return {{0, D::eUniformBuffer}, {1, D::eStorageImage},  {2, D::eStorageImage}, {3, D::eStorageImage},
                {4, D::eStorageBuffer}, {5, D::eStorageBuffer}, {6, D::eStorageImage}};
    case Program::MeshVertex: // mesh.vert reads the view uniforms only
        return {{0, D::eUniformBuffer}};
    case Program::MeshFragment:
        return {{0, D::eUniformBuffer}, {1, D::eCombinedImageSampler}};
    case Program::HudVertex: // hud.vert reads push constants only
        return {};
    case Program::HudFragment:
    case Program::ImGuiFragment:
        return {{0, D::eCombinedImageSampler}};
    case Program::ImGuiVertex: // imgui.vert reads push constants and attributes only
        return {};
    }
    return {};
}

TEST(Pipelines, EveryVariantDeclaresItsProgramsBindings) {
    std::set<Program> seen;
    for (const auto& s : shader::embeddedShaders()) {
        seen.insert(s.variant.program);
        std::map<std::uint32_t, vk::DescriptorType> got;
        for (const auto& b : gpu::reflectBindings(s.code, std::string(s.name))) {
            EXPECT_EQ(b.set, 0u) << s.name;
            got[b.binding] = b.type;
        }
        EXPECT_EQ(got, declared(s.variant.program)) << s.name;
        std::map<std::uint32_t, vk::DescriptorType> listed;
        for (const auto& b : render::programBindings(s.variant.program))
            listed[b.binding] = render::descriptorType(b.slot);
        if (s.variant.program == Program::MeshVertex) // one list serves both stages of the surface pass
            listed.erase(1);
        if (s.variant.program == Program::HudVertex || s.variant.program == Program::ImGuiVertex)
            listed.erase(0); // likewise the panel's and its ImGui renderer's
        EXPECT_EQ(listed, got) << s.name << ": the program's binding list and its SPIR-V disagree";
    }
    EXPECT_EQ(seen.size(), std::size_t(shader::kProgramCount));
    // 6 shading variants x (raycast, layers, recast, fused) x skip on/off, sub-pixel without skip,
    // each for the three volume layouts (a 3D texture, 8- and 16-bit voxel cubes); composite and its
    // hybrid variant, the surface pass's two stages, the panel composite's two and its ImGui
    // renderer's two.
    EXPECT_EQ(shader::embeddedShaders().size(), 3u * (6u * 4u * 2u + 6u) + 2u + 2u + 2u + 2u);
    using L = shader::VolumeLayout;
    for (L layout : {L::Texture3D, L::Cubes8, L::Cubes16}) {
        EXPECT_NE(shader::findShader({Program::Fused, SHADING_PHONG, true, layout}), nullptr);
        EXPECT_NE(shader::findShader({Program::RaycastRecast, SHADING_RANDOM, false, layout}), nullptr);
        EXPECT_EQ(shader::findShader({Program::FusedSubpixel, SHADING_PHONG, true, layout}), nullptr);
    }
    EXPECT_EQ(shader::findShader({Program::Composite, 0, false, L::Cubes8}), nullptr);
}

TEST(Pipelines, ReflectionRefusesMalformedCode) {
    const std::uint32_t junk[] = {1, 2, 3, 4, 5, 6};
    EXPECT_THROW(gpu::reflectBindings(junk, "junk"), Error);
    auto code = shader::findShader({Program::Composite})->code;
    std::size_t at = 5; // the first instruction after the header, then the one nearest half way
    while (at < code.size() / 2)
        at += code[at] >> 16;
    std::vector<std::uint32_t> cut(code.begin(), code.begin() + std::ptrdiff_t(at) + 1);
    cut.back() = 0xFFFF0000u | 71u; // an instruction claiming more words than remain
    EXPECT_THROW(gpu::reflectBindings(cut, "cut"), Error);
}

class PipelineChecks : public GpuTest {};

TEST_F(PipelineChecks, WriterAndPipelineRefuseMismatches) {
    using D = vk::DescriptorType;
    const gpu::Binding two[] = {{0, D::eUniformBuffer}, {1, D::eStorageImage}};
    gpu::PipelineLayout layout(context(), "test-layout", two, 0);
    gpu::Buffer ubo(context(), 64, vk::BufferUsageFlagBits::eUniformBuffer, true, "test-ubo");
    gpu::DescriptorPool pool(context(), std::vector<const gpu::PipelineLayout*>{&layout}, "test-pool");
    vk::DescriptorSet set = pool.allocate(layout, "test-set");
    auto internal = [](auto f) {
        try {
            f();
            ADD_FAILURE() << "no error";
        } catch (const Error& e) {
            EXPECT_EQ(e.kind(), ErrorKind::Internal) << e.what();
        }
    };
    internal([&] { gpu::DescriptorWriter(set, layout).storageBuffer(0, ubo); });           // wrong type
    internal([&] { gpu::DescriptorWriter(set, layout).uniform(5, ubo); });                 // no such binding
    internal([&] { gpu::DescriptorWriter(set, layout).uniform(0, ubo).uniform(0, ubo); }); // twice
    internal(
        [&] { gpu::DescriptorWriter(set, layout).uniform(0, ubo).commit(context()); }); // binding 1 unwritten
    // The composite shader declares five bindings; a layout of two cannot run it.
    internal([&] {
        gpu::ComputePipeline(context(), "composite", shader::findShader({Program::Composite})->code, layout);
    });
}

// A set with more descriptors of a kind than the device offers a stage is refused as a device limit
// (exit code 2), before Vulkan sees it: one storage image past maxPerStageDescriptorStorageImages,
// and every program's own set fits.
TEST_F(PipelineChecks, LayoutPastTheStageLimitsIsRefused) {
    using D = vk::DescriptorType;
    std::uint32_t limit = context().limits().maxPerStageDescriptorStorageImages;
    if (limit > 4096) GTEST_SKIP() << "the device offers " << limit << " storage images a stage";
    std::vector<gpu::Binding> many;
    for (std::uint32_t b = 0; b <= limit; ++b)
        many.push_back({b, D::eStorageImage});
    try {
        gpu::PipelineLayout layout(context(), "too-many", many, 0);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::DeviceLimit) << e.what();
        EXPECT_NE(std::string(e.what()).find("storage images"), std::string::npos) << e.what();
    }
    many.pop_back();
    EXPECT_NO_THROW(gpu::PipelineLayout(context(), "as-many", many, 0));
    for (int p = 0; p < shader::kProgramCount; ++p)
        EXPECT_NO_THROW(render::graphicsLayout(context(), Program(p))) << p;
}

// An array uploaded a run of layers at a time (the voxel cubes' upload) holds every layer's texels,
// the last run shorter than the others, under the validation layer's synchronization checks.
TEST_F(PipelineChecks, ArraysUploadInRunsOfLayers) {
    const std::uint32_t width = 5, height = 3, layers = 7;
    gpu::Image image(context(),
                     {.kind = gpu::ImageKind::e2DArray,
                      .format = vk::Format::eR32Uint,
                      .extent = {width, height, 1},
                      .layers = layers,
                      .usage = vk::ImageUsageFlagBits::eStorage | vk::ImageUsageFlagBits::eTransferDst |
                               vk::ImageUsageFlagBits::eTransferSrc},
                     "runs");
    std::vector<std::uint32_t> runs;
    gpu::uploadImageLayers(
        context(), image, 3,
        [&](std::uint32_t first, std::uint32_t count, std::span<std::byte> out) {
            runs.push_back(count);
            ASSERT_EQ(out.size(), std::size_t(count) * width * height * 4);
            for (std::uint32_t i = 0; i < count * width * height; ++i) {
                std::uint32_t value = first * 1000 + i;
                std::memcpy(&out[4 * i], &value, 4);
            }
        },
        vk::ImageLayout::eGeneral);
    EXPECT_EQ(runs, (std::vector<std::uint32_t>{3, 3, 1}));
    auto bytes = gpu::downloadImage(context(), image);
    ASSERT_EQ(bytes.size(), std::size_t(layers) * width * height * 4);
    for (std::uint32_t layer = 0; layer < layers; ++layer)
        for (std::uint32_t t = 0; t < width * height; ++t) {
            std::uint32_t got;
            std::memcpy(&got, &bytes[4 * (layer * width * height + t)], 4);
            std::uint32_t first = layer / 3 * 3;
            EXPECT_EQ(got, first * 1000 + (layer - first) * width * height + t) << layer << " " << t;
        }
}

TEST_F(PipelineChecks, ResizeKeepsSceneAndPipelines) {
    Scene s;
    s.volume = "marschner-lobb";
    s.tf = "phantom";
    s.size = 64;
    s.angle = 30;
    SceneSetup small = setUp(s);
    bool fused = subgroupSize() >= 8; // fused.comp's workgroups of 8 must be one subgroup
    auto tr = makeRenderer(s, small, fused);
    render::Renderer& r = tr->renderer;
    r.render(render::Mode::Layers, small.frame);
    if (fused) r.render(render::Mode::Fused, small.frame);
    std::size_t created = pipelines().pipelinesCreated();
    // Another size and L (the fused ring keeps its size class: the window stays under 48 columns).
    Scene t = s;
    t.size = 96;
    t.layers = small.rig.layers() + 3;
    SceneSetup large = setUp(t);
    r.resize(render::rendererOptionsFor(large.rig, true, fused, t.init));
    r.render(render::Mode::Layers, large.frame);
    ImageRGBA right = r.readRight(render::Mode::Layers), left = r.readLeft();
    EXPECT_EQ(tr->scene.volumeUploads(), 1u);
    EXPECT_EQ(r.options().layers, t.layers.value());
    if (fused) {
        EXPECT_EQ(r.fusedRing(), render::fusedRingFor(context(), r.options().maxWindow).slots);
    }
    EXPECT_LE(pipelines().pipelinesCreated(), created + 1) << "a resize recompiled the ray casters";
    auto fresh = makeRenderer(t, large, fused);
    fresh->renderer.render(render::Mode::Layers, large.frame);
    EXPECT_IMAGE_NEAR(right, fresh->renderer.readRight(render::Mode::Layers), 0.0);
    EXPECT_IMAGE_NEAR(left, fresh->renderer.readLeft(), 0.0);
}

// The preview's zoom moves the rig without new targets: the targets it builds must hold the guard
// band and the fused window of its rig at any distance. Those of the rig at one distance do not.
TEST(RendererOptions, AnyDistanceHoldsEveryZoom) {
    for (const char* hmd : {"vive", "paper"}) {
        auto profile = stereo::loadHmdProfile(hmd);
        stereo::RigOptions ro;
        ro.width = 1080, ro.height = 1200;
        stereo::StereoRig base(profile, ro);
        ro.nearPlane = base.nearPlane(), ro.layers = base.layers();
        auto at = [&](double zoom) {
            stereo::RigOptions z = ro;
            z.distance = base.distance() * zoom;
            return stereo::StereoRig(profile, z);
        };
        for (double built : {0.3, 1.0, 5.0}) {
            auto o = render::rendererOptionsForAnyDistance(at(built), true, true);
            for (double zoom : {0.3, 0.53, 1.0, 2.0, 5.0, 20.0}) {
                auto w = at(zoom).boundingWindow();
                EXPECT_LE(w.castEnd - w.castBegin, int(o.castColumns))
                    << hmd << " built " << built << " zoom " << zoom;
                EXPECT_LE(w.hi - w.lo + 1, int(o.maxWindow)) << hmd << " built " << built << " zoom " << zoom;
            }
        }
        auto far = render::rendererOptionsFor(at(5.0), true, true);
        auto w = at(1.0).boundingWindow();
        EXPECT_GT(w.castEnd - w.castBegin, int(far.castColumns)) << hmd << ": the premise of the test";
    }
}

// A frame that casts more columns than the renderer was sized for is refused (the span records
// hold one texel per cast column), not cast past the end of its targets.
TEST_F(PipelineChecks, FrameWiderThanTheGuardBandIsRefused) {
    Scene nearer;
    nearer.hmd = "vive";
    nearer.size = 64;
    nearer.layers = 32;
    Scene farther = nearer;
    farther.distance = 6.0;
    SceneSetup nearSetup = setUp(nearer), farSetup = setUp(farther);
    ASSERT_EQ(nearSetup.rig.layers(), farSetup.rig.layers());
    auto tr = makeRenderer(farther, farSetup, false);
    tr->renderer.render(render::Mode::Layers, farSetup.frame);
    try {
        tr->renderer.render(render::Mode::Layers, nearSetup.frame);
        ADD_FAILURE() << "a frame wider than the guard band was cast";
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::Internal) << e.what();
        EXPECT_NE(std::string(e.what()).find("guard band"), std::string::npos) << e.what();
    }
}

TEST(ImageExpectation, FailureNamesTheLineAndKeepsTheImages) {
    ImageRGBA a(16, 16), b(16, 16);
    b.at(3, 4) = glm::vec4(0.5f);
    EXPECT_NONFATAL_FAILURE(EXPECT_IMAGE_NEAR(a, b, 0.25), "differs from b by up to 0.5");
    auto dir = tempDir("image-failures");
    bool found = false;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        found |=
            e.path().filename().string().find("FailureNamesTheLineAndKeepsTheImages") != std::string::npos &&
            e.path().filename().string().find("-diff.png") != std::string::npos;
    EXPECT_TRUE(found) << "no diff image in " << dir;
    EXPECT_IMAGE_NEAR(a, a, 0.0);
}

// llvmpipe's disk cache ignores LP_NATIVE_VECTOR_WIDTH (notes §26): each width gets a folder of its
// own, below the cache folder the environment names; a child process that inherits the result stays
// in it, and one without a width returns to the shared folder; the width reads as llvmpipe reads it.
TEST(ShaderCache, EachVectorWidthHasAFolderOfItsOwn) {
    struct SavedEnv {
        std::string name;
        std::optional<std::string> value;
        explicit SavedEnv(std::string n) : name(std::move(n)) {
            if (const char* v = std::getenv(name.c_str())) value = v;
        }
        ~SavedEnv() {
            if (value)
                ::setenv(name.c_str(), value->c_str(), 1);
            else
                ::unsetenv(name.c_str());
        }
    } width("LP_NATIVE_VECTOR_WIDTH"), cache("MESA_SHADER_CACHE_DIR");
    auto base = tempDir("shader-cache").lexically_normal();
    if (!base.has_filename()) base = base.parent_path();
    auto cacheDir = [] { return std::string(std::getenv("MESA_SHADER_CACHE_DIR")); };
    auto folder = [&](const char* name) { return (base / name).string(); };
    ::setenv("MESA_SHADER_CACHE_DIR", (base.string() + "/").c_str(), 1);
    ::setenv("LP_NATIVE_VECTOR_WIDTH", "512", 1);
    std::string wide = gpu::separateShaderCacheByVectorWidth();
    EXPECT_EQ(wide, folder("stereocast-lp512"));
    EXPECT_EQ(cacheDir(), wide);
    EXPECT_TRUE(std::filesystem::is_directory(wide));
    EXPECT_EQ(gpu::separateShaderCacheByVectorWidth(), wide)
        << "a second call (a child process) nests no deeper";
    ::setenv("LP_NATIVE_VECTOR_WIDTH", "0x80", 1); // llvmpipe reads it with strtol, base 0
    EXPECT_EQ(gpu::separateShaderCacheByVectorWidth(), folder("stereocast-lp128"))
        << "a child at another width leaves its parent's folder";
    for (const char* none : {"", "wide", "-512"}) {
        ::setenv("MESA_SHADER_CACHE_DIR", wide.c_str(), 1);
        ::setenv("LP_NATIVE_VECTOR_WIDTH", none, 1);
        EXPECT_EQ(gpu::separateShaderCacheByVectorWidth(), base.string()) << "'" << none << "'";
        EXPECT_EQ(cacheDir(), base.string()) << "a child without a width shares the cache again";
    }
    ::unsetenv("LP_NATIVE_VECTOR_WIDTH");
    EXPECT_EQ(gpu::separateShaderCacheByVectorWidth(), "") << "nothing to separate";
    EXPECT_EQ(cacheDir(), base.string());
    // A folder of the user's own that merely begins with the prefix is a base, not a width folder.
    ::setenv("MESA_SHADER_CACHE_DIR", folder("stereocast-lp-mine").c_str(), 1);
    ::setenv("LP_NATIVE_VECTOR_WIDTH", "256", 1);
    EXPECT_EQ(gpu::separateShaderCacheByVectorWidth(),
              (base / "stereocast-lp-mine" / "stereocast-lp256").string());
}

} // namespace
} // namespace sc::test
