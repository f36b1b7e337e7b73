#include "mesh/mesh.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <map>
#include <stb_image.h>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE       // images through decodeImage below, sizes checked first
#define TINYGLTF_NO_STB_IMAGE_WRITE // nothing is written
#define TINYGLTF_NO_EXTERNAL_IMAGE  // external images through readFile below, types checked first
#include <tiny_gltf.h>

namespace sc::mesh {
namespace fs = std::filesystem;

Units parseUnits(const std::string& text) {
    if (text == "m") return Units::Metres;
    if (text == "mm") return Units::Millimetres;
    inputError("--mesh-units '" + text + "': m or mm");
}

namespace {

[[noreturn]] void fail(const std::string& what, const std::string& why) {
    inputError(what + ": " + why);
}

// Files tinygltf opens (the glTF, its buffers and images): regular files only (a FIFO would block)
// of at most 2 GiB, read whole.
bool readFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
    std::error_code ec;
    auto status = fs::status(path, ec);
    if (ec || status.type() != fs::file_type::regular) {
        if (err) *err += path + ": not a regular file (missing, a folder, a FIFO or a device)\n";
        return false;
    }
    auto size = fs::file_size(path, ec);
    if (ec || size > (std::uintmax_t(2) << 30)) {
        if (err) *err += path + ": larger than 2 GiB\n";
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    out->resize(std::size_t(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size))) {
        if (err) *err += path + ": cannot be read\n";
        return false;
    }
    return true;
}

bool fileExists(const std::string& path, void*) {
    std::error_code ec;
    return fs::exists(path, ec);
}

std::string expandPath(const std::string& path, void*) {
    return path;
}

bool writeRefused(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is not supported\n";
    return false;
}

// Decodes an embedded or external image after checking its declared size (a PNG header may claim
// gigapixels): RGBA8.
bool decodeImage(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
                 const unsigned char* bytes, int size, void* user) {
    // tinygltf 2.7 hands over an image's buffer view without checking it against its buffer (a
    // fuzzed .glb read past the buffer's end in stb_image): the view must lie inside the buffer.
    const auto* model = static_cast<const tinygltf::Model*>(user);
    if (image->bufferView >= 0) {
        const auto& view = model->bufferViews[std::size_t(image->bufferView)]; // tinygltf checked the index
        const auto& buffer = model->buffers[std::size_t(view.buffer)];
        if (size < 0 || view.byteOffset > buffer.data.size() ||
            view.byteLength > buffer.data.size() - view.byteOffset) {
            if (err)
                *err += "image " + std::to_string(index) + ": its buffer view lies past the end of buffer " +
                        std::to_string(view.buffer) + "\n";
            return false;
        }
    }
    int w = 0, h = 0, n = 0;
    if (!stbi_info_from_memory(bytes, size, &w, &h, &n)) {
        if (err) *err += "image " + std::to_string(index) + ": not a PNG or JPEG stb_image can read\n";
        return false;
    }
    if (w <= 0 || h <= 0 || std::uint32_t(w) > kMaxTextureSide || std::uint32_t(h) > kMaxTextureSide) {
        if (err)
            *err += "image " + std::to_string(index) + ": " + std::to_string(w) + "x" + std::to_string(h) +
                    " texels; at most " + std::to_string(kMaxTextureSide) + " a side\n";
        return false;
    }
    std::uint64_t decoded = std::uint64_t(w) * std::uint64_t(h) * 4; // with the images read before it
    for (const auto& earlier : model->images)
        decoded += earlier.image.size();
    if (decoded > kMaxImageBytes) {
        if (err)
            *err += "images of more than " + std::to_string(kMaxImageBytes >> 20) + " MiB of texels in all\n";
        return false;
    }
    unsigned char* texels = stbi_load_from_memory(bytes, size, &w, &h, &n, 4);
    if (!texels) {
        if (err) *err += "image " + std::to_string(index) + ": " + stbi_failure_reason() + "\n";
        return false;
    }
    image->width = w, image->height = h, image->component = 4, image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image.assign(texels, texels + std::size_t(w) * std::size_t(h) * 4);
    stbi_image_free(texels);
    return true;
}

// One accessor's elements, checked against its buffer view and buffer before any is read.
struct Elements {
    const unsigned char* data = nullptr;
    std::size_t count = 0, stride = 0;
    int componentType = 0, components = 0;
    bool normalized = false;

    double component(std::size_t element, int c) const {
        const unsigned char* p = data + element * stride;
        switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float v;
            std::memcpy(&v, p + 4 * c, 4);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return normalized ? p[c] / 255.0 : p[c];
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, p + 2 * c, 2);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            std::uint32_t v;
            std::memcpy(&v, p + 4 * c, 4);
            return v;
        }
        default:
            return 0.0;
        }
    }
};

Elements elements(const tinygltf::Model& m, int accessorIndex, int components,
                  std::initializer_list<int> types, const std::string& what, const char* role) {
    std::string name = std::string(role) + " accessor " + std::to_string(accessorIndex);
    if (accessorIndex < 0 || std::size_t(accessorIndex) >= m.accessors.size())
        fail(what, name + " does not exist");
    const auto& a = m.accessors[std::size_t(accessorIndex)];
    if (a.sparse.isSparse) fail(what, name + " is sparse (not supported)");
    if (tinygltf::GetNumComponentsInType(std::uint32_t(a.type)) != components)
        fail(what, name + " has " + std::to_string(tinygltf::GetNumComponentsInType(std::uint32_t(a.type))) +
                       " components, not " + std::to_string(components));
    if (std::find(types.begin(), types.end(), a.componentType) == types.end())
        fail(what, name + " has an unsupported component type " + std::to_string(a.componentType));
    if (a.bufferView < 0 || std::size_t(a.bufferView) >= m.bufferViews.size())
        fail(what, name + " has no buffer view");
    const auto& view = m.bufferViews[std::size_t(a.bufferView)];
    if (view.buffer < 0 || std::size_t(view.buffer) >= m.buffers.size())
        fail(what, name + ": its buffer view has no buffer");
    const auto& buffer = m.buffers[std::size_t(view.buffer)];
    std::size_t elementSize = std::size_t(components) *
                              std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
    std::size_t stride = view.byteStride ? view.byteStride : elementSize;
    if (stride < elementSize) fail(what, name + ": its stride is smaller than an element");
    if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
        fail(what, name + ": its buffer view lies past the end of buffer " + std::to_string(view.buffer) +
                       " (" + std::to_string(buffer.data.size()) + " bytes)");
    if (a.count > 0 && (a.byteOffset > view.byteLength ||
                        (a.count - 1) > (view.byteLength - a.byteOffset -
                                         std::min(view.byteLength - a.byteOffset, elementSize)) /
                                            stride ||
                        a.byteOffset + (a.count - 1) * stride + elementSize > view.byteLength))
        fail(what, name + ": " + std::to_string(a.count) + " elements do not fit in its buffer view");
    return {buffer.data.data() + view.byteOffset + a.byteOffset,
            a.count,
            stride,
            a.componentType,
            components,
            a.normalized};
}

glm::dmat4 nodeMatrix(const tinygltf::Node& node, const std::string& what) {
    glm::dmat4 m(1.0);
    if (node.matrix.size() == 16) {
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r)
                m[c][r] = node.matrix[std::size_t(4 * c + r)];
    } else {
        if (node.translation.size() == 3)
            m = glm::translate(m, glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
        if (node.rotation.size() == 4)
            m = m * glm::mat4_cast(
                        glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]));
        if (node.scale.size() == 3)
            m = glm::scale(m, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
    }
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) fail(what, "node '" + node.name + "' has a non-finite transform");
    return m;
}

struct Builder {
    const tinygltf::Model& model;
    const std::string what;
    double unitScale;
    Mesh mesh;
    std::vector<int> state;            // per node: 0 not seen, 1 on the current path, 2 done
    std::map<int, int> textureOfImage; // glTF image -> index in mesh.textures
    std::size_t visits = 0;

    void node(int index, const glm::dmat4& parent, std::size_t depth = 0) {
        if (index < 0 || std::size_t(index) >= model.nodes.size())
            fail(what, "node " + std::to_string(index) + " does not exist");
        if (depth >= kMaxNodeDepth) // each level is a stack frame
            fail(what, "the node tree is deeper than " + std::to_string(kMaxNodeDepth) + " levels");
        if (state[std::size_t(index)] == 1)
            fail(what, "the node graph has a cycle through node " + std::to_string(index));
        if (++visits > (1u << 20)) fail(what, "more than 2^20 node instances");
        state[std::size_t(index)] = 1;
        const auto& n = model.nodes[std::size_t(index)];
        glm::dmat4 m = parent * nodeMatrix(n, what);
        if (n.mesh >= 0) {
            if (std::size_t(n.mesh) >= model.meshes.size())
                fail(what, "node '" + n.name + "' names a missing mesh");
            for (const auto& p : model.meshes[std::size_t(n.mesh)].primitives)
                primitive(p, m);
        }
        for (int child : n.children)
            node(child, m, depth + 1);
        state[std::size_t(index)] = 2;
    }

    void primitive(const tinygltf::Primitive& p, const glm::dmat4& nodeToModel) {
        int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            mode != TINYGLTF_MODE_TRIANGLE_FAN) {
            mesh.warnings.push_back("points and lines are not drawn (primitive mode " + std::to_string(mode) +
                                    ")");
            return;
        }
        auto pos = p.attributes.find("POSITION");
        if (pos == p.attributes.end()) fail(what, "a primitive has no POSITION");
        Elements positions =
            elements(model, pos->second, 3, {TINYGLTF_COMPONENT_TYPE_FLOAT}, what, "POSITION");
        if (mesh.vertices.size() + positions.count > kMaxVertices)
            fail(what, "more than " + std::to_string(kMaxVertices) + " vertices (node instances included)");
        std::vector<std::uint32_t> order; // the primitive's vertex sequence
        if (p.indices >= 0) {
            Elements ix =
                elements(model, p.indices, 1,
                         {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                          TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
                         what, "indices");
            std::size_t implied = mode == TINYGLTF_MODE_TRIANGLES ? ix.count / 3 : ix.count;
            if (mesh.indices.size() / 3 + implied > kMaxTriangles + 2)
                fail(what, "more than " + std::to_string(kMaxTriangles) + " triangles");
            order.resize(ix.count);
            for (std::size_t k = 0; k < ix.count; ++k) {
                double v = ix.component(k, 0);
                if (v >= double(positions.count))
                    fail(what, "index " + std::to_string(std::uint64_t(v)) + " past the " +
                                   std::to_string(positions.count) + " vertices of its primitive");
                order[k] = std::uint32_t(v);
            }
        } else {
            order.resize(positions.count);
            for (std::size_t k = 0; k < order.size(); ++k)
                order[k] = std::uint32_t(k);
        }
        std::vector<std::uint32_t> triangles;
        if (mode == TINYGLTF_MODE_TRIANGLES)
            triangles.assign(order.begin(), order.begin() + std::ptrdiff_t(order.size() / 3 * 3));
        else
            for (std::size_t k = 0; k + 2 < order.size(); ++k)
                if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) // odd triangles turned back to the strip's winding
                    triangles.insert(triangles.end(), {order[k], order[k + 1 + k % 2], order[k + 2 - k % 2]});
                else
                    triangles.insert(triangles.end(), {order[0], order[k + 1], order[k + 2]});
        if (mesh.indices.size() / 3 + triangles.size() / 3 > kMaxTriangles)
            fail(what, "more than " + std::to_string(kMaxTriangles) + " triangles");
        std::optional<Elements> normals, uvs;
        if (auto it = p.attributes.find("NORMAL"); it != p.attributes.end()) {
            normals = elements(model, it->second, 3, {TINYGLTF_COMPONENT_TYPE_FLOAT}, what, "NORMAL");
            if (normals->count != positions.count) fail(what, "NORMAL and POSITION differ in count");
        }
        if (auto it = p.attributes.find("TEXCOORD_0"); it != p.attributes.end()) {
            uvs = elements(model, it->second, 2,
                           {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                           what, "TEXCOORD_0");
            if (uvs->count != positions.count) fail(what, "TEXCOORD_0 and POSITION differ in count");
        }
        glm::dmat4 toPhysical = glm::scale(glm::dmat4(1.0), glm::dvec3(unitScale)) * nodeToModel;
        glm::dmat3 normalMatrix = glm::transpose(glm::inverse(glm::dmat3(nodeToModel)));
        auto base = std::uint32_t(mesh.vertices.size());
        for (std::size_t v = 0; v < positions.count; ++v) {
            glm::dvec3 x(positions.component(v, 0), positions.component(v, 1), positions.component(v, 2));
            glm::dvec3 world = glm::dvec3(toPhysical * glm::dvec4(x, 1.0));
            if (!std::isfinite(world.x) || !std::isfinite(world.y) || !std::isfinite(world.z))
                fail(what, "vertex " + std::to_string(v) + " has a non-finite position");
            Vertex out{glm::vec3(world), glm::vec3(0.0f), glm::vec2(0.0f)};
            if (normals) {
                glm::dvec3 n = normalMatrix * glm::dvec3(normals->component(v, 0), normals->component(v, 1),
                                                         normals->component(v, 2));
                double len = glm::length(n);
                out.normal = len > 0.0 && std::isfinite(len) ? glm::vec3(n / len) : glm::vec3(0.0f);
            }
            if (uvs) out.uv = glm::vec2(float(uvs->component(v, 0)), float(uvs->component(v, 1)));
            mesh.vertices.push_back(out);
        }
        if (!normals) computeNormals(base, triangles);
        Draw draw{std::uint32_t(mesh.indices.size()), std::uint32_t(triangles.size()), material(p.material)};
        for (std::uint32_t i : triangles)
            mesh.indices.push_back(base + i);
        if (draw.indexCount > 0) mesh.draws.push_back(draw);
    }

    // Area-weighted face normals where the file gives none.
    void computeNormals(std::uint32_t base, const std::vector<std::uint32_t>& triangles) {
        for (std::size_t t = 0; t + 2 < triangles.size(); t += 3) {
            Vertex &a = mesh.vertices[base + triangles[t]], &b = mesh.vertices[base + triangles[t + 1]],
                   &c = mesh.vertices[base + triangles[t + 2]];
            glm::vec3 n = glm::cross(b.position - a.position, c.position - a.position);
            a.normal += n, b.normal += n, c.normal += n;
        }
        for (std::size_t v = base; v < mesh.vertices.size(); ++v) {
            float len = glm::length(mesh.vertices[v].normal);
            mesh.vertices[v].normal = len > 0.0f ? mesh.vertices[v].normal / len : glm::vec3(0.0f);
        }
    }

    std::uint32_t material(int index);
};

std::uint32_t Builder::material(int index) {
    // Material k of the file is mesh.materials[k + 1]; 0 is glTF's default (white, opaque).
    if (mesh.materials.empty()) mesh.materials.push_back({"default"});
    if (index < 0) return 0;
    if (std::size_t(index) >= model.materials.size())
        fail(what, "material " + std::to_string(index) + " does not exist");
    while (mesh.materials.size() < model.materials.size() + 1)
        mesh.materials.push_back({"", glm::vec4(-1.0f)}); // filled on first use
    Material& m = mesh.materials[std::size_t(index) + 1];
    if (m.baseColor.x >= 0.0f) return std::uint32_t(index) + 1;
    const auto& src = model.materials[std::size_t(index)];
    m.name = src.name;
    const auto& f = src.pbrMetallicRoughness.baseColorFactor;
    if (f.size() == 4)
        m.baseColor = glm::vec4(float(f[0]), float(f[1]), float(f[2]), float(f[3]));
    else
        m.baseColor = glm::vec4(1.0f);
    if (src.alphaMode == "MASK") m.alphaMode = AlphaMode::Mask;
    if (src.alphaMode == "BLEND") {
        m.alphaMode = AlphaMode::Blend;
        mesh.warnings.push_back("material '" + src.name + "' is BLEND: drawn opaque");
    }
    m.alphaCutoff = float(src.alphaCutoff);
    int t = src.pbrMetallicRoughness.baseColorTexture.index;
    if (t >= 0) {
        if (std::size_t(t) >= model.textures.size())
            fail(what, "texture " + std::to_string(t) + " does not exist");
        int source = model.textures[std::size_t(t)].source;
        if (source < 0 || std::size_t(source) >= model.images.size())
            fail(what, "texture " + std::to_string(t) + " has no image");
        const auto& image = model.images[std::size_t(source)];
        if (image.image.empty() || image.width <= 0 || image.height <= 0)
            fail(what, "image " + std::to_string(source) +
                           (image.uri.empty() ? "" : " ('" + image.uri + "')") +
                           " is missing or could not be read");
        if (src.pbrMetallicRoughness.baseColorTexture.texCoord != 0)
            mesh.warnings.push_back("material '" + src.name + "' uses TEXCOORD_1: read as TEXCOORD_0");
        auto [slot, added] = textureOfImage.try_emplace(source, int(mesh.textures.size()));
        if (added)
            mesh.textures.push_back({std::uint32_t(image.width), std::uint32_t(image.height), image.image});
        m.texture = slot->second; // materials sharing an image share its texture
    }
    return std::uint32_t(index) + 1;
}

} // namespace

Mesh loadGltf(const fs::path& path, Units units) {
    const std::string what = path.string();
    std::error_code ec;
    auto status = fs::status(path, ec);
    if (ec && ec != std::errc::no_such_file_or_directory)
        fail(what, "cannot be opened (" + ec.message() + ")");
    if (!fs::exists(status)) fail(what, "no such file");
    if (status.type() != fs::file_type::regular)
        fail(what, "not a regular file (a folder, a FIFO or a device)");
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({fileExists, expandPath, readFile, writeRefused, nullptr});
    tinygltf::Model model;
    loader.SetImageLoader(decodeImage, &model); // images are read after the buffers and views
    std::string err, warn;
    std::vector<unsigned char> bytes;
    if (!readFile(&bytes, &err, path.string(), nullptr)) fail(what, err);
    bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    std::string base = path.parent_path().string();
    bool ok =
        binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), base)
               : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                            unsigned(bytes.size()), base);
    if (!ok) {
        while (!err.empty() && err.back() == '\n')
            err.pop_back();
        fail(what, "not a readable glTF file (" +
                       (err.empty() ? std::string("tinygltf gave no reason") : err) + ")");
    }
    for (const auto& e : model.extensionsRequired)
        fail(what, "requires the glTF extension " + e +
                       (e == "KHR_draco_mesh_compression" || e == "EXT_meshopt_compression"
                            ? " (compressed geometry), which stereocast cannot decode"
                            : ", which stereocast does not support"));
    Builder b{
        model, what, units == Units::Metres ? 1000.0 : 1.0, {}, std::vector<int>(model.nodes.size(), 0)};
    b.mesh.file = what;
    std::vector<int> roots;
    if (!model.scenes.empty()) {
        int s = model.defaultScene >= 0 && std::size_t(model.defaultScene) < model.scenes.size()
                    ? model.defaultScene
                    : 0;
        roots = model.scenes[std::size_t(s)].nodes;
    } else { // no scene: every node that is nobody's child
        std::vector<bool> child(model.nodes.size(), false);
        for (const auto& n : model.nodes)
            for (int c : n.children)
                if (c >= 0 && std::size_t(c) < child.size()) child[std::size_t(c)] = true;
        for (std::size_t i = 0; i < model.nodes.size(); ++i)
            if (!child[i]) roots.push_back(int(i));
    }
    for (int r : roots)
        b.node(r, glm::dmat4(1.0));
    if (b.mesh.indices.empty()) fail(what, "holds no triangles");
    glm::dvec3 lo(1e300), hi(-1e300);
    for (const auto& v : b.mesh.vertices) {
        lo = glm::min(lo, glm::dvec3(v.position));
        hi = glm::max(hi, glm::dvec3(v.position));
    }
    b.mesh.boundsLo = lo, b.mesh.boundsHi = hi;
    return std::move(b.mesh);
}

} // namespace sc::mesh
