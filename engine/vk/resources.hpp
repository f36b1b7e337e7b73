// Buffers and images with their own memory (one dedicated allocation each: the engine holds a handful
// of large resources, so a sub-allocator would buy nothing). Move-only; freed by RAII.
#pragma once
#include "vk/context.hpp"
#include <functional>
#include <span>
#include <vector>

namespace sc::gpu {

class Buffer {
  public:
    Buffer() = default;
    // hostVisible: mapped for the buffer's lifetime (host-coherent memory).
    Buffer(const Context& ctx, vk::DeviceSize size, vk::BufferUsageFlags usage, bool hostVisible,
           const std::string& name);
    vk::Buffer handle() const { return *buffer_; }
    vk::DeviceSize size() const { return size_; }
    vk::DeviceSize allocationSize() const { return allocation_; }
    void* mapped() const { return mapped_; }
    void write(const void* data, vk::DeviceSize bytes, vk::DeviceSize offset = 0);

  private:
    vk::raii::Buffer buffer_{nullptr};
    vk::raii::DeviceMemory memory_{nullptr};
    vk::DeviceSize size_ = 0;
    vk::DeviceSize allocation_ = 0;
    void* mapped_ = nullptr;
};

enum class ImageKind { e1D, e2D, e2DArray, e3D };

struct ImageDesc {
    ImageKind kind = ImageKind::e2D;
    vk::Format format = vk::Format::eR16G16B16A16Sfloat;
    vk::Extent3D extent{1, 1, 1};
    std::uint32_t layers = 1;
    vk::ImageUsageFlags usage;
};

class Image {
  public:
    Image() = default;
    Image(const Context& ctx, const ImageDesc& desc, const std::string& name);
    vk::Image handle() const { return *image_; }
    vk::ImageView view() const { return *view_; }
    const ImageDesc& desc() const { return desc_; }
    vk::DeviceSize allocationSize() const { return allocation_; }
    // Layout the image is in after the commands recorded so far (kept by the sync helpers).
    vk::ImageLayout layout = vk::ImageLayout::eUndefined;

  private:
    ImageDesc desc_;
    vk::raii::Image image_{nullptr};
    vk::raii::DeviceMemory memory_{nullptr};
    vk::raii::ImageView view_{nullptr};
    vk::DeviceSize allocation_ = 0;
};

// The aspect of a format's views: depth for the depth formats, else colour.
vk::ImageAspectFlags aspectOf(vk::Format format);

// Bytes per texel of the formats the engine uses.
std::uint32_t texelBytes(vk::Format format);

// Copies `data` into every layer of the image (tightly packed, layer after layer) and leaves it in
// `finalLayout` (GENERAL for an image that shaders also load as a storage image).
void uploadImage(const Context& ctx, Image& image, std::span<const std::byte> data,
                 vk::ImageLayout finalLayout = vk::ImageLayout::eShaderReadOnlyOptimal);
// The same with the texels written by `fill` straight into the staging buffer (imageBytes(image) of
// them), where a copy of a large volume would double the host memory.
void uploadImage(const Context& ctx, Image& image, const std::function<void(std::span<std::byte>)>& fill,
                 vk::ImageLayout finalLayout = vk::ImageLayout::eShaderReadOnlyOptimal);
// The same a run of at most `layersPerRun` array layers at a time through one staging buffer of that
// run's bytes, so that a large array costs the host its own bytes and a run's, not twice its own:
// `fill(firstLayer, layerCount, out)` writes the texels of those layers.
void uploadImageLayers(
    const Context& ctx, Image& image, std::uint32_t layersPerRun,
    const std::function<void(std::uint32_t firstLayer, std::uint32_t layerCount, std::span<std::byte>)>& fill,
    vk::ImageLayout finalLayout);

// Reads the whole image back (tightly packed) and leaves it in `finalLayout`.
std::vector<std::byte> downloadImage(const Context& ctx, Image& image,
                                     vk::ImageLayout finalLayout = vk::ImageLayout::eGeneral);

// Half-float helper for reading rgba16f images back.
float halfToFloat(std::uint16_t h);

} // namespace sc::gpu
