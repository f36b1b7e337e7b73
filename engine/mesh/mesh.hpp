// Surfaces beside the volume (issue 13): glTF 2.0 meshes (.gltf with external or embedded buffers
// and images, .glb) read through Debian's tinygltf, flattened to one triangle list per file in the
// volume's physical frame (Volume::indexToPhysical, the frame --clip-* uses too).
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <string>
#include <vector>

namespace sc::mesh {

// Positions in glTF are metres; the volume's frame is in its file's units (mm for medical files).
enum class Units { Metres, Millimetres };
Units parseUnits(const std::string& text); // "m" | "mm"

struct Vertex {
    glm::vec3 position; // physical frame
    glm::vec3 normal;   // unit, physical frame
    glm::vec2 uv;
};

struct Texture {
    std::uint32_t width = 0, height = 0;
    std::vector<std::uint8_t> rgba; // 4 bytes a texel, rows from the top (glTF's uv origin)
};

enum class AlphaMode { Opaque, Mask, Blend };

struct Material {
    std::string name;
    glm::vec4 baseColor{1.0f}; // linear RGBA factor
    int texture = -1;          // index into Mesh::textures, or none
    AlphaMode alphaMode = AlphaMode::Opaque;
    float alphaCutoff = 0.5f; // MASK: fragments below it are discarded
};

// A run of triangles drawn with one material.
struct Draw {
    std::uint32_t firstIndex = 0, indexCount = 0;
    std::uint32_t material = 0;
};

struct Mesh {
    std::string file;
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices; // triangle list
    std::vector<Draw> draws;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    glm::dvec3 boundsLo{0.0}, boundsHi{0.0}; // physical frame
    std::vector<std::string> warnings;       // BLEND drawn opaque, points and lines skipped, ...

    std::size_t triangles() const { return indices.size() / 3; }
};

// Limits on what a file may declare, far above the shared skull's 100k triangles.
inline constexpr std::size_t kMaxTriangles = 16u << 20;
inline constexpr std::size_t kMaxVertices = 16u << 20;                  // 512 MiB of Vertex
inline constexpr std::size_t kMaxNodeDepth = 256;                       // levels of the node tree
inline constexpr std::uint64_t kMaxImageBytes = std::uint64_t(1) << 30; // decoded texels, all images
inline constexpr std::uint32_t kMaxTextureSide = 8192;

// Reads a glTF file; every malformed, truncated or unsupported file is an input error naming it and
// the reason (indices past the vertex count, non-finite positions, cycles in the node graph,
// required extensions such as Draco or meshopt compression, missing buffers or images).
Mesh loadGltf(const std::filesystem::path& path, Units units = Units::Metres);

} // namespace sc::mesh
