// The descriptor bindings a SPIR-V module declares (set 0), read from its decorations and types, so
// a pipeline can check its code against the layout it is created with (after zeux/niagara's
// parseShader). Only what the engine's compute shaders use is recognised.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>
#include <vulkan/vulkan.hpp>

namespace sc::gpu {

struct ReflectedBinding {
    std::uint32_t set = 0, binding = 0;
    vk::DescriptorType type = vk::DescriptorType::eSampler;
};

// Throws an internal error (naming `what`) for a malformed module or an unsupported resource type.
std::vector<ReflectedBinding> reflectBindings(std::span<const std::uint32_t> code, const std::string& what);

} // namespace sc::gpu
