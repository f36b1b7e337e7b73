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
    std::uint32_t samples = 0;  // random: extra samples per sample (0, 4, 8, ..., 64: N directions x 4 steps)
    std::uint32_t seed = 1;     // random directions
};

// Extra volume samples each shaded sample takes (0, 6, 24, 14, N*steps).
std::uint32_t extraSamples(const ShadingOptions& o);

// textureToHead: the frame's volume pose; stepMetres: the march step (probes step twice that).
shader::ShadingUniforms makeShading(const ShadingOptions& o, const glm::dmat4& textureToHead, double stepMetres,
                                    const Volume& volume);

} // namespace sc::render
