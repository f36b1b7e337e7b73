#include "vk/resources.hpp"
#include "vk/sync.hpp"
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <glm/gtc/packing.hpp>

namespace sc::gpu {
namespace {

vk::raii::DeviceMemory allocate(const Context& ctx, vk::MemoryRequirements req, vk::MemoryPropertyFlags flags,
                                const std::string& name) {
    vk::MemoryAllocateInfo info{.allocationSize = req.size,
                                .memoryTypeIndex = ctx.memoryType(req.memoryTypeBits, flags)};
    try {
        return vk::raii::DeviceMemory(ctx.device(), info);
    } catch (const vk::SystemError& e) {
        deviceLimitError("cannot allocate " + std::to_string(req.size >> 20) + " MiB for '" + name + "' on " +
                         ctx.deviceName() + " (" + resultName(VkResult(e.code().value())) + ")");
    }
}

} // namespace

Buffer::Buffer(const Context& ctx, vk::DeviceSize size, vk::BufferUsageFlags usage, bool hostVisible,
               const std::string& name)
    : size_(size) {
    buffer_ = SC_VK(ctx.device().createBuffer({.size = size, .usage = usage}));
    auto req = buffer_.getMemoryRequirements();
    auto flags = hostVisible
                     ? vk::MemoryPropertyFlagBits::eHostVisible | vk::MemoryPropertyFlagBits::eHostCoherent
                     : vk::MemoryPropertyFlagBits::eDeviceLocal;
    memory_ = allocate(ctx, req, flags, name);
    allocation_ = req.size;
    buffer_.bindMemory(*memory_, 0);
    if (hostVisible) mapped_ = SC_VK(memory_.mapMemory(0, VK_WHOLE_SIZE));
    ctx.name(*buffer_, name);
    ctx.name(*memory_, name + "-memory");
}

void Buffer::write(const void* data, vk::DeviceSize bytes, vk::DeviceSize offset) {
    if (!mapped_ || offset + bytes > size_)
        throw Error(ErrorKind::Internal, "Buffer::write outside a mapped buffer");
    std::memcpy(static_cast<std::byte*>(mapped_) + offset, data, bytes);
}

std::uint32_t texelBytes(vk::Format format) {
    switch (format) {
    case vk::Format::eR8Unorm:
        return 1;
    case vk::Format::eR8Uint:
        return 1;
    case vk::Format::eR16Unorm:
        return 2;
    case vk::Format::eR32Sfloat:
        return 4;
    case vk::Format::eR32Uint:
        return 4;
    case vk::Format::eR8G8B8A8Unorm:
        return 4;
    case vk::Format::eR16G16B16A16Sfloat:
    case vk::Format::eR32G32Uint:
        return 8;
    case vk::Format::eD32Sfloat:
        return 4;
    case vk::Format::eR32G32B32A32Sfloat:
    case vk::Format::eR32G32B32A32Uint:
        return 16;
    default:
        throw Error(ErrorKind::Internal,
                    "texelBytes: format " + vk::to_string(format) + " not used by the engine");
    }
}

vk::ImageAspectFlags aspectOf(vk::Format format) {
    switch (format) {
    case vk::Format::eD32Sfloat:
    case vk::Format::eD16Unorm:
    case vk::Format::eX8D24UnormPack32:
        return vk::ImageAspectFlagBits::eDepth;
    default:
        return vk::ImageAspectFlagBits::eColor;
    }
}

Image::Image(const Context& ctx, const ImageDesc& desc, const std::string& name) : desc_(desc) {
    const auto& lim = ctx.limits();
    auto tooBig = [&](std::uint32_t v, std::uint32_t limit, const char* what) {
        if (v > limit)
            deviceLimitError("'" + name + "' needs " + std::string(what) + " " + std::to_string(v) + " but " +
                             ctx.deviceName() + " allows at most " + std::to_string(limit));
    };
    vk::ImageType type = vk::ImageType::e2D;
    vk::ImageViewType viewType = vk::ImageViewType::e2D;
    switch (desc.kind) {
    case ImageKind::e1D:
        type = vk::ImageType::e1D;
        viewType = vk::ImageViewType::e1D;
        tooBig(desc.extent.width, lim.maxImageDimension1D, "a 1D image width of");
        break;
    case ImageKind::e2D:
        tooBig(std::max(desc.extent.width, desc.extent.height), lim.maxImageDimension2D,
               "a 2D image side of");
        break;
    case ImageKind::e2DArray:
        viewType = vk::ImageViewType::e2DArray;
        tooBig(std::max(desc.extent.width, desc.extent.height), lim.maxImageDimension2D,
               "a 2D image side of");
        tooBig(desc.layers, lim.maxImageArrayLayers, "an image array of layers");
        break;
    case ImageKind::e3D:
        type = vk::ImageType::e3D;
        viewType = vk::ImageViewType::e3D;
        tooBig(std::max({desc.extent.width, desc.extent.height, desc.extent.depth}), lim.maxImageDimension3D,
               "a 3D image side of");
        break;
    }
    // Out of memory while creating or binding a large image is the device's limit, not an engine error.
    auto memoryLimit = [&](const vk::SystemError& e, const char* expr, int line) {
        auto r = VkResult(e.code().value());
        if (r != VK_ERROR_OUT_OF_DEVICE_MEMORY && r != VK_ERROR_OUT_OF_HOST_MEMORY)
            throwResult(r, expr, __FILE__, line);
        deviceLimitError("cannot create '" + name + "' on " + ctx.deviceName() + " (" + resultName(r) + ")");
    };
    try {
        image_ = vk::raii::Image(ctx.device(), {.imageType = type,
                                                .format = desc.format,
                                                .extent = desc.extent,
                                                .mipLevels = 1,
                                                .arrayLayers = desc.layers,
                                                .samples = vk::SampleCountFlagBits::e1,
                                                .tiling = vk::ImageTiling::eOptimal,
                                                .usage = desc.usage,
                                                .sharingMode = vk::SharingMode::eExclusive,
                                                .initialLayout = vk::ImageLayout::eUndefined});
    } catch (const vk::SystemError& e) {
        memoryLimit(e, "createImage", __LINE__);
    }
    auto req = image_.getMemoryRequirements();
    if (ctx.maxAllocationBytes() && req.size > ctx.maxAllocationBytes())
        deviceLimitError("'" + name + "' needs " + std::to_string(req.size >> 20) +
                         " MiB in one allocation but " + ctx.deviceName() + " allows at most " +
                         std::to_string(ctx.maxAllocationBytes() >> 20) + " MiB (maxMemoryAllocationSize)");
    memory_ = allocate(ctx, req, vk::MemoryPropertyFlagBits::eDeviceLocal, name);
    allocation_ = req.size;
    try {
        image_.bindMemory(*memory_, 0);
    } catch (const vk::SystemError& e) {
        memoryLimit(e, "bindMemory", __LINE__);
    }
    view_ = SC_VK(
        ctx.device().createImageView({.image = *image_,
                                      .viewType = viewType,
                                      .format = desc.format,
                                      .subresourceRange = {aspectOf(desc.format), 0, 1, 0, desc.layers}}));
    ctx.name(*image_, name);
    ctx.name(*view_, name + "-view");
    ctx.name(*memory_, name + "-memory");
}

static vk::BufferImageCopy wholeCopy(const Image& image) {
    return {.bufferOffset = 0,
            .bufferRowLength = 0,
            .bufferImageHeight = 0,
            .imageSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, image.desc().layers},
            .imageOffset = {0, 0, 0},
            .imageExtent = image.desc().extent};
}

static vk::DeviceSize imageBytes(const Image& image) {
    const auto& d = image.desc();
    return vk::DeviceSize(d.extent.width) * d.extent.height * d.extent.depth * d.layers *
           texelBytes(d.format);
}

void uploadImage(const Context& ctx, Image& image, std::span<const std::byte> data,
                 vk::ImageLayout finalLayout) {
    vk::DeviceSize bytes = imageBytes(image);
    if (data.size() != bytes)
        throw Error(ErrorKind::Internal, "uploadImage: " + std::to_string(data.size()) +
                                             " bytes for an image of " + std::to_string(bytes));
    uploadImage(
        ctx, image, [&](std::span<std::byte> out) { std::memcpy(out.data(), data.data(), bytes); },
        finalLayout);
}

void uploadImage(const Context& ctx, Image& image, const std::function<void(std::span<std::byte>)>& fill,
                 vk::ImageLayout finalLayout) {
    uploadImageLayers(
        ctx, image, image.desc().layers,
        [&](std::uint32_t, std::uint32_t, std::span<std::byte> out) { fill(out); }, finalLayout);
}

void uploadImageLayers(
    const Context& ctx, Image& image, std::uint32_t layersPerRun,
    const std::function<void(std::uint32_t firstLayer, std::uint32_t layerCount, std::span<std::byte>)>& fill,
    vk::ImageLayout finalLayout) {
    const std::uint32_t layers = image.desc().layers;
    layersPerRun = std::clamp(layersPerRun, 1u, layers);
    vk::DeviceSize layerBytes = imageBytes(image) / layers;
    Buffer staging(ctx, layerBytes * layersPerRun, vk::BufferUsageFlagBits::eTransferSrc, true,
                   "upload-staging");
    for (std::uint32_t first = 0; first < layers; first += layersPerRun) {
        std::uint32_t count = std::min(layersPerRun, layers - first);
        fill(first, count, {static_cast<std::byte*>(staging.mapped()), std::size_t(layerBytes * count)});
        ctx.submitAndWait([&](vk::CommandBuffer cmd) {
            // Each run writes its own layers; the fence of the run before orders the staging buffer.
            if (first == 0)
                pipelineBarrier(cmd, {imageBarrier(image, vk::ImageLayout::eTransferDstOptimal, access::none,
                                                   access::transferWrite)});
            vk::BufferImageCopy copy = wholeCopy(image);
            copy.imageSubresource.baseArrayLayer = first;
            copy.imageSubresource.layerCount = count;
            cmd.copyBufferToImage(staging.handle(), image.handle(), vk::ImageLayout::eTransferDstOptimal,
                                  copy);
            if (first + count == layers)
                pipelineBarrier(
                    cmd, {imageBarrier(image, finalLayout, access::transferWrite, access::computeRead)});
        });
    }
}

std::vector<std::byte> downloadImage(const Context& ctx, Image& image, vk::ImageLayout finalLayout) {
    vk::DeviceSize bytes = imageBytes(image);
    Buffer staging(ctx, bytes, vk::BufferUsageFlagBits::eTransferDst, true, "download-staging");
    ctx.submitAndWait([&](vk::CommandBuffer cmd) {
        pipelineBarrier(cmd, {imageBarrier(image, vk::ImageLayout::eTransferSrcOptimal,
                                           access::computeReadWrite, access::transferRead)});
        cmd.copyImageToBuffer(image.handle(), vk::ImageLayout::eTransferSrcOptimal, staging.handle(),
                              wholeCopy(image));
        pipelineBarrier(cmd,
                        {imageBarrier(image, finalLayout, access::transferRead, access::computeReadWrite)},
                        {bufferBarrier(staging, access::transferWrite, access::hostRead)});
    });
    std::vector<std::byte> out(bytes);
    std::memcpy(out.data(), staging.mapped(), bytes);
    return out;
}

float halfToFloat(std::uint16_t h) {
    return glm::unpackHalf1x16(h);
}

} // namespace sc::gpu
