// A scalar volume as the GPU samples it: single-channel texels normalised to [0,1] (R8 or R16), its
// physical geometry, and how texel values map back to the data's units.
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sc {

// Voxel types as files store them (raw, NRRD, NIfTI, DICOM, MetaImage, VTK, SLC).
enum class ScalarType { I8, U8, I16, U16, I32, U32, F32, F64 };
enum class TexelFormat { R8, R16 };

ScalarType parseScalarType(const std::string& text); // u8|uint8|i16|int16|f32|float|... (names in volume.cpp)
const char* scalarTypeName(ScalarType t);
std::size_t scalarBytes(ScalarType t);

struct Volume {
    std::string name;
    glm::uvec3 dims{0};
    glm::vec3 spacing{1.0f}; // physical voxel extent per axis (any unit; the rig rescales)
    ScalarType sourceType = ScalarType::U8;
    TexelFormat format = TexelFormat::R8;
    // Data value of texel 0 and of texel full-scale (255 or 65535): the TF's [0,1] domain.
    double valueMin = 0.0;
    double valueMax = 255.0;
    // Patient orientation when the file gives one: unit directions (columns) of the i, j, k index
    // axes in LPS patient space (DICOM's convention; NIfTI's RAS and NRRD spaces are converted).
    bool oriented = false;
    glm::mat3 axes{1.0f};
    // The file's own physical frame (in its units, mm for medical files): the position of voxel
    // (i, j, k)'s centre is indexToPhysical * (i, j, k, 1). NRRD: space directions and origin, in
    // its space; NIfTI: sform, else qform (RAS); DICOM: patient LPS from the first slice's position
    // and the direction cosines; otherwise index x spacing. Meshes (--mesh) and cuts (--clip-*)
    // are given in this frame.
    glm::dmat4 indexToPhysical{1.0};
    std::string physicalFrame = "index x spacing"; // its name: "LPS", "RAS", a NRRD space, ...
    // Display window (level, width) in data units when the file suggests one (DICOM window tags).
    std::optional<glm::dvec2> window;
    // What the file says about its modality (volume/modality.hpp): "dicom-tag:CT", "dicom-rescale-hu:...",
    // "metaimage:MET_MOD_MR", "nifti", "nrrd-content:<text>"; empty when it says nothing.
    std::string modalityHint;
    std::vector<std::uint8_t> texels8;   // format R8
    std::vector<std::uint16_t> texels16; // format R16

    std::size_t voxelCount() const { return std::size_t(dims.x) * dims.y * dims.z; }
    std::size_t index(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
        return (std::size_t(z) * dims.y + y) * dims.x + x;
    }
    // Normalised texel value in [0,1], as a UNORM texture returns it.
    float texel(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
        std::size_t i = index(x, y, z);
        return format == TexelFormat::R8 ? float(texels8[i]) / 255.0f : float(texels16[i]) / 65535.0f;
    }
    glm::vec3 extent() const { return glm::vec3(dims) * spacing; }
    float smallestVoxel() const;
    std::size_t textureBytes() const { return voxelCount() * (format == TexelFormat::R8 ? 1 : 2); }
    const void* textureData() const {
        return format == TexelFormat::R8 ? static_cast<const void*>(texels8.data()) : texels16.data();
    }
};

// Volume texture space ([0,1]^3, voxel i's centre at (i + 0.5) / dims) -> the physical frame.
glm::dmat4 textureToPhysical(const Volume& v);

// Built-in procedural volumes (no files needed): "phantom" (nested ellipsoids, the default),
// "box" (the paper's solid box), "marschner-lobb", "sphere" (a small dense sphere at the centre).
std::vector<std::string> builtinVolumeNames();
bool isBuiltinVolume(const std::string& name);
Volume makeBuiltinVolume(const std::string& name, std::uint32_t size = 0); // 0: the volume's default size

// Raw voxels (optionally gzip-compressed: .gz is detected by content), x fastest, little-endian.
struct RawDesc {
    glm::uvec3 dims{0};
    ScalarType type = ScalarType::U8;
    glm::vec3 spacing{1.0f};
};
// "256x256x128" -> dims; throws an input error naming `what` on malformed text or absurd sizes.
glm::uvec3 parseDims(const std::string& text, const std::string& what);
// Dims and type from a name like engine_256x256x128_uint8.raw.gz; false if the name has none.
bool rawDescFromName(const std::filesystem::path& path, RawDesc& out);
Volume loadRaw(const std::filesystem::path& path, const RawDesc& desc);

// Box-filters the volume by the smallest integer factor per axis that brings every side to at most
// maxDim (spacing grows by the same factor); returns it unchanged when it already fits.
Volume downsample(const Volume& v, std::uint32_t maxDim);

// Converts voxels to texels: U8 stays R8 over [0,255]; U16, I16 and F32 become R16 over the data's
// [min,max] (other types go through volumeFromScalars). Rejects NaN and infinite values.
Volume volumeFromVoxels(std::string name, glm::uvec3 dims, glm::vec3 spacing, ScalarType type,
                        const std::vector<std::uint8_t>& bytes);

} // namespace sc
