#include "vk/check.hpp"
#include <filesystem>

namespace sc::gpu {

const char* resultName(VkResult r) {
    switch (r) {
#define SC_CASE(x)                                                                                           \
    case x:                                                                                                  \
        return #x
        SC_CASE(VK_SUCCESS);
        SC_CASE(VK_NOT_READY);
        SC_CASE(VK_TIMEOUT);
        SC_CASE(VK_EVENT_SET);
        SC_CASE(VK_EVENT_RESET);
        SC_CASE(VK_INCOMPLETE);
        SC_CASE(VK_SUBOPTIMAL_KHR);
        SC_CASE(VK_ERROR_OUT_OF_HOST_MEMORY);
        SC_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY);
        SC_CASE(VK_ERROR_INITIALIZATION_FAILED);
        SC_CASE(VK_ERROR_DEVICE_LOST);
        SC_CASE(VK_ERROR_MEMORY_MAP_FAILED);
        SC_CASE(VK_ERROR_LAYER_NOT_PRESENT);
        SC_CASE(VK_ERROR_EXTENSION_NOT_PRESENT);
        SC_CASE(VK_ERROR_FEATURE_NOT_PRESENT);
        SC_CASE(VK_ERROR_INCOMPATIBLE_DRIVER);
        SC_CASE(VK_ERROR_TOO_MANY_OBJECTS);
        SC_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED);
        SC_CASE(VK_ERROR_FRAGMENTED_POOL);
        SC_CASE(VK_ERROR_OUT_OF_POOL_MEMORY);
        SC_CASE(VK_ERROR_SURFACE_LOST_KHR);
        SC_CASE(VK_ERROR_NATIVE_WINDOW_IN_USE_KHR);
        SC_CASE(VK_ERROR_OUT_OF_DATE_KHR);
        SC_CASE(VK_ERROR_VALIDATION_FAILED_EXT);
        SC_CASE(VK_ERROR_UNKNOWN);
#undef SC_CASE
    default:
        return "VK_RESULT_UNKNOWN";
    }
}

void throwResult(VkResult r, const char* expr, const char* file, int line) {
    std::string where = std::filesystem::path(file).filename().string() + ":" + std::to_string(line);
    std::string msg = where + ": " + expr + " failed with " + resultName(r);
    bool limit = r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY ||
                 r == VK_ERROR_TOO_MANY_OBJECTS || r == VK_ERROR_FORMAT_NOT_SUPPORTED;
    if (limit) msg += " (the request exceeds what this Vulkan device offers)";
    throw Error(limit ? ErrorKind::DeviceLimit : ErrorKind::Vulkan, msg);
}

} // namespace sc::gpu
