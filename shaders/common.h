// Shared between GLSL and C++: the prelude every pipeline header includes. In C++ the GLSL vector
// and matrix types are GLM aliases inside sc::shader, so a struct declared once has one layout in
// both languages; each pipeline header static_asserts the sizes that the std140/std430 rules fix.
#ifndef SC_SHADERS_COMMON_H
#define SC_SHADERS_COMMON_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace sc::shader {
using vec2 = glm::vec2;
using vec4 = glm::vec4;
using ivec4 = glm::ivec4;
using uvec4 = glm::uvec4;
using mat4 = glm::mat4;
using uint = std::uint32_t;
} // namespace sc::shader
#define SC_SHADER_NAMESPACE_BEGIN namespace sc::shader {
#define SC_SHADER_NAMESPACE_END }
#else
#define SC_SHADER_NAMESPACE_BEGIN
#define SC_SHADER_NAMESPACE_END
#endif

// Push-constant budget every device guarantees (Vulkan minimum maxPushConstantsSize).
#define SC_MAX_PUSH_CONSTANT_BYTES 128

#endif
