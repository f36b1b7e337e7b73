#include "vk/context.hpp"
#include "core/debug.hpp"
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dlfcn.h>
#include <filesystem>
#include <optional>
#include <pwd.h>
#include <unistd.h>

namespace sc::gpu {
namespace {

bool hasLayer(const vk::raii::Context& ctx, const char* name) {
    auto layers = ctx.enumerateInstanceLayerProperties();
    return std::any_of(layers.begin(), layers.end(),
                       [&](const vk::LayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool hasInstanceExtension(const vk::raii::Context& ctx, const char* name) {
    auto exts = ctx.enumerateInstanceExtensionProperties();
    return std::any_of(exts.begin(), exts.end(), [&](const vk::ExtensionProperties& e) {
        return std::strcmp(e.extensionName, name) == 0;
    });
}

int deviceRank(vk::PhysicalDeviceType t) {
    switch (t) {
    case vk::PhysicalDeviceType::eDiscreteGpu:
        return 0;
    case vk::PhysicalDeviceType::eIntegratedGpu:
        return 1;
    case vk::PhysicalDeviceType::eVirtualGpu:
        return 2;
    case vk::PhysicalDeviceType::eCpu:
        return 3;
    default:
        return 4;
    }
}

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

// AddressSanitizer builds (scripts/sanitize.sh): LeakSanitizer reports at exit, after the loader has
// unloaded the ICD and the layers; their process-lifetime allocations then show as "<unknown
// module>" and no suppression can name them. Pinned (RTLD_NODELETE), they stay mapped and
// scripts/lsan.supp names them. No effect on other builds.
void pinDriversForLeakChecks() {
#if defined(__SANITIZE_ADDRESS__)
    for (const char* lib : {"libvulkan_lvp.so", "libVkLayer_khronos_validation.so"})
        ::dlopen(lib, RTLD_NOW | RTLD_NODELETE);
#endif
}

constexpr const char* kCachePrefix = "stereocast-lp";

// LP_NATIVE_VECTOR_WIDTH as llvmpipe reads it (strtol with base 0, trailing text ignored).
std::optional<long> vectorWidthFromEnv() {
    const char* s = std::getenv("LP_NATIVE_VECTOR_WIDTH");
    if (!s) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    long v = std::strtol(s, &end, 0);
    if (end == s || errno != 0 || v <= 0 || v > 65536) return std::nullopt;
    return v;
}

// One of the folders below: the prefix and a width's digits.
bool isWidthFolder(const std::filesystem::path& p) {
    std::string name = p.filename().string(), prefix = kCachePrefix;
    return name.size() > prefix.size() && name.rfind(prefix, 0) == 0 &&
           std::all_of(name.begin() + std::ptrdiff_t(prefix.size()), name.end(),
                       [](unsigned char c) { return std::isdigit(c) != 0; });
}

// The folder Mesa would put its cache below, as Mesa 22.3 looks for it; `inherited`: the
// environment names one of our width folders (a parent process set it), whose parent is returned.
std::filesystem::path cacheBase(bool& inherited) {
    namespace fs = std::filesystem;
    inherited = false;
    for (const char* name : {"MESA_SHADER_CACHE_DIR", "MESA_GLSL_CACHE_DIR"})
        if (const char* dir = std::getenv(name); dir && *dir) {
            fs::path base = fs::path(dir).lexically_normal();
            if (!base.has_filename()) base = base.parent_path(); // a trailing separator
            inherited = isWidthFolder(base);
            return inherited ? base.parent_path() : base;
        }
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return xdg;
    if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache";
    if (const passwd* pw = ::getpwuid(::getuid()); pw && pw->pw_dir) return fs::path(pw->pw_dir) / ".cache";
    return {}; // Mesa finds no cache folder either
}

} // namespace

std::string separateShaderCacheByVectorWidth() {
    bool inherited = false;
    std::filesystem::path base = cacheBase(inherited);
    if (base.empty()) return {};
    std::optional<long> width = vectorWidthFromEnv();
    // Without a width of its own, a child of a process that set one returns to the shared cache.
    std::filesystem::path dir = width ? base / (kCachePrefix + std::to_string(*width)) : base;
    if (!width && !inherited) return {};
    std::error_code ignored; // a folder that cannot be made leaves Mesa without a cache, not broken
    std::filesystem::create_directories(dir, ignored);
    const char* current = std::getenv("MESA_SHADER_CACHE_DIR");
    if (!current || dir.string() != current) ::setenv("MESA_SHADER_CACHE_DIR", dir.c_str(), 1);
    return dir.string();
}

Context::Context(ContextOptions options) {
    pinDriversForLeakChecks();
    separateShaderCacheByVectorWidth();
    validation_ = options.validation || debug::validationFromEnv();
    createInstance(options);
    pickPhysicalDevice(options.device.empty() ? debug::deviceFromEnv() : options.device);
    createDevice(options);
    if (!options.quiet)
        std::fprintf(stderr, "stereocast: device %s (%s)%s\n", deviceName().c_str(), driverInfo_.c_str(),
                     validation_ ? ", validation on" : "");
}

void Context::createInstance(const ContextOptions& options) {
    std::vector<const char*> layers;
    std::vector<const char*> extensions = options.instanceExtensions;
    if (validation_) {
        if (!hasLayer(context_, kValidationLayer))
            throw Error(ErrorKind::Vulkan, std::string("validation was requested but ") + kValidationLayer +
                                               " is not installed (Debian: vulkan-validationlayers)");
        layers.push_back(kValidationLayer);
    }
    debugUtils_ = hasInstanceExtension(context_, VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    if (debugUtils_) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);

    vk::ApplicationInfo app{.pApplicationName = "stereocast",
                            .applicationVersion = VK_MAKE_VERSION(0, 1, 0),
                            .pEngineName = "stereocast",
                            .engineVersion = VK_MAKE_VERSION(0, 1, 0),
                            .apiVersion = VK_API_VERSION_1_3};
    vk::ValidationFeatureEnableEXT enables[] = {vk::ValidationFeatureEnableEXT::eSynchronizationValidation};
    vk::ValidationFeaturesEXT features{.enabledValidationFeatureCount = 1,
                                       .pEnabledValidationFeatures = enables};
    vk::DebugUtilsMessengerCreateInfoEXT messengerInfo{
        .messageSeverity = vk::DebugUtilsMessageSeverityFlagBitsEXT::eWarning |
                           vk::DebugUtilsMessageSeverityFlagBitsEXT::eError,
        .messageType = vk::DebugUtilsMessageTypeFlagBitsEXT::eGeneral |
                       vk::DebugUtilsMessageTypeFlagBitsEXT::eValidation |
                       vk::DebugUtilsMessageTypeFlagBitsEXT::ePerformance,
        .pfnUserCallback = &Context::onMessage,
        .pUserData = this};
    // The messenger in pNext also catches messages of vkCreateInstance itself.
    features.pNext = &messengerInfo;
    vk::InstanceCreateInfo info{.pNext = validation_ ? static_cast<const void*>(&features) : nullptr,
                                .pApplicationInfo = &app,
                                .enabledLayerCount = std::uint32_t(layers.size()),
                                .ppEnabledLayerNames = layers.data(),
                                .enabledExtensionCount = std::uint32_t(extensions.size()),
                                .ppEnabledExtensionNames = extensions.data()};
    instance_ = SC_VK(vk::raii::Instance(context_, info));
    if (validation_ && debugUtils_) messenger_ = SC_VK(instance_.createDebugUtilsMessengerEXT(messengerInfo));
}

void Context::pickPhysicalDevice(const std::string& wanted) {
    // Device choice: the named one, else the best-ranked type (discrete first, lavapipe last).
    auto devices = SC_VK(instance_.enumeratePhysicalDevices());
    if (devices.empty())
        throw Error(ErrorKind::Vulkan, "no Vulkan device found (Debian: mesa-vulkan-drivers)");
    std::optional<std::size_t> pick;
    std::string names;
    for (std::size_t i = 0; i < devices.size(); ++i) {
        auto p = devices[i].getProperties();
        std::string n = p.deviceName.data();
        names += (names.empty() ? "" : ", ") + n;
        if (!wanted.empty()) {
            if (!pick && n.find(wanted) != std::string::npos) pick = i;
        } else if (!pick ||
                   deviceRank(p.deviceType) < deviceRank(devices[*pick].getProperties().deviceType)) {
            pick = i;
        }
    }
    if (!pick) inputError("no Vulkan device matches --device '" + wanted + "' (available: " + names + ")");
    physical_ = std::move(devices[*pick]);
    properties_ = physical_.getProperties();
    memory_ = physical_.getMemoryProperties();
    auto props2 = physical_.getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceDriverProperties,
                                           vk::PhysicalDeviceSubgroupProperties,
                                           vk::PhysicalDeviceSubgroupSizeControlProperties,
                                           vk::PhysicalDeviceMaintenance3Properties>();
    maxAllocation_ = props2.get<vk::PhysicalDeviceMaintenance3Properties>().maxMemoryAllocationSize;
    const auto& drv = props2.get<vk::PhysicalDeviceDriverProperties>();
    subgroups_ = props2.get<vk::PhysicalDeviceSubgroupProperties>();
    subgroups_.pNext = nullptr; // it pointed into props2
    if (properties_.apiVersion >= VK_API_VERSION_1_3) {
        const auto& size = props2.get<vk::PhysicalDeviceSubgroupSizeControlProperties>();
        auto features =
            physical_.getFeatures2<vk::PhysicalDeviceFeatures2, vk::PhysicalDeviceVulkan13Features>();
        const auto& f13 = features.get<vk::PhysicalDeviceVulkan13Features>();
        sizeControl_ = {.enabled = f13.subgroupSizeControl &&
                                   bool(size.requiredSubgroupSizeStages & vk::ShaderStageFlagBits::eCompute),
                        .fullSubgroups = bool(f13.computeFullSubgroups),
                        .minSize = size.minSubgroupSize,
                        .maxSize = size.maxSubgroupSize};
    }
    driverInfo_ = std::string(drv.driverName.data()) + " " + drv.driverInfo.data();
    driverId_ = drv.driverID;
}

void Context::requireDrawing(const std::string& what) const {
    if (driverId_ != vk::DriverId::eMesaLlvmpipe) return;
    int llvm = 0, bits = 0; // the device name reads "llvmpipe (LLVM 15.0.6, 512 bits)"
    if (std::sscanf(deviceName().c_str(), "llvmpipe (LLVM %d.%*[^,], %d bits)", &llvm, &bits) != 2) return;
    // Seen with LLVM 15 (Mesa 22.3, Debian 12); refused for the older ones too rather than risk it.
    if (llvm > 0 && llvm <= 15 && bits >= 512)
        deviceLimitError(what + ": on " + deviceName() +
                         ", LLVM 15 is known to crash compiling the shaders of a draw or a blit at " +
                         std::to_string(bits) + "-bit vectors (older LLVM is refused too); unset " +
                         "LP_NATIVE_VECTOR_WIDTH (or set 256) or use a GPU");
}

void Context::createDevice(const ContextOptions& options) {
    auto families = physical_.getQueueFamilyProperties();
    // A family that also draws (the surface pass, render/surfaces.cpp) is preferred; every device
    // with a display has one. Without it meshes are refused.
    bool found = false;
    const auto both = vk::QueueFlagBits::eCompute | vk::QueueFlagBits::eGraphics;
    for (std::uint32_t i = 0; i < families.size() && !graphics_; ++i)
        if ((families[i].queueFlags & both) == both) queueFamily_ = i, found = graphics_ = true;
    for (std::uint32_t i = 0; i < families.size() && !found; ++i)
        if (families[i].queueFlags & vk::QueueFlagBits::eCompute) queueFamily_ = i, found = true;
    if (!found) throw Error(ErrorKind::Vulkan, deviceName() + " has no compute queue");

    float priority = 1.0f;
    vk::DeviceQueueCreateInfo queueInfo{
        .queueFamilyIndex = queueFamily_, .queueCount = 1, .pQueuePriorities = &priority};
    // maintenance4: glslang's SPIR-V 1.6 declares workgroup sizes with LocalSizeId.
    // dynamicRendering (1.3) and multiview (1.1) are required by those versions: the surface pass.
    // Subgroup size control where offered: fused mode requires its workgroup to be one subgroup.
    vk::PhysicalDeviceVulkan13Features f13{.subgroupSizeControl = sizeControl_.enabled,
                                           .computeFullSubgroups = sizeControl_.fullSubgroups,
                                           .synchronization2 = VK_TRUE,
                                           .dynamicRendering = VK_TRUE,
                                           .maintenance4 = VK_TRUE};
    vk::PhysicalDeviceVulkan12Features f12{.pNext = &f13, .hostQueryReset = VK_TRUE};
    vk::PhysicalDeviceVulkan11Features f11{.pNext = &f12, .multiview = VK_TRUE};
    vk::PhysicalDeviceFeatures2 f2{.pNext = &f11};
    vk::DeviceCreateInfo deviceInfo{.pNext = &f2,
                                    .queueCreateInfoCount = 1,
                                    .pQueueCreateInfos = &queueInfo,
                                    .enabledExtensionCount = std::uint32_t(options.deviceExtensions.size()),
                                    .ppEnabledExtensionNames = options.deviceExtensions.data()};
    if (properties_.apiVersion < VK_API_VERSION_1_3)
        deviceLimitError(deviceName() + " supports Vulkan " +
                         std::to_string(VK_API_VERSION_MAJOR(properties_.apiVersion)) + "." +
                         std::to_string(VK_API_VERSION_MINOR(properties_.apiVersion)) +
                         "; stereocast needs Vulkan 1.3");
    device_ = SC_VK(physical_.createDevice(deviceInfo));
    queue_ = SC_VK(device_.getQueue(queueFamily_, 0));
    pool_ = SC_VK(device_.createCommandPool(
        {.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer, .queueFamilyIndex = queueFamily_}));
    name(*queue_, "compute-queue");
    name(*pool_, "command-pool");
}

Context::~Context() {
    waitIdleNoThrow();
}

void Context::waitIdleNoThrow() const noexcept {
    if (*device_) vkDeviceWaitIdle(*device_);
}

void Context::submit(const vk::SubmitInfo2& info, vk::Fence fence) const {
    unsigned n = ++submissions_;
    if (n == debug::failSubmitFromEnv())
        throwResult(VK_ERROR_DEVICE_LOST, "queue submission (injected by STEREOCAST_FAIL_SUBMIT)", __FILE__,
                    __LINE__);
    SC_VK(queue_.submit2(info, fence));
}

void Context::waitFence(vk::Fence fence) const {
    // vk::raii's waitForFences throws vk::SystemError on a lost device: SC_VK turns it into sc::Error.
    vk::Result r = SC_VK(device_.waitForFences(fence, VK_TRUE, UINT64_MAX));
    if (r != vk::Result::eSuccess) throwResult(VkResult(r), "vkWaitForFences", __FILE__, __LINE__);
}

std::uint32_t Context::memoryType(std::uint32_t typeBits, vk::MemoryPropertyFlags flags) const {
    for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
        if ((typeBits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
    deviceLimitError(deviceName() + " has no memory type with the requested properties");
}

void Context::submitAndWait(const std::function<void(vk::CommandBuffer)>& record) const {
    auto cmds = SC_VK(device_.allocateCommandBuffers(
        {.commandPool = *pool_, .level = vk::CommandBufferLevel::ePrimary, .commandBufferCount = 1}));
    vk::raii::CommandBuffer& cmd = cmds.front();
    SC_VK(cmd.begin({.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit}));
    record(*cmd);
    SC_VK(cmd.end());
    vk::raii::Fence fence = SC_VK(device_.createFence({}));
    vk::CommandBufferSubmitInfo cmdInfo{.commandBuffer = *cmd};
    vk::SubmitInfo2 submit{.commandBufferInfoCount = 1, .pCommandBufferInfos = &cmdInfo};
    this->submit(submit, *fence);
    waitFence(*fence);
}

void Context::setName(vk::ObjectType type, std::uint64_t handle, const std::string& text) const {
    if (!debugUtils_ || !*device_) return;
    vk::DebugUtilsObjectNameInfoEXT info{
        .objectType = type, .objectHandle = handle, .pObjectName = text.c_str()};
    device_.setDebugUtilsObjectNameEXT(info);
}

VkBool32 Context::onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT, VkDebugUtilsMessageTypeFlagsEXT,
                            const VkDebugUtilsMessengerCallbackDataEXT* data, void* self) {
    auto* ctx = static_cast<Context*>(self);
    std::uint32_t n = ++ctx->validationMessages_;
    if (n <= 20 || debug::verboseFromEnv())
        std::fprintf(stderr, "stereocast: validation: %s\n",
                     data && data->pMessage ? data->pMessage : "(no text)");
    return VK_FALSE;
}

vk::DeviceSize Context::largestHeapBytes() const {
    vk::DeviceSize largest = 0;
    for (std::uint32_t i = 0; i < memory_.memoryHeapCount; ++i)
        largest = std::max(largest, memory_.memoryHeaps[i].size);
    return largest;
}

} // namespace sc::gpu
