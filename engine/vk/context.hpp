// Vulkan instance, physical-device choice, one compute queue, a command pool and the validation
// hook. Knows nothing of volumes or eyes.
#pragma once
#include "vk/check.hpp"
#include <atomic>
#include <functional>
#include <optional>
#include <string>

namespace sc::gpu {

// Subgroup size control (Vulkan 1.3 core, optional features): what a compute pipeline can require.
struct SubgroupSizeControl {
    bool enabled = false;       // subgroupSizeControl, with compute among the required-size stages
    bool fullSubgroups = false; // computeFullSubgroups
    std::uint32_t minSize = 0, maxSize = 0; // the sizes a shader may run with (or require)
};

// llvmpipe (Mesa 22.3) keys its on-disk shader cache by its build, GALLIVM_PERF and the CPU's
// features, but not by LP_NATIVE_VECTOR_WIDTH: code compiled at one width is served at every other
// and then runs with a SIMD width other than the subgroup size the device reports (docs/notes.md §26).
// When LP_NATIVE_VECTOR_WIDTH is set, this points MESA_SHADER_CACHE_DIR at a folder of that width's
// own, `stereocast-lp<width>` beside the cache Mesa would use (below MESA_SHADER_CACHE_DIR when that
// is set); a child process that inherits the result keeps it, and one without a width of its own
// returns to the shared folder. Context calls it before the driver loads. Returns the folder
// MESA_SHADER_CACHE_DIR then names, or an empty string where it was left alone.
std::string separateShaderCacheByVectorWidth();

struct ContextOptions {
    bool validation = false; // VK_LAYER_KHRONOS_validation + synchronization validation
    std::string device;      // substring of the device name to pick; empty: prefer a discrete GPU
    bool quiet = false;      // do not print the chosen device
    // Instance extensions a window system needs (e.g. from glfwGetRequiredInstanceExtensions).
    std::vector<const char*> instanceExtensions;
    std::vector<const char*> deviceExtensions;
};

class Context {
  public:
    explicit Context(ContextOptions options = {});
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    ~Context();

    const vk::raii::Instance& instance() const { return instance_; }
    const vk::raii::PhysicalDevice& physicalDevice() const { return physical_; }
    const vk::raii::Device& device() const { return device_; }
    const vk::raii::Queue& queue() const { return queue_; }
    std::uint32_t queueFamily() const { return queueFamily_; }
    bool canDraw() const { return graphics_; } // the queue also has graphics (the surface pass)
    const vk::PhysicalDeviceProperties& properties() const { return properties_; }
    const vk::PhysicalDeviceLimits& limits() const { return properties_.limits; }
    const vk::PhysicalDeviceSubgroupProperties& subgroups() const { return subgroups_; }
    const SubgroupSizeControl& subgroupSizeControl() const { return sizeControl_; }
    // The largest single allocation the device promises (Vulkan 1.1, maxMemoryAllocationSize).
    vk::DeviceSize maxAllocationBytes() const { return maxAllocation_; }
    // The size of the device's largest memory heap.
    vk::DeviceSize largestHeapBytes() const;
    std::string deviceName() const { return properties_.deviceName.data(); }
    std::string driverInfo() const { return driverInfo_; }
    vk::DriverId driverId() const { return driverId_; }
    bool validationEnabled() const { return validation_; }
    // Refuses (device limit, naming `what`) to draw or blit where the driver is known to crash doing
    // so: llvmpipe with LLVM 15 at 512-bit vectors (LP_NATIVE_VECTOR_WIDTH=512) crashes inside LLVM
    // when it compiles a draw's or a blit's shaders (docs/notes.md §26). Compute work runs there.
    void requireDrawing(const std::string& what) const;

    // Number of validation-layer warnings and errors seen so far (tests require zero).
    std::uint32_t validationMessages() const { return validationMessages_.load(); }

    std::uint32_t memoryType(std::uint32_t typeBits, vk::MemoryPropertyFlags flags) const;

    // Records commands with `record`, submits them and waits for completion.
    void submitAndWait(const std::function<void(vk::CommandBuffer)>& record) const;
    // Every submission of the engine: errors (a lost device) become sc::Error (debug::failSubmitFromEnv
    // injects one).
    void submit(const vk::SubmitInfo2& info, vk::Fence fence) const;
    // Waits for a fence without a time limit; a lost device is an sc::Error.
    void waitFence(vk::Fence fence) const;
    // For destructors: waits for the device and never throws.
    void waitIdleNoThrow() const noexcept;

    // Debug name for any Vulkan handle (no-op without VK_EXT_debug_utils).
    template <class Handle> void name(const Handle& handle, const std::string& text) const {
        using C = typename Handle::CType;
        setName(Handle::objectType, reinterpret_cast<std::uint64_t>(static_cast<C>(handle)), text);
    }

  private:
    void createInstance(const ContextOptions& options);
    void pickPhysicalDevice(const std::string& wanted);
    void createDevice(const ContextOptions& options);
    void setName(vk::ObjectType type, std::uint64_t handle, const std::string& text) const;
    static VKAPI_ATTR VkBool32 VKAPI_CALL onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                    VkDebugUtilsMessageTypeFlagsEXT type,
                                                    const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                    void* self);

    bool validation_ = false;
    bool debugUtils_ = false;
    std::atomic<std::uint32_t> validationMessages_{0};
    mutable std::atomic<unsigned> submissions_{0};
    vk::raii::Context context_;
    vk::raii::Instance instance_{nullptr};
    vk::raii::DebugUtilsMessengerEXT messenger_{nullptr};
    vk::raii::PhysicalDevice physical_{nullptr};
    SubgroupSizeControl sizeControl_;
    vk::DeviceSize maxAllocation_ = 0;
    vk::PhysicalDeviceProperties properties_{};
    vk::PhysicalDeviceSubgroupProperties subgroups_{};
    vk::PhysicalDeviceMemoryProperties memory_{};
    std::string driverInfo_;
    vk::DriverId driverId_{};
    std::uint32_t queueFamily_ = 0;
    bool graphics_ = false;
    vk::raii::Device device_{nullptr};
    vk::raii::Queue queue_{nullptr};
    vk::raii::CommandPool pool_{nullptr};
};

} // namespace sc::gpu
