// glTF surfaces (issue 13): the shared skull loads in the head CT's frame and lies on its bone; the
// geometry a file may describe (strips, fans, node transforms, units, missing normals) arrives as the
// closed form says; and every malformed file is an input error naming it and the reason.
#include "mesh/mesh.hpp"
#include "support.hpp"
#include "volume/load.hpp"
#include <algorithm>
#include <cstring>
#include <fstream>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

namespace sc::test {
namespace {

namespace fs = std::filesystem;

// Data value of the volume at a physical position (trilinear, in the data's units).
double valueAt(const Volume& v, const glm::dmat4& physicalToIndex, glm::dvec3 x) {
    glm::dvec3 i = glm::dvec3(physicalToIndex * glm::dvec4(x, 1.0));
    glm::ivec3 b = glm::clamp(glm::ivec3(glm::floor(i)), glm::ivec3(0), glm::ivec3(v.dims) - 2);
    glm::dvec3 f = glm::clamp(i - glm::dvec3(b), 0.0, 1.0);
    double s = 0;
    for (int c = 0; c < 8; ++c) {
        glm::ivec3 o(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        double w = (o.x ? f.x : 1 - f.x) * (o.y ? f.y : 1 - f.y) * (o.z ? f.z : 1 - f.z);
        s += w * v.texel(std::uint32_t(b.x + o.x), std::uint32_t(b.y + o.y), std::uint32_t(b.z + o.z));
    }
    return v.valueMin + s * (v.valueMax - v.valueMin);
}

// The shared skull (README: the 300 HU isosurface of the head CT, smoothed and decimated; bounds
// x 0.056-0.195, y 0.016-0.214, z 0-0.156 m) sits on the CT's bone: the CT's value at its vertices
// is near 300 HU, where a surface shifted by a few voxels would read air or dense bone.
TEST(Mesh, SkullLiesOnTheHeadCtsBone) {
    std::string data = sharedDataDir();
    if (data.empty()) GTEST_SKIP() << "no ../shared/data";
    mesh::Mesh m = mesh::loadGltf(data + "/meshes/ct0051_skull.glb");
    EXPECT_EQ(m.triangles(), 99959u);
    EXPECT_NEAR(m.boundsLo.x, 56.0, 1.0);
    EXPECT_NEAR(m.boundsHi.x, 195.0, 1.0);
    EXPECT_NEAR(m.boundsLo.y, 16.0, 1.0);
    EXPECT_NEAR(m.boundsHi.y, 214.0, 1.0);
    EXPECT_NEAR(m.boundsLo.z, 0.0, 1.0);
    EXPECT_NEAR(m.boundsHi.z, 156.0, 1.0);
    for (std::size_t k = 0; k < m.vertices.size(); k += 97)
        EXPECT_NEAR(glm::length(m.vertices[k].normal), 1.0, 1e-3);
    Volume ct = loadVolume({.spec = data + "/ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr"});
    glm::dmat4 toIndex = glm::inverse(ct.indexToPhysical);
    std::vector<double> hu;
    for (std::size_t k = 0; k < m.vertices.size(); k += 7)
        hu.push_back(valueAt(ct, toIndex, glm::dvec3(m.vertices[k].position)));
    std::sort(hu.begin(), hu.end());
    double median = hu[hu.size() / 2], p25 = hu[hu.size() / 4], p75 = hu[3 * hu.size() / 4];
    std::printf("skull vertices in the CT: HU p25 %.0f, median %.0f, p75 %.0f\n", p25, median, p75);
    EXPECT_NEAR(median, 300.0, 150.0);
    EXPECT_GT(p25, -300.0);
    EXPECT_LT(p75, 900.0);
    // Shifted by 4 voxels along x, the same vertices no longer sit on the isosurface.
    std::vector<double> shifted;
    for (std::size_t k = 0; k < m.vertices.size(); k += 7)
        shifted.push_back(std::abs(
            valueAt(ct, toIndex, glm::dvec3(m.vertices[k].position) + glm::dvec3(4.0, 0, 0)) - 300.0));
    std::sort(shifted.begin(), shifted.end());
    std::vector<double> onSurface;
    for (double h : hu)
        onSurface.push_back(std::abs(h - 300.0));
    std::sort(onSurface.begin(), onSurface.end());
    EXPECT_GT(shifted[shifted.size() / 2], 2.0 * onSurface[onSurface.size() / 2]);
}

// A glTF file written by the test: `json` plus its buffer as an external .bin beside it.
struct GltfFile {
    nlohmann::json json;
    std::vector<std::uint8_t> buffer;

    // Appends data to the buffer and adds a view and an accessor for it; returns the accessor.
    int add(const void* data, std::size_t bytes, int componentType, const char* type, std::size_t count) {
        std::size_t offset = buffer.size();
        buffer.resize(offset + bytes);
        std::memcpy(buffer.data() + offset, data, bytes);
        json["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
        json["accessors"].push_back({{"bufferView", json["bufferViews"].size() - 1},
                                     {"componentType", componentType},
                                     {"type", type},
                                     {"count", count}});
        return int(json["accessors"].size() - 1);
    }
    fs::path write(const std::string& name) {
        fs::path dir = tempDir("mesh");
        json["asset"] = {{"version", "2.0"}};
        json["buffers"] = {{{"uri", name + ".bin"}, {"byteLength", buffer.size()}}};
        std::ofstream(dir / (name + ".bin"), std::ios::binary)
            .write(reinterpret_cast<const char*>(buffer.data()), std::streamsize(buffer.size()));
        std::ofstream(dir / (name + ".gltf")) << json.dump();
        return dir / (name + ".gltf");
    }
};

constexpr int kFloat = 5126, kUint = 5125;

// One primitive of `mode` over `positions` (and `indices` when given) under one node.
GltfFile primitiveFile(const std::vector<glm::vec3>& positions, const std::vector<std::uint32_t>& indices,
                       int mode, nlohmann::json node = nlohmann::json::object()) {
    GltfFile f;
    int pos = f.add(positions.data(), positions.size() * 12, kFloat, "VEC3", positions.size());
    nlohmann::json primitive = {{"attributes", {{"POSITION", pos}}}, {"mode", mode}};
    if (!indices.empty())
        primitive["indices"] = f.add(indices.data(), indices.size() * 4, kUint, "SCALAR", indices.size());
    f.json["meshes"] = {{{"primitives", {primitive}}}};
    node["mesh"] = 0;
    f.json["nodes"] = {node};
    f.json["scenes"] = {{{"nodes", {0}}}};
    f.json["scene"] = 0;
    return f;
}

const std::vector<glm::vec3> kQuad = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};

// Strips and fans become triangle lists; node transforms (TRS) and the units scale positions;
// normals the file leaves out are computed (the quad's: +-z).
TEST(Mesh, GeometryArrivesAsTheFileDescribesIt) {
    auto strip = mesh::loadGltf(primitiveFile(kQuad, {}, 5).write("strip"), mesh::Units::Millimetres);
    ASSERT_EQ(strip.triangles(), 2u);
    EXPECT_EQ(strip.indices, (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2}));
    for (const auto& v : strip.vertices)
        EXPECT_NEAR(std::abs(v.normal.z), 1.0, 1e-6);
    auto fan = mesh::loadGltf(primitiveFile(kQuad, {0, 1, 3, 2}, 6).write("fan"), mesh::Units::Millimetres);
    EXPECT_EQ(fan.indices, (std::vector<std::uint32_t>{0, 1, 3, 0, 3, 2}));
    nlohmann::json node = {{"translation", {0.01, 0.0, 0.0}}, {"scale", {2.0, 2.0, 2.0}}};
    auto moved = mesh::loadGltf(primitiveFile(kQuad, {0, 1, 2}, 4, node).write("moved")); // metres -> mm
    ASSERT_EQ(moved.triangles(), 1u);
    EXPECT_NEAR(moved.vertices[1].position.x, 10.0 + 2000.0, 1e-3);
    EXPECT_NEAR(moved.boundsHi.y, 2000.0, 1e-3);
}

// tests/data/gltf (tests/data/gltf/make.py): a .glb with an embedded PNG and a MASK material, and a
// .gltf whose buffer is a data URI.
TEST(Mesh, MaterialsTexturesAndEmbeddedData) {
    fs::path dir = fs::path(STEREOCAST_SOURCE_DIR) / "tests/data/gltf";
    auto quad = mesh::loadGltf(dir / "quad.glb");
    ASSERT_EQ(quad.triangles(), 2u);
    ASSERT_EQ(quad.textures.size(), 1u);
    EXPECT_EQ(quad.textures[0].width, 2u);
    EXPECT_EQ(quad.textures[0].rgba[4 * 3 + 3], 128) << "the PNG's fourth texel is half transparent";
    const auto& m = quad.materials[quad.draws[0].material];
    EXPECT_EQ(m.alphaMode, mesh::AlphaMode::Mask);
    EXPECT_FLOAT_EQ(m.alphaCutoff, 0.4f);
    EXPECT_FLOAT_EQ(m.baseColor.y, 0.9f);
    EXPECT_EQ(m.texture, 0);
    EXPECT_NEAR(quad.boundsLo.x, 1.0, 1e-4) << "node translation 1 mm";
    EXPECT_NEAR(quad.vertices[3].uv.x, 1.0f, 1e-6);
    auto strip = mesh::loadGltf(dir / "strip.gltf");
    EXPECT_EQ(strip.triangles(), 2u);
    EXPECT_NEAR(strip.boundsHi.y, 10.0, 1e-4);
}

// Malformed files: each an input error naming the file and the reason, nothing read out of bounds.
TEST(Mesh, MalformedFilesAreInputErrors) {
    auto expectRefused = [](const fs::path& file, const std::string& reason) {
        expectInputError([&] { mesh::loadGltf(file); }, {file.filename().string(), reason});
    };
    expectRefused(primitiveFile(kQuad, {0, 1, 7}, 4).write("index-past"), "index 7 past the 4 vertices");
    float inf = std::numeric_limits<float>::infinity();
    expectRefused(primitiveFile({{0, 0, 0}, {inf, 0, 0}, {0, 1, 0}}, {}, 4).write("infinite"),
                  "non-finite position");
    expectRefused(primitiveFile({{0, 0, 0}, {std::nanf(""), 0, 0}, {0, 1, 0}}, {}, 4).write("nan"),
                  "non-finite position");
    GltfFile cycle = primitiveFile(kQuad, {0, 1, 2}, 4);
    cycle.json["nodes"][0]["children"] = {1};
    cycle.json["nodes"].push_back({{"children", {0}}});
    expectRefused(cycle.write("cycle"), "cycle");
    for (const char* ext : {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}) {
        GltfFile compressed = primitiveFile(kQuad, {0, 1, 2}, 4);
        compressed.json["extensionsRequired"] = {ext};
        compressed.json["extensionsUsed"] = {ext};
        expectRefused(compressed.write(ext), ext);
    }
    GltfFile missing = primitiveFile(kQuad, {0, 1, 2}, 4);
    fs::path missingFile = missing.write("missing-buffer");
    fs::remove(missingFile.parent_path() / "missing-buffer.bin");
    expectRefused(missingFile, "missing-buffer.bin");
    GltfFile texture = primitiveFile(kQuad, {0, 1, 2}, 4);
    texture.json["meshes"][0]["primitives"][0]["material"] = 0;
    texture.json["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    texture.json["textures"] = {{{"source", 0}}};
    texture.json["images"] = {{{"uri", "no-such.png"}}};
    expectRefused(texture.write("missing-texture"), "no-such.png");
    // An image whose buffer view runs past its buffer: tinygltf handed it to stb_image unchecked,
    // which read past the end (fuzz_gltf; tests/data/gltf/fuzz-image-view-past-buffer.glb).
    GltfFile image = primitiveFile(kQuad, {0, 1, 2}, 4);
    image.json["meshes"][0]["primitives"][0]["material"] = 0;
    image.json["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    image.json["textures"] = {{{"source", 0}}};
    image.json["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 8}, {"byteLength", 100000}});
    image.json["images"] = {
        {{"bufferView", image.json["bufferViews"].size() - 1}, {"mimeType", "image/png"}}};
    expectRefused(image.write("image-past-buffer"), "past the end of buffer 0");
    expectRefused(fs::path(STEREOCAST_SOURCE_DIR) / "tests/data/gltf/fuzz-image-view-past-buffer.glb",
                  "not a readable glTF file");
    // A chain of nodes deep enough to overflow a recursive walk's stack, and a small primitive
    // instanced until its vertices would fill gigabytes: refused before either happens.
    GltfFile deep = primitiveFile(kQuad, {0, 1, 2}, 4);
    for (int k = 0; k < 50000; ++k) {
        deep.json["nodes"][k]["children"] = {k + 1};
        deep.json["nodes"].push_back({{"mesh", 0}});
    }
    expectRefused(deep.write("deep"), "deeper than 256 levels");
    std::vector<glm::vec3> many(20000, glm::vec3(1.0f));
    GltfFile instanced = primitiveFile(many, {0, 1, 2}, 4);
    for (int k = 1; k < 1000; ++k) {
        instanced.json["nodes"].push_back({{"mesh", 0}});
        instanced.json["scenes"][0]["nodes"].push_back(k);
    }
    expectRefused(instanced.write("instanced"), "vertices (node instances included)");
    GltfFile past = primitiveFile(kQuad, {0, 1, 2}, 4);
    past.json["accessors"][0]["count"] = 400;
    expectRefused(past.write("past-view"), "do not fit in its buffer view");
    // A FIFO as the external buffer: refused by type, not a hang.
    GltfFile fifo = primitiveFile(kQuad, {0, 1, 2}, 4);
    fs::path fifoFile = fifo.write("fifo-buffer");
    fs::remove(fifoFile.parent_path() / "fifo-buffer.bin");
    ASSERT_EQ(::mkfifo((fifoFile.parent_path() / "fifo-buffer.bin").c_str(), 0600), 0);
    expectRefused(fifoFile, "not a regular file");
    std::string data = sharedDataDir();
    if (data.empty()) return;
    std::ifstream skull(data + "/meshes/ct0051_skull.glb", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(skull)), std::istreambuf_iterator<char>());
    for (std::size_t keep : {std::size_t(10), std::size_t(100), bytes.size() / 2, bytes.size() - 1}) {
        fs::path cut = tempDir("mesh") / ("cut" + std::to_string(keep) + ".glb");
        std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(keep));
        expectRefused(cut, "not a readable glTF file");
    }
}

} // namespace
} // namespace sc::test

namespace sc::test {
namespace {

// Through the render tool: a malformed mesh or unknown units are exit 2 with the reason, and a good
// mesh is drawn (fused mode too) and recorded in summary.json (file, triangles, bounds) with the
// surface pass's time.
TEST(Mesh, RenderToolRecordsMeshesAndRefusesBadOnes) {
    std::string bin = std::string(STEREOCAST_BIN_DIR) + "/stereocast-render --width 24 --height 24 --quiet ";
    fs::path out = tempDir("mesh-cli");
    fs::path quad = fs::path(STEREOCAST_SOURCE_DIR) / "tests/data/gltf/quad.glb";
    fs::path bad = tempDir("mesh") / "bad.glb";
    std::ofstream(bad, std::ios::binary) << "glTF\x02";
    auto r = runCommand(bin + "--mesh " + bad.string() + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("bad.glb: not a readable glTF file"), std::string::npos) << r.output;
    r = runCommand(bin + "--mode fused --mesh " + quad.string() + " --mesh-units mm --out " + out.string());
    EXPECT_EQ(r.code, 0) << "every mode draws meshes\n" << r.output;
    r = runCommand(bin + "--mesh-units inches --mesh " + quad.string() + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.output;
    r = runCommand(bin + "--mesh " + quad.string() + " --mesh-units mm --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    auto s = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    ASSERT_EQ(s["meshes"].size(), 1u);
    EXPECT_EQ(s["meshes"][0]["triangles"], 2);
    EXPECT_NEAR(s["meshes"][0]["bounds"][3].get<double>(), 0.011, 1e-6)
        << "mm: the file's numbers as they are";
    EXPECT_GE(s["t_mesh_wall_ms"].get<double>(), 0.0);
}

} // namespace
} // namespace sc::test
