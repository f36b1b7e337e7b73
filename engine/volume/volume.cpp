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
constexpr Named<ScalarType> kScalarTypes[] = {
    {ScalarType::U8, "u8"},       {ScalarType::U16, "u16"},     {ScalarType::I16, "i16"},
    {ScalarType::F32, "f32"},     {ScalarType::I8, "i8"},       {ScalarType::U32, "u32"},
    {ScalarType::I32, "i32"},     {ScalarType::F64, "f64"},     {ScalarType::U8, "uint8"},
    {ScalarType::U8, "uchar"},    {ScalarType::U16, "uint16"},  {ScalarType::U16, "ushort"},
    {ScalarType::I16, "int16"},   {ScalarType::I16, "short"},   {ScalarType::F32, "float"},
    {ScalarType::F32, "float32"}, {ScalarType::I8, "int8"},     {ScalarType::U32, "uint32"},
    {ScalarType::I32, "int32"},   {ScalarType::F64, "float64"}, {ScalarType::F64, "double"},
};
} // namespace

ScalarType parseScalarType(const std::string& t) {
    return parseNamed(kScalarTypes, t, "voxel type");
}
const char* scalarTypeName(ScalarType t) {
    return nameOf(kScalarTypes, t);
}

std::size_t scalarBytes(ScalarType t) {
    switch (t) {
    case ScalarType::I8:
    case ScalarType::U8:
        return 1;
    case ScalarType::I16:
    case ScalarType::U16:
        return 2;
    case ScalarType::I32:
    case ScalarType::U32:
    case ScalarType::F32:
        return 4;
    case ScalarType::F64:
        return 8;
    }
    return 1;
}

float Volume::smallestVoxel() const {
    return std::min({spacing.x, spacing.y, spacing.z});
}

Volume volumeFromVoxels(std::string name, glm::uvec3 dims, glm::vec3 spacing, ScalarType type,
                        const std::vector<std::uint8_t>& bytes) {
    Volume v;
    v.name = std::move(name);
    v.dims = dims;
    v.spacing = spacing;
    v.indexToPhysical = glm::dmat4(1.0);
    for (int a = 0; a < 3; ++a)
        v.indexToPhysical[a][a] = double(spacing[a]);
    v.sourceType = type;
    std::size_t n = v.voxelCount();
    if (type != ScalarType::U8 && type != ScalarType::U16 && type != ScalarType::I16 &&
        type != ScalarType::F32)
        throw Error(ErrorKind::Internal, "volumeFromVoxels: " + std::string(scalarTypeName(type)) +
                                             " goes through volumeFromScalars");
    if (bytes.size() != n * scalarBytes(type))
        throw Error(ErrorKind::Internal, "volumeFromVoxels: byte count does not match the dimensions");
    if (type == ScalarType::U8) {
        v.format = TexelFormat::R8;
        v.valueMin = 0.0;
        v.valueMax = 255.0;
        v.texels8 = bytes;
        return v;
    }
    auto value = [&](std::size_t i) -> double {
        switch (type) {
        case ScalarType::U16: {
            std::uint16_t x;
            std::memcpy(&x, &bytes[2 * i], 2);
            return x;
        }
        case ScalarType::I16: {
            std::int16_t x;
            std::memcpy(&x, &bytes[2 * i], 2);
            return x;
        }
        default: {
            float x;
            std::memcpy(&x, &bytes[4 * i], 4);
            return x;
        }
        }
    };
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
        double x = value(i);
        if (!std::isfinite(x))
            inputError(v.name + ": voxel " + std::to_string(i) + " is " +
                       (std::isnan(x) ? "NaN" : "infinite"));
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

glm::dmat4 textureToPhysical(const Volume& v) {
    glm::dmat4 textureToIndex(1.0); // i = u * dims - 0.5
    for (int a = 0; a < 3; ++a) {
        textureToIndex[a][a] = double(v.dims[a]);
        textureToIndex[3][a] = -0.5;
    }
    return v.indexToPhysical * textureToIndex;
}

Volume downsample(const Volume& v, std::uint32_t maxDim) {
    if (maxDim < 2) inputError("--max-dim must be at least 2");
    glm::uvec3 f(1);
    for (int a = 0; a < 3; ++a)
        f[a] = (v.dims[a] + maxDim - 1) / maxDim;
    if (f == glm::uvec3(1)) return v;
    Volume out = v;
    out.dims = glm::max(glm::uvec3(1), v.dims / f);
    out.spacing = v.spacing * glm::vec3(f);
    glm::dmat4 newToOld(1.0); // voxel i' averages old voxels f i' .. f i' + f - 1
    for (int a = 0; a < 3; ++a) {
        newToOld[a][a] = double(f[a]);
        newToOld[3][a] = 0.5 * double(f[a] - 1);
    }
    out.indexToPhysical = v.indexToPhysical * newToOld;
    out.name = v.name + " (downsampled " + std::to_string(f.x) + "x" + std::to_string(f.y) + "x" +
               std::to_string(f.z) + ")";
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
