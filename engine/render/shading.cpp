#include "render/shading.hpp"
#include "core/error.hpp"
#include "core/names.hpp"
#include <cmath>
#include <random>

namespace sc::render {

namespace {
constexpr Named<ShadingModel> kShadingModels[] = {{ShadingModel::None, "none"},
                                                  {ShadingModel::Phong, "phong"},
                                                  {ShadingModel::Shadow, "shadow"},
                                                  {ShadingModel::AmbientOcclusion, "ao"},
                                                  {ShadingModel::Random, "random"}};
} // namespace

ShadingModel parseShadingModel(const std::string& t) {
    return parseNamed(kShadingModels, t, "shading model");
}
const char* shadingModelName(ShadingModel m) {
    return nameOf(kShadingModels, m);
}

namespace {
// Random parameters: 0 samples = 1 unoccluded direction; else N = samples / 4 directions of 4 steps.
void randomLayout(const ShadingOptions& o, int& directions, int& steps) {
    if (o.samples % 4 != 0 || o.samples > 4 * SHADING_MAX_DIRECTIONS)
        inputError("--shading-samples " + std::to_string(o.samples) + " must be a multiple of 4 in 0.." +
                   std::to_string(4 * SHADING_MAX_DIRECTIONS));
    directions = o.samples == 0 ? 1 : int(o.samples / 4);
    steps = o.samples == 0 ? 0 : 4;
}
} // namespace

std::uint32_t extraSamples(const ShadingOptions& o) {
    switch (o.model) {
    case ShadingModel::None:
        return 0;
    case ShadingModel::Phong:
        return 6;
    case ShadingModel::Shadow:
        return SHADING_SHADOW_SAMPLES;
    case ShadingModel::AmbientOcclusion:
        return SHADING_AO_SAMPLES;
    case ShadingModel::Random: {
        int d, s;
        randomLayout(o, d, s);
        return std::uint32_t(d * s);
    }
    }
    return 0;
}

CastVariant castVariant(const ShadingOptions& o, bool skipEmpty) {
    CastVariant v{.shading = int(o.model), .skip = skipEmpty};
    if (o.model == ShadingModel::Random) {
        randomLayout(o, v.directions, v.steps);
        if (v.steps == 0) v.shading = SHADING_RANDOM_UNOCCLUDED, v.directions = 1;
    }
    return v;
}

shader::ShadingUniforms makeShading(const ShadingOptions& o, const glm::dmat4& textureToHead,
                                    double stepMetres, const Volume& volume) {
    shader::ShadingUniforms u{};
    glm::dmat3 toHead(textureToHead);
    glm::dmat3 toTexture = glm::inverse(toHead);
    auto offset = [&](glm::dvec3 headVector) { return glm::vec4(glm::vec3(toTexture * headVector), 0.0f); };
    const double probeStep = 2.0 * stepMetres; // one smallest voxel
    u.model = glm::ivec4(int(o.model), 0, 0, 0);
    // Light from the upper left, towards the viewer (eye space is y down, z forward).
    glm::dvec3 light = glm::normalize(glm::dvec3(-0.5, -1.0, -0.7));
    glm::dvec3 view(0.0, 0.0, -1.0); // towards the head: the same for both eyes
    u.lightHead = glm::vec4(glm::vec3(light), 0.0f);
    u.halfHead = glm::vec4(glm::vec3(glm::normalize(light + view)), 0.0f);
    u.light = offset(light * probeStep);
    u.phong = glm::vec4(0.3f, 0.7f, 0.3f, 20.0f);
    u.probe = glm::vec4(2.0f, 0.0f, 0.0f, 0.0f); // probe step = 2 reference steps
    u.gradientDelta = glm::vec4(1.0f / glm::vec3(volume.dims), 0.0f);
    // grad_head f = (d tex / d head)^T grad_tex f
    u.gradientToHead = glm::mat4(glm::mat3(glm::transpose(toTexture)));
    if (o.model == ShadingModel::AmbientOcclusion) {
        const double radius = 2.0 * probeStep;
        int m = 0;
        for (int axis = 0; axis < 3; ++axis)
            for (double sign : {-1.0, 1.0}) {
                glm::dvec3 d(0.0);
                d[axis] = sign;
                u.offsets[m++] = offset(d * radius);
            }
        for (int c = 0; c < 8; ++c) {
            glm::dvec3 d((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
            u.offsets[m++] = offset(glm::normalize(d) * radius);
        }
    }
    if (o.model == ShadingModel::Random) {
        int directions, steps;
        randomLayout(o, directions, steps);
        u.model.y = directions;
        u.model.z = steps;
        // Own mapping from mt19937 to [0,1): identical directions on every standard library.
        std::mt19937 rng(o.seed);
        auto uniform = [&] { return double(rng() >> 8) * (1.0 / 16777216.0); };
        for (int d = 0; d < directions; ++d) {
            double z = 2.0 * uniform() - 1.0, phi = 2.0 * M_PI * uniform();
            double r = std::sqrt(std::max(0.0, 1.0 - z * z));
            glm::dvec3 dir(r * std::cos(phi), r * std::sin(phi), z);
            u.offsets[d] = offset(dir * probeStep);
            u.colors[d] = glm::vec4(glm::vec3(glm::abs(dir)), 1.0f);
        }
    }
    return u;
}

} // namespace sc::render
