// Synchronization2 barriers: small helpers that return the barrier structs and one that records
// them. Images carry their current layout, so a transition names only the new one.
#pragma once
#include "vk/resources.hpp"
#include <span>

namespace sc::gpu {

struct Access {
    vk::PipelineStageFlags2 stage;
    vk::AccessFlags2 access;
};

// Both accesses in one scope (stages and access masks joined).
constexpr Access operator|(Access a, Access b) {
    return {a.stage | b.stage, a.access | b.access};
}

namespace access {
inline constexpr Access none{vk::PipelineStageFlagBits2::eNone, vk::AccessFlagBits2::eNone};
inline constexpr Access computeRead{vk::PipelineStageFlagBits2::eComputeShader,
                                    vk::AccessFlagBits2::eShaderStorageRead |
                                        vk::AccessFlagBits2::eShaderSampledRead};
inline constexpr Access computeWrite{vk::PipelineStageFlagBits2::eComputeShader,
                                     vk::AccessFlagBits2::eShaderStorageWrite};
inline constexpr Access computeReadWrite{vk::PipelineStageFlagBits2::eComputeShader,
                                         vk::AccessFlagBits2::eShaderStorageRead |
                                             vk::AccessFlagBits2::eShaderStorageWrite};
inline constexpr Access transferWrite{vk::PipelineStageFlagBits2::eTransfer,
                                      vk::AccessFlagBits2::eTransferWrite};
inline constexpr Access transferRead{vk::PipelineStageFlagBits2::eTransfer,
                                     vk::AccessFlagBits2::eTransferRead};
inline constexpr Access clearWrite{vk::PipelineStageFlagBits2::eClear, vk::AccessFlagBits2::eTransferWrite};
inline constexpr Access indirectRead{vk::PipelineStageFlagBits2::eDrawIndirect,
                                     vk::AccessFlagBits2::eIndirectCommandRead};
inline constexpr Access hostRead{vk::PipelineStageFlagBits2::eHost, vk::AccessFlagBits2::eHostRead};
inline constexpr Access colorAttachmentWrite{vk::PipelineStageFlagBits2::eColorAttachmentOutput,
                                             vk::AccessFlagBits2::eColorAttachmentWrite};
inline constexpr Access depthAttachment{
    vk::PipelineStageFlagBits2::eEarlyFragmentTests | vk::PipelineStageFlagBits2::eLateFragmentTests,
    vk::AccessFlagBits2::eDepthStencilAttachmentRead | vk::AccessFlagBits2::eDepthStencilAttachmentWrite};
} // namespace access

inline vk::ImageSubresourceRange wholeImage(const Image& image) {
    return {vk::ImageAspectFlagBits::eColor, 0, 1, 0, image.desc().layers};
}

// For images the engine does not own (swapchain images): layouts are the caller's to track.
inline vk::ImageMemoryBarrier2 rawImageBarrier(vk::Image image, vk::ImageLayout oldLayout,
                                               vk::ImageLayout newLayout, Access src, Access dst,
                                               std::uint32_t layers = 1) {
    return {.srcStageMask = src.stage,
            .srcAccessMask = src.access,
            .dstStageMask = dst.stage,
            .dstAccessMask = dst.access,
            .oldLayout = oldLayout,
            .newLayout = newLayout,
            .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
            .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
            .image = image,
            .subresourceRange = {vk::ImageAspectFlagBits::eColor, 0, 1, 0, layers}};
}

// Transition `image` to `newLayout`, ordering `src` before `dst`; updates image.layout.
inline vk::ImageMemoryBarrier2 imageBarrier(Image& image, vk::ImageLayout newLayout, Access src, Access dst) {
    auto b = rawImageBarrier(image.handle(), image.layout, newLayout, src, dst, image.desc().layers);
    b.subresourceRange.aspectMask = aspectOf(image.desc().format);
    image.layout = newLayout;
    return b;
}

inline vk::BufferMemoryBarrier2 bufferBarrier(const Buffer& buffer, Access src, Access dst) {
    return {.srcStageMask = src.stage,
            .srcAccessMask = src.access,
            .dstStageMask = dst.stage,
            .dstAccessMask = dst.access,
            .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
            .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
            .buffer = buffer.handle(),
            .offset = 0,
            .size = VK_WHOLE_SIZE};
}

inline void pipelineBarrier(vk::CommandBuffer cmd, std::initializer_list<vk::ImageMemoryBarrier2> images,
                            std::initializer_list<vk::BufferMemoryBarrier2> buffers = {}) {
    vk::DependencyInfo dep{.bufferMemoryBarrierCount = std::uint32_t(buffers.size()),
                           .pBufferMemoryBarriers = buffers.begin(),
                           .imageMemoryBarrierCount = std::uint32_t(images.size()),
                           .pImageMemoryBarriers = images.begin()};
    cmd.pipelineBarrier2(dep);
}

// The same with a barrier list built at run time.
inline void pipelineBarrier(vk::CommandBuffer cmd, std::span<const vk::ImageMemoryBarrier2> images) {
    vk::DependencyInfo dep{.imageMemoryBarrierCount = std::uint32_t(images.size()),
                           .pImageMemoryBarriers = images.data()};
    cmd.pipelineBarrier2(dep);
}

} // namespace sc::gpu
