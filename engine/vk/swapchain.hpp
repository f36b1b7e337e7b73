// A swapchain for one surface: creation and recreation (resize, out-of-date, suboptimal), image
// acquisition and presentation. The surface comes from the window system (GLFW in apps/preview).
#pragma once
#include "vk/context.hpp"
#include <optional>
#include <vector>

namespace sc::gpu {

vk::PresentModeKHR parsePresentMode(const std::string& text); // fifo|mailbox|immediate

class Swapchain {
  public:
    Swapchain(const Context& ctx, vk::raii::SurfaceKHR surface, vk::PresentModeKHR preferred,
              vk::Extent2D size);
    // Recreates for a new window size (waits for the device to be idle).
    void recreate(vk::Extent2D size);
    // Index of the acquired image, or nothing when the swapchain is out of date (recreate, try again).
    std::optional<std::uint32_t> acquire(vk::Semaphore signal);
    // False when the swapchain became out of date or suboptimal (recreate before the next frame).
    bool present(std::uint32_t index, vk::Semaphore wait);

    vk::Image image(std::uint32_t i) const { return images_[i]; }
    vk::ImageView view(std::uint32_t i) const { return *views_[i]; }
    std::uint32_t imageCount() const { return std::uint32_t(images_.size()); }
    vk::Format format() const { return format_; }
    vk::Extent2D extent() const { return extent_; }
    vk::PresentModeKHR presentMode() const { return mode_; }

  private:
    const Context& ctx_;
    vk::raii::SurfaceKHR surface_;
    vk::PresentModeKHR preferred_;
    vk::PresentModeKHR mode_ = vk::PresentModeKHR::eFifo;
    vk::Format format_ = vk::Format::eB8G8R8A8Unorm;
    vk::Extent2D extent_{};
    vk::raii::SwapchainKHR swapchain_{nullptr};
    std::vector<vk::Image> images_;
    std::vector<vk::raii::ImageView> views_; // after images_: they go first
};

} // namespace sc::gpu
