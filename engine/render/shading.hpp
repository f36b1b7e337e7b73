// Shading models (paper §4.1) as CPU-side parameters -> ShadingUniforms (shaders/shading.h).
#pragma once
#include "shaders/shading.h"
#include "volume/volume.hpp"
#include <glm/mat4x4.hpp>
#include <string>

namespace sc::render {

enum class ShadingModel { None, Phong, Shadow, AmbientOcclusion, Random };
ShadingModel parseShadingModel(const std::string& text); // none|phong|shadow|ao|random
const char* shadingModelName(ShadingModel m);

struct ShadingOptions {
    ShadingModel model = ShadingModel::None;
    std::uint32_t samples = 0; // random: extra samples per sample (0, 4, 8, ..., 64: N directions x 4 steps)
    std::uint32_t seed = 1;    // random directions
};

// Extra volume samples each shaded sample takes (0, 6, 24, 14, N*steps).
std::uint32_t extraSamples(const ShadingOptions& o);

// The compile-time and specialization choices a shading model makes in the ray-cast pipelines: the
// SHADING_* variant (random shading with no steps compiles as SHADING_RANDOM_UNOCCLUDED), the random
// directions and steps (shading.glsl's constant_id 0 and 1) and empty-space skipping.
struct CastVariant {
    int shading = SHADING_NONE;
    int directions = 1, steps = 0;
    bool skip = false;
    auto operator<=>(const CastVariant&) const = default;
};
CastVariant castVariant(const ShadingOptions& o, bool skipEmpty);

// textureToHead: the frame's volume pose; stepMetres: the march step (probes step twice that).
shader::ShadingUniforms makeShading(const ShadingOptions& o, const glm::dmat4& textureToHead,
                                    double stepMetres, const Volume& volume);

} // namespace sc::render
