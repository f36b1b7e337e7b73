// VkResult checking. SC_VK_CHECK(expr) checks a C-API result; SC_VK(expr) wraps a vulkan.hpp call
// (which throws vk::SystemError) and rethrows as sc::Error. Both report file, line, the expression
// and the result's name.
#pragma once
#include "core/error.hpp"
#include <string>
#include <vulkan/vulkan_raii.hpp>

namespace sc::gpu {

const char* resultName(VkResult r);

[[noreturn]] void throwResult(VkResult r, const char* expr, const char* file, int line);

inline void checkResult(VkResult r, const char* expr, const char* file, int line) {
    if (r != VK_SUCCESS) throwResult(r, expr, file, line);
}

template <class F> decltype(auto) guarded(F&& f, const char* expr, const char* file, int line) {
    try {
        return f();
    } catch (const vk::SystemError& e) {
        throwResult(static_cast<VkResult>(e.code().value()), expr, file, line);
    }
}

} // namespace sc::gpu

#define SC_VK_CHECK(expr) ::sc::gpu::checkResult(static_cast<VkResult>(expr), #expr, __FILE__, __LINE__)
#define SC_VK(expr) ::sc::gpu::guarded([&]() -> decltype(auto) { return expr; }, #expr, __FILE__, __LINE__)
