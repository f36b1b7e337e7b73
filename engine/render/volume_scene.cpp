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
    return std::uint64_t(volume.dims.x) * volume.dims.y * packedLayers(volume.dims.z) * 4;
}

// Packed when the volume is 8-bit and the array fits the device: its layers (maxImageArrayLayers,
// 256 at the least, a third of the slices here), its sides, and its bytes in one allocation (4/3 of
// the volume's). RGBA8 with linear filtering is a format every Vulkan device supports for sampling.
bool packs(const gpu::Context& ctx, const Volume& volume) {
    const auto& lim = ctx.limits();
    return volume.format == TexelFormat::R8 && !debug::volume3dFromEnv() &&
           std::max(volume.dims.x, volume.dims.y) <= lim.maxImageDimension2D &&
           packedLayers(volume.dims.z) <= lim.maxImageArrayLayers &&
           (!ctx.maxAllocationBytes() || packedBytes(volume) <= ctx.maxAllocationBytes());
}

} // namespace

std::uint32_t packedLayers(std::uint32_t depth) {
    return (depth + 2) / 3;
}

void packSlices(const Volume& volume, std::span<std::byte> out) {
    if (volume.format != TexelFormat::R8 || volume.dims.z == 0 || out.size() != packedBytes(volume))
        throw Error(ErrorKind::Internal,
                    "packSlices: " + volume.name + " is not an 8-bit volume of that size");
    std::size_t plane = std::size_t(volume.dims.x) * volume.dims.y;
    std::uint32_t layers = packedLayers(volume.dims.z);
    for (std::uint32_t z = 0; z < layers; ++z)
        for (std::uint32_t c = 0; c < 4; ++c) {
            const std::uint8_t* slice =
                volume.texels8.data() + plane * std::min(3 * z + c, volume.dims.z - 1);
            std::byte* texel = out.data() + plane * z * 4 + c;
            for (std::size_t xy = 0; xy < plane; ++xy, texel += 4)
                *texel = std::byte(slice[xy]);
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
    packed_ = packs(ctx, volume);
    if (packed_) {
        volume_ = gpu::Image(ctx,
                             {.kind = gpu::ImageKind::e2DArray,
                              .format = vk::Format::eR8G8B8A8Unorm,
                              .extent = {volume.dims.x, volume.dims.y, 1},
                              .layers = packedLayers(volume.dims.z),
                              .usage = U::eSampled | U::eTransferDst},
                             "volume-slices:" + volume.name);
        gpu::uploadImage(ctx, volume_, [&](std::span<std::byte> out) { packSlices(volume, out); });
    } else {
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
