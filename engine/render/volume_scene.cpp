#include "render/volume_scene.hpp"
#include "core/debug.hpp"
#include "core/error.hpp"
#include <algorithm>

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

std::uint64_t packedBytes(const Volume& volume) {
    return std::uint64_t(volume.voxelCount()) * 4;
}

// Packed on a CPU device when the volume is 8-bit and the array fits: its layers (one per slice,
// maxImageArrayLayers), its sides, and its bytes (4 per voxel) in one allocation and in a quarter of
// the device's largest memory heap. A CPU device's images live in host memory beside the volume and
// the staging buffer, 9 bytes per voxel at the upload (a 512 MiB volume: 4.8 GB resident), so a
// larger volume takes the 3D texture's quarter of the bytes. A GPU's sampler filters an R8 3D texture
// in hardware. RGBA8 is a format every Vulkan device supports for sampling.
bool packs(const gpu::Context& ctx, const Volume& volume) {
    const auto& lim = ctx.limits();
    return volume.format == TexelFormat::R8 && !debug::volume3dFromEnv() &&
           ctx.properties().deviceType == vk::PhysicalDeviceType::eCpu &&
           std::max(volume.dims.x, volume.dims.y) <= lim.maxImageDimension2D &&
           volume.dims.z <= lim.maxImageArrayLayers &&
           (!ctx.maxAllocationBytes() || packedBytes(volume) <= ctx.maxAllocationBytes()) &&
           packedBytes(volume) <= ctx.largestHeapBytes() / 4;
}

} // namespace

void packVoxelQuads(const Volume& volume, std::span<std::byte> out) {
    if (volume.format != TexelFormat::R8 || volume.dims.z == 0 || out.size() != packedBytes(volume))
        throw Error(ErrorKind::Internal,
                    "packVoxelQuads: " + volume.name + " is not an 8-bit volume of that size");
    std::uint32_t w = volume.dims.x, h = volume.dims.y, d = volume.dims.z;
    std::byte* texel = out.data();
    for (std::uint32_t z = 0; z < d; ++z)
        for (std::uint32_t y = 0; y < h; ++y) {
            const std::uint8_t* row = &volume.texels8[volume.index(0, y, z)];
            const std::uint8_t* next = &volume.texels8[volume.index(0, y, std::min(z + 1, d - 1))];
            for (std::uint32_t x = 0; x < w; ++x, texel += 4) {
                std::uint32_t x1 = std::min(x + 1, w - 1);
                texel[0] = std::byte(row[x]);
                texel[1] = std::byte(row[x1]);
                texel[2] = std::byte(next[x]);
                texel[3] = std::byte(next[x1]);
            }
        }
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
    packed_ = packs(ctx, volume) && uploadQuads(volume);
    if (!packed_) {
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

// Where the device cannot hold the quads after all (its memory taken by other images), the volume
// goes up as the 3D texture of a quarter of their bytes instead of failing.
bool VolumeScene::uploadQuads(const Volume& volume) {
    try {
        volume_ =
            gpu::Image(ctx_,
                       {.kind = gpu::ImageKind::e2DArray,
                        .format = vk::Format::eR8G8B8A8Unorm,
                        .extent = {volume.dims.x, volume.dims.y, 1},
                        .layers = volume.dims.z,
                        .usage = vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eTransferDst},
                       "volume-quads:" + volume.name);
        gpu::uploadImage(ctx_, volume_, [&](std::span<std::byte> out) { packVoxelQuads(volume, out); });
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
