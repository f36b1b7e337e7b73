#include "render/volume_scene.hpp"
#include "core/debug.hpp"
#include "core/error.hpp"
#include "shaders/frame.h"
#include <algorithm>
#include <cstring>

namespace sc::render {
namespace {

vk::raii::Sampler clampSampler(const gpu::Context& ctx, vk::Filter filter, const char* name) {
    vk::raii::Sampler sampler =
        SC_VK(ctx.device().createSampler({.magFilter = filter,
                                          .minFilter = filter,
                                          .mipmapMode = vk::SamplerMipmapMode::eNearest,
                                          .addressModeU = vk::SamplerAddressMode::eClampToEdge,
                                          .addressModeV = vk::SamplerAddressMode::eClampToEdge,
                                          .addressModeW = vk::SamplerAddressMode::eClampToEdge,
                                          .maxLod = 0.0f}));
    ctx.name(*sampler, name);
    return sampler;
}

} // namespace

void requireFormat(const gpu::Context& ctx, vk::Format f, vk::FormatFeatureFlags need, const char* what) {
    auto props = ctx.physicalDevice().getFormatProperties(f);
    if ((props.optimalTilingFeatures & need) != need)
        deviceLimitError(ctx.deviceName() + " cannot use " + vk::to_string(f) + " for " + what);
}

namespace {

// The cubes' array: texel (8x + z % 8, y, z / 8) holds the cube at voxel (x, y, z), so that the
// eight slices of a run of z share a 64-byte line (shaders/volume.glsl).
constexpr std::uint32_t kCubeRun = 1u << SC_CUBE_RUN_SHIFT;
vk::Extent3D cubesExtent(const Volume& volume) {
    return {volume.dims.x * kCubeRun, volume.dims.y, 1};
}
std::uint32_t cubesLayers(const Volume& volume) {
    return (volume.dims.z + kCubeRun - 1) / kCubeRun;
}

std::uint32_t cubeBytes(const Volume& volume) {
    return volume.format == TexelFormat::R8 ? 8 : 16;
}
vk::Format cubeFormat(const Volume& volume) {
    return volume.format == TexelFormat::R8 ? vk::Format::eR32G32Uint : vk::Format::eR32G32B32A32Uint;
}

// Packed on a CPU device when the array fits: its layers (one per eight slices,
// maxImageArrayLayers), its sides (eight texels a voxel in x), and its bytes (8 per voxel, 16 for a
// 16-bit volume) in one allocation and in half of the device's largest memory heap. lavapipe reports
// a heap of at most 2 GiB whatever the host holds: half of it packs 8-bit volumes up to 128 Mi voxels
// (512^3, as the 4-byte quads before them under a quarter) and 16-bit ones up to 64 Mi (the chest CT's
// 512 x 512 x 134). A CPU device's images live in host memory beside the volume: 9 bytes a voxel for
// 8-bit data, 18 for 16-bit (the chest CT: 640 MB), and a staging buffer of 64 MiB at the upload. A
// larger volume takes the 3D texture's eighth of the bytes. A GPU's sampler filters a 3D texture in hardware.
// Every Vulkan device supports R32G32_UINT and R32G32B32A32_UINT for storage images.
bool packs(const gpu::Context& ctx, const Volume& volume) {
    const auto& lim = ctx.limits();
    return !debug::volume3dFromEnv() && ctx.properties().deviceType == vk::PhysicalDeviceType::eCpu &&
           std::uint64_t(volume.dims.x) * kCubeRun <= lim.maxImageDimension2D &&
           volume.dims.y <= lim.maxImageDimension2D && cubesLayers(volume) <= lim.maxImageArrayLayers &&
           (!ctx.maxAllocationBytes() || voxelCubesBytes(volume) <= ctx.maxAllocationBytes()) &&
           voxelCubesBytes(volume) <= ctx.largestHeapBytes() / 2;
}

} // namespace

std::uint64_t voxelCubesBytes(const Volume& volume) {
    return std::uint64_t(volume.dims.x) * kCubeRun * volume.dims.y * cubesLayers(volume) * cubeBytes(volume);
}

namespace {

// The layers [first, first + count) of the cubes' array into `out`.
template <typename T>
void packCubes(const Volume& volume, const std::vector<T>& texels, std::uint32_t first, std::uint32_t count,
               std::span<std::byte> out) {
    std::uint32_t w = volume.dims.x, h = volume.dims.y, d = volume.dims.z;
    std::uint32_t zBegin = first * kCubeRun, zEnd = std::min((first + count) * kCubeRun, d);
    // The last layer's slices past the volume, which no sample reads, are zero.
    std::size_t written = (std::size_t(zEnd - zBegin) / kCubeRun * h) * w * kCubeRun * sizeof(T) * 8;
    std::fill(out.begin() + std::ptrdiff_t(written), out.end(), std::byte(0));
    for (std::uint32_t z = zBegin; z < zEnd; ++z)
        for (std::uint32_t y = 0; y < h; ++y) {
            std::uint32_t y1 = std::min(y + 1, h - 1), z1 = std::min(z + 1, d - 1);
            // The cube's first four values at y, the last four at y + 1 (each x, x + 1, at z, then z + 1).
            const T* rows[4] = {&texels[volume.index(0, y, z)], &texels[volume.index(0, y, z1)],
                                &texels[volume.index(0, y1, z)], &texels[volume.index(0, y1, z1)]};
            std::size_t row = (std::size_t(z / kCubeRun - first) * h + y) * w * kCubeRun;
            for (std::uint32_t x = 0; x < w; ++x) {
                std::uint32_t x1 = std::min(x + 1, w - 1);
                T cube[8];
                for (int r = 0; r < 4; ++r) {
                    cube[2 * r] = rows[r][x];
                    cube[2 * r + 1] = rows[r][x1];
                }
                // Little-endian on every host the engine builds for, as the shader unpacks it.
                std::memcpy(&out[(row + std::size_t(x) * kCubeRun + z % kCubeRun) * sizeof(cube)], cube,
                            sizeof(cube));
            }
        }
}

} // namespace

void packVoxelCubeLayers(const Volume& volume, std::uint32_t firstLayer, std::uint32_t layerCount,
                         std::span<std::byte> out) {
    std::uint32_t layers = cubesLayers(volume);
    if (volume.dims.z == 0 || firstLayer >= layers || layerCount > layers - firstLayer ||
        out.size() != voxelCubesBytes(volume) / layers * layerCount ||
        volume.voxelCount() !=
            (volume.format == TexelFormat::R8 ? volume.texels8.size() : volume.texels16.size()))
        throw Error(ErrorKind::Internal, "packVoxelCubes: " + volume.name + " is not a volume of that size");
    if (volume.format == TexelFormat::R8)
        packCubes(volume, volume.texels8, firstLayer, layerCount, out);
    else
        packCubes(volume, volume.texels16, firstLayer, layerCount, out);
}

void packVoxelCubes(const Volume& volume, std::span<std::byte> out) {
    packVoxelCubeLayers(volume, 0, volume.dims.z == 0 ? 0 : cubesLayers(volume), out);
}

VolumeScene::VolumeScene(const gpu::Context& ctx, const Volume& volume, const TransferFunction& tf)
    : ctx_(ctx), name_(volume.name), slices_(volume.dims.z) {
    using F = vk::FormatFeatureFlagBits;
    using U = vk::ImageUsageFlagBits;
    vk::Format volumeFormat = volume.format == TexelFormat::R8 ? vk::Format::eR8Unorm : vk::Format::eR16Unorm;
    requireFormat(ctx, volumeFormat, F::eSampledImage | F::eSampledImageFilterLinear, "the volume texture");
    std::uint32_t largest = std::max({volume.dims.x, volume.dims.y, volume.dims.z});
    if (largest > ctx.limits().maxImageDimension3D)
        deviceLimitError(volume.name + ": " + std::to_string(volume.dims.x) + "x" +
                         std::to_string(volume.dims.y) + "x" + std::to_string(volume.dims.z) +
                         " exceeds the 3D image limit of " + ctx.deviceName() + " (" +
                         std::to_string(ctx.limits().maxImageDimension3D) +
                         " per side, maxImageDimension3D); pass --max-dim N to downsample");
    linear_ = clampSampler(ctx, vk::Filter::eLinear, "linear-clamp");
    nearest_ = clampSampler(ctx, vk::Filter::eNearest, "nearest-clamp");
    if (packs(ctx, volume) && uploadCubes(volume))
        layout_ =
            volume.format == TexelFormat::R8 ? shader::VolumeLayout::Cubes8 : shader::VolumeLayout::Cubes16;
    if (!packed()) {
        std::uint64_t bytes = volume.textureBytes();
        if (ctx.maxAllocationBytes() && bytes > ctx.maxAllocationBytes())
            deviceLimitError(volume.name + ": " + std::to_string(bytes >> 20) + " MiB of texels exceed the " +
                             "largest allocation of " + ctx.deviceName() + " (" +
                             std::to_string(ctx.maxAllocationBytes() >> 20) +
                             " MiB, maxMemoryAllocationSize); pass --max-dim N to downsample");
        volume_ = gpu::Image(ctx,
                             {.kind = gpu::ImageKind::e3D,
                              .format = volumeFormat,
                              .extent = {volume.dims.x, volume.dims.y, volume.dims.z},
                              .usage = U::eSampled | U::eTransferDst},
                             "volume:" + volume.name);
        gpu::uploadImage(ctx, volume_,
                         {static_cast<const std::byte*>(volume.textureData()), volume.textureBytes()});
    }
    // The binding of the layout the casts do not read: one texel, so that both layouts' variants
    // declare the same bindings (shaders/volume.glsl).
    const std::byte zero[8] = {};
    standIn_ = gpu::Image(ctx,
                          {.kind = packed() ? gpu::ImageKind::e3D : gpu::ImageKind::e2DArray,
                           .format = packed() ? vk::Format::eR8Unorm : vk::Format::eR32G32Uint,
                           .extent = {1, 1, 1},
                           .usage = (packed() ? U::eSampled : U::eStorage) | U::eTransferDst},
                          packed() ? "volume-texture-stand-in" : "volume-cubes-stand-in");
    gpu::uploadImage(ctx, standIn_, std::span(zero, packed() ? 1 : 8),
                     packed() ? vk::ImageLayout::eShaderReadOnlyOptimal : vk::ImageLayout::eGeneral);
    ++volumeUploads_;
    tfImage_ = gpu::Image(ctx,
                          {.kind = gpu::ImageKind::e1D,
                           .format = vk::Format::eR16G16B16A16Sfloat,
                           .extent = {TransferFunction::kTableSize, 1, 1},
                           .usage = U::eSampled | U::eTransferDst},
                          "transfer-function");
    cellRanges_ = buildCellRanges(volume);
    cells_ = gpu::Image(ctx,
                        {.kind = gpu::ImageKind::e3D,
                         .format = vk::Format::eR8Uint,
                         .extent = {cellRanges_.dims.x, cellRanges_.dims.y, cellRanges_.dims.z},
                         .usage = U::eSampled | U::eTransferDst},
                        "macro-cells");
    setTransferFunction(tf);
}

// Where the device cannot hold the cubes after all (its memory taken by other images), the volume
// goes up as the 3D texture of an eighth of their bytes instead of failing.
bool VolumeScene::uploadCubes(const Volume& volume) {
    try {
        volume_ =
            gpu::Image(ctx_,
                       {.kind = gpu::ImageKind::e2DArray,
                        .format = cubeFormat(volume),
                        .extent = cubesExtent(volume),
                        .layers = cubesLayers(volume),
                        .usage = vk::ImageUsageFlagBits::eStorage | vk::ImageUsageFlagBits::eTransferDst},
                       "volume-cubes:" + volume.name);
        // Packed a run of layers at a time: a whole array's staging buffer would double the host
        // memory the cubes take (the chest CT's 570 MiB).
        std::uint64_t layerBytes = voxelCubesBytes(volume) / cubesLayers(volume);
        std::uint32_t run = std::uint32_t(std::max<std::uint64_t>(1, (std::uint64_t(64) << 20) / layerBytes));
        gpu::uploadImageLayers(
            ctx_, volume_, run,
            [&](std::uint32_t first, std::uint32_t count, std::span<std::byte> out) {
                packVoxelCubeLayers(volume, first, count, out);
            },
            vk::ImageLayout::eGeneral);
        return true;
    } catch (const Error& e) {
        if (e.kind() != ErrorKind::DeviceLimit) throw;
        volume_ = gpu::Image();
        return false;
    }
}

void VolumeScene::setTransferFunction(const TransferFunction& tf) {
    auto table = tf.halfTable();
    gpu::uploadImage(ctx_, tfImage_, std::as_bytes(std::span(table)));
    tf_ = tf;
    cellsMap_.reset(); // re-classify the macro cells for the new TF on the next frame that skips
}

void VolumeScene::prepareCells(glm::vec2 map) {
    if (cellsMap_ && *cellsMap_ == map) return;
    auto occupancy = classifyCells(cellRanges_, tf_, map);
    gpu::uploadImage(ctx_, cells_, std::as_bytes(std::span(occupancy)));
    cellsMap_ = map;
}

} // namespace sc::render
