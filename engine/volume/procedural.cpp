// Built-in volumes, generated in code so the default job and the tests need no files.
#include "core/error.hpp"
#include "volume/volume.hpp"
#include <algorithm>
#include <cmath>
#include <functional>
#include <glm/glm.hpp>

namespace sc {
namespace {

// Samples f over [-1,1]^3 at voxel centres into R16 texels (values clamped to [0,1]).
Volume sampled(const std::string& name, std::uint32_t n, const std::function<float(glm::vec3)>& f) {
    Volume v;
    v.name = name;
    v.dims = glm::uvec3(n);
    v.spacing = glm::vec3(1.0f);
    v.sourceType = ScalarType::U16;
    v.format = TexelFormat::R16;
    v.valueMin = 0.0;
    v.valueMax = 1.0;
    v.texels16.resize(v.voxelCount());
    for (std::uint32_t z = 0; z < n; ++z)
        for (std::uint32_t y = 0; y < n; ++y)
            for (std::uint32_t x = 0; x < n; ++x) {
                glm::vec3 p = (glm::vec3(x, y, z) + 0.5f) / float(n) * 2.0f - 1.0f;
                float value = std::clamp(f(p), 0.0f, 1.0f);
                v.texels16[v.index(x, y, z)] = std::uint16_t(std::lround(value * 65535.0f));
            }
    return v;
}

// Smooth inside-indicator of an ellipsoid: 1 inside, 0 outside, over a band of `soft` (in [-1,1] units).
float ellipsoid(glm::vec3 p, glm::vec3 centre, glm::vec3 radii, float soft) {
    float d = glm::length((p - centre) / radii) - 1.0f;
    float r = std::min({radii.x, radii.y, radii.z});
    return 1.0f - glm::smoothstep(-soft, soft, d * r);
}

float phantom(glm::vec3 p) {
    const float soft = 0.03f;
    float v = 0.0f;
    v = std::max(v, 0.25f * ellipsoid(p, {0, 0, 0}, {0.85f, 0.7f, 0.75f}, soft)); // body
    v = std::max(v, 0.45f * ellipsoid(p, {-0.3f, 0.05f, 0.1f}, {0.3f, 0.45f, 0.35f}, soft));
    v = std::max(v, 0.6f * ellipsoid(p, {0.35f, -0.15f, -0.1f}, {0.25f, 0.2f, 0.4f}, soft));
    v = std::max(v, 0.8f * ellipsoid(p, {0.0f, 0.35f, 0.2f}, {0.15f, 0.12f, 0.15f}, soft));
    v = std::max(v, 1.0f * ellipsoid(p, {0.3f, 0.3f, -0.35f}, {0.08f, 0.08f, 0.08f}, soft));
    v = std::max(v, 0.95f * ellipsoid(p, {-0.35f, -0.4f, -0.2f}, {0.1f, 0.06f, 0.12f}, soft));
    // A hollow shell inside the body: a ring the stereo disparity test sees clearly.
    float shell = ellipsoid(p, {0.05f, 0.0f, 0.0f}, {0.6f, 0.55f, 0.6f}, soft) -
                  ellipsoid(p, {0.05f, 0.0f, 0.0f}, {0.55f, 0.5f, 0.55f}, soft);
    v = std::max(v, 0.35f * shell);
    return v;
}

// Marschner & Lobb 1994, alpha = 0.25, f_M = 6, over [-1,1]^3.
float marschnerLobb(glm::vec3 p) {
    const float alpha = 0.25f, fm = 6.0f, pi = 3.14159265358979f;
    float r = std::sqrt(p.x * p.x + p.y * p.y);
    float rho = std::cos(2.0f * pi * fm * std::cos(pi * r / 2.0f));
    return (1.0f - std::sin(pi * p.z / 2.0f) + alpha * (1.0f + rho)) / (2.0f * (1.0f + alpha));
}

} // namespace

std::vector<std::string> builtinVolumeNames() {
    return {"phantom", "box", "marschner-lobb", "sphere"};
}

bool isBuiltinVolume(const std::string& name) {
    auto names = builtinVolumeNames();
    return std::find(names.begin(), names.end(), name) != names.end();
}

Volume makeBuiltinVolume(const std::string& name, std::uint32_t size) {
    if (size != 0 && (size < 2 || size > 1024))
        inputError("built-in volume size " + std::to_string(size) + " is outside 2..1024");
    if (name == "phantom") return sampled(name, size ? size : 128, phantom);
    if (name == "marschner-lobb") return sampled(name, size ? size : 64, marschnerLobb);
    if (name == "sphere")
        return sampled(name, size ? size : 64, [](glm::vec3 p) {
            return ellipsoid(p, {0, 0, 0}, glm::vec3(0.2f), 0.02f);
        });
    if (name == "box") {
        // The paper's solid box: every voxel of a 64^3 grid at one density.
        Volume v;
        v.name = name;
        v.dims = glm::uvec3(size ? size : 64);
        v.sourceType = ScalarType::U8;
        v.format = TexelFormat::R8;
        v.texels8.assign(v.voxelCount(), 200);
        return v;
    }
    std::string all;
    for (const auto& n : builtinVolumeNames())
        all += (all.empty() ? "" : ", ") + n;
    inputError("unknown built-in volume '" + name + "' (built-ins: " + all + ")");
}

} // namespace sc
