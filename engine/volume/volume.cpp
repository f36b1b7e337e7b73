#include "volume/volume.hpp"
#include "core/error.hpp"
#include "core/names.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace sc {

namespace {
// The first entry of a value names it; the others are accepted spellings.
constexpr Named<VoxelType> kVoxelTypes[] = {
    {VoxelType::U8, "u8"},      {VoxelType::U16, "u16"},   {VoxelType::I16, "i16"},    {VoxelType::F32, "f32"},
    {VoxelType::U8, "uint8"},   {VoxelType::U8, "uchar"},  {VoxelType::U16, "uint16"}, {VoxelType::U16, "ushort"},
    {VoxelType::I16, "int16"},  {VoxelType::I16, "short"}, {VoxelType::F32, "float"},  {VoxelType::F32, "float32"},
};
} // namespace

VoxelType parseVoxelType(const std::string& t) { return parseNamed(kVoxelTypes, t, "voxel type"); }
const char* voxelTypeName(VoxelType t) { return nameOf(kVoxelTypes, t); }

std::size_t voxelBytes(VoxelType t) {
    switch (t) {
    case VoxelType::U8: return 1;
    case VoxelType::U16: return 2;
    case VoxelType::I16: return 2;
    case VoxelType::F32: return 4;
    }
    return 1;
}

float Volume::smallestVoxel() const { return std::min({spacing.x, spacing.y, spacing.z}); }

Volume volumeFromVoxels(std::string name, glm::uvec3 dims, glm::vec3 spacing, VoxelType type,
                        const std::vector<std::uint8_t>& bytes) {
    Volume v;
    v.name = std::move(name);
    v.dims = dims;
    v.spacing = spacing;
    v.sourceType = type;
    std::size_t n = v.voxelCount();
    if (bytes.size() != n * voxelBytes(type))
        throw Error(ErrorKind::Internal, "volumeFromVoxels: byte count does not match the dimensions");
    if (type == VoxelType::U8) {
        v.format = TexelFormat::R8;
        v.valueMin = 0.0;
        v.valueMax = 255.0;
        v.texels8 = bytes;
        return v;
    }
    auto value = [&](std::size_t i) -> double {
        switch (type) {
        case VoxelType::U16: { std::uint16_t x; std::memcpy(&x, &bytes[2 * i], 2); return x; }
        case VoxelType::I16: { std::int16_t x; std::memcpy(&x, &bytes[2 * i], 2); return x; }
        default: { float x; std::memcpy(&x, &bytes[4 * i], 4); return x; }
        }
    };
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
        double x = value(i);
        if (!std::isfinite(x))
            inputError(v.name + ": voxel " + std::to_string(i) + " is " + (std::isnan(x) ? "NaN" : "infinite"));
        lo = std::min(lo, x);
        hi = std::max(hi, x);
    }
    v.format = TexelFormat::R16;
    v.valueMin = lo;
    v.valueMax = hi > lo ? hi : lo + 1.0;
    double scale = 65535.0 / (v.valueMax - v.valueMin);
    v.texels16.resize(n);
    for (std::size_t i = 0; i < n; ++i)
        v.texels16[i] = std::uint16_t(std::lround(std::clamp((value(i) - v.valueMin) * scale, 0.0, 65535.0)));
    return v;
}

Volume downsample(const Volume& v, std::uint32_t maxDim) {
    if (maxDim < 2) inputError("--max-dim must be at least 2");
    glm::uvec3 f(1);
    for (int a = 0; a < 3; ++a) f[a] = (v.dims[a] + maxDim - 1) / maxDim;
    if (f == glm::uvec3(1)) return v;
    Volume out = v;
    out.dims = glm::max(glm::uvec3(1), v.dims / f);
    out.spacing = v.spacing * glm::vec3(f);
    out.name = v.name + " (downsampled " + std::to_string(f.x) + "x" + std::to_string(f.y) + "x" + std::to_string(f.z) + ")";
    std::size_t n = out.voxelCount();
    out.texels8.assign(v.format == TexelFormat::R8 ? n : 0, 0);
    out.texels16.assign(v.format == TexelFormat::R16 ? n : 0, 0);
    for (std::uint32_t z = 0; z < out.dims.z; ++z)
        for (std::uint32_t y = 0; y < out.dims.y; ++y)
            for (std::uint32_t x = 0; x < out.dims.x; ++x) {
                double sum = 0;
                for (std::uint32_t dz = 0; dz < f.z; ++dz)
                    for (std::uint32_t dy = 0; dy < f.y; ++dy)
                        for (std::uint32_t dx = 0; dx < f.x; ++dx)
                            sum += v.texel(x * f.x + dx, y * f.y + dy, z * f.z + dz);
                double mean = sum / double(f.x * f.y * f.z);
                std::size_t i = out.index(x, y, z);
                if (v.format == TexelFormat::R8)
                    out.texels8[i] = std::uint8_t(std::lround(mean * 255.0));
                else
                    out.texels16[i] = std::uint16_t(std::lround(mean * 65535.0));
            }
    return out;
}

} // namespace sc
