#include "vk/swapchain.hpp"
#include "core/names.hpp"
#include <algorithm>

namespace sc::gpu {

namespace {
constexpr Named<vk::PresentModeKHR> kPresentModes[] = {{vk::PresentModeKHR::eFifo, "fifo"},
                                                       {vk::PresentModeKHR::eMailbox, "mailbox"},
                                                       {vk::PresentModeKHR::eImmediate, "immediate"}};
} // namespace

vk::PresentModeKHR parsePresentMode(const std::string& t) {
    return parseNamed(kPresentModes, t, "present mode");
}

Swapchain::Swapchain(const Context& ctx, vk::raii::SurfaceKHR surface, vk::PresentModeKHR preferred,
                     vk::Extent2D size)
    : ctx_(ctx), surface_(std::move(surface)), preferred_(preferred) {
    ctx.requireDrawing("the window's swapchain (its frames are blitted)");
    if (!ctx.physicalDevice().getSurfaceSupportKHR(ctx.queueFamily(), *surface_))
        deviceLimitError(ctx.deviceName() + " cannot present to this window from its compute queue");
    recreate(size);
}

void Swapchain::recreate(vk::Extent2D size) {
    SC_VK(ctx_.device().waitIdle());
    const auto& pd = ctx_.physicalDevice();
    auto caps = pd.getSurfaceCapabilitiesKHR(*surface_);
    auto formats = pd.getSurfaceFormatsKHR(*surface_);
    auto modes = pd.getSurfacePresentModesKHR(*surface_);
    // UNORM so the linear values the ray caster writes reach the screen as they are in the PNGs.
    format_ = formats.front().format;
    vk::ColorSpaceKHR colorSpace = formats.front().colorSpace;
    for (const auto& f : formats)
        if (f.format == vk::Format::eB8G8R8A8Unorm || f.format == vk::Format::eR8G8B8A8Unorm) {
            format_ = f.format;
            colorSpace = f.colorSpace;
            break;
        }
    mode_ = std::find(modes.begin(), modes.end(), preferred_) != modes.end() ? preferred_
                                                                             : vk::PresentModeKHR::eFifo;
    if (caps.currentExtent.width != 0xFFFFFFFFu) {
        extent_ = caps.currentExtent;
    } else {
        extent_.width = std::clamp(size.width, caps.minImageExtent.width, caps.maxImageExtent.width);
        extent_.height = std::clamp(size.height, caps.minImageExtent.height, caps.maxImageExtent.height);
    }
    std::uint32_t count = caps.minImageCount + 1;
    if (caps.maxImageCount) count = std::min(count, caps.maxImageCount);
    // Colour attachment (always supported for swapchains): the preview's panel is drawn into it.
    auto usage = vk::ImageUsageFlagBits::eTransferDst | vk::ImageUsageFlagBits::eTransferSrc |
                 vk::ImageUsageFlagBits::eColorAttachment;
    if ((caps.supportedUsageFlags & usage) != usage)
        deviceLimitError("the window's swapchain does not support transfer writes and reads and drawing on " +
                         ctx_.deviceName());
    vk::SwapchainCreateInfoKHR info{.surface = *surface_,
                                    .minImageCount = count,
                                    .imageFormat = format_,
                                    .imageColorSpace = colorSpace,
                                    .imageExtent = extent_,
                                    .imageArrayLayers = 1,
                                    .imageUsage = usage,
                                    .imageSharingMode = vk::SharingMode::eExclusive,
                                    .preTransform = caps.currentTransform,
                                    .compositeAlpha = vk::CompositeAlphaFlagBitsKHR::eOpaque,
                                    .presentMode = mode_,
                                    .clipped = VK_TRUE,
                                    .oldSwapchain = *swapchain_};
    vk::raii::SwapchainKHR next = SC_VK(ctx_.device().createSwapchainKHR(info));
    views_.clear(); // the old swapchain's images go with it
    swapchain_ = std::move(next);
    images_ = swapchain_.getImages();
    for (vk::Image image : images_)
        views_.push_back(SC_VK(ctx_.device().createImageView(
            {.image = image,
             .viewType = vk::ImageViewType::e2D,
             .format = format_,
             .subresourceRange = {vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1}})));
    ctx_.name(*swapchain_, "swapchain");
}

std::optional<std::uint32_t> Swapchain::acquire(vk::Semaphore signal) {
    std::uint32_t index = 0;
    VkResult r =
        vkAcquireNextImageKHR(*ctx_.device(), *swapchain_, UINT64_MAX, signal, VK_NULL_HANDLE, &index);
    if (r == VK_ERROR_OUT_OF_DATE_KHR) return std::nullopt;
    if (r != VK_SUBOPTIMAL_KHR) SC_VK_CHECK(r); // suboptimal: the semaphore is signalled, use the image
    return index;
}

bool Swapchain::present(std::uint32_t index, vk::Semaphore wait) {
    VkSwapchainKHR sc = *swapchain_;
    VkSemaphore w = wait;
    VkPresentInfoKHR info{.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR,
                          .waitSemaphoreCount = 1,
                          .pWaitSemaphores = &w,
                          .swapchainCount = 1,
                          .pSwapchains = &sc,
                          .pImageIndices = &index};
    VkResult r = vkQueuePresentKHR(*ctx_.queue(), &info);
    if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) return false;
    SC_VK_CHECK(r);
    return true;
}

} // namespace sc::gpu
