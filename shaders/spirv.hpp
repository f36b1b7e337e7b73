// SPIR-V of every pipeline, compiled at build time and embedded (shaders/CMakeLists.txt).
#pragma once
#include <cstdint>
#include <span>
#include <string_view>

namespace sc::shaders {
// Empty span when no shader of that name was built.
std::span<const std::uint32_t> spirv(std::string_view name);
} // namespace sc::shaders
