#include "render/cpu_oracle.hpp"
#include <algorithm>
#include <cmath>
#include <thread>

namespace sc::render {
namespace {

// Linear filtering of a clamp-to-edge texture at normalised coordinate u over n texels.
struct Tap {
    int i0, i1;
    float w;
};
Tap tap(float u, std::uint32_t n) {
    float x = u * float(n) - 0.5f;
    float f = std::floor(x);
    int i = int(f);
    int last = int(n) - 1;
    return {std::clamp(i, 0, last), std::clamp(i + 1, 0, last), x - f};
}

float sampleVolume(const Volume& v, glm::vec3 p) {
    Tap tx = tap(p.x, v.dims.x), ty = tap(p.y, v.dims.y), tz = tap(p.z, v.dims.z);
    auto at = [&](int x, int y, int z) {
        return v.texel(std::uint32_t(x), std::uint32_t(y), std::uint32_t(z));
    };
    auto lerp = [](float a, float b, float w) { return a + (b - a) * w; };
    float c00 = lerp(at(tx.i0, ty.i0, tz.i0), at(tx.i1, ty.i0, tz.i0), tx.w);
    float c10 = lerp(at(tx.i0, ty.i1, tz.i0), at(tx.i1, ty.i1, tz.i0), tx.w);
    float c01 = lerp(at(tx.i0, ty.i0, tz.i1), at(tx.i1, ty.i0, tz.i1), tx.w);
    float c11 = lerp(at(tx.i0, ty.i1, tz.i1), at(tx.i1, ty.i1, tz.i1), tx.w);
    return lerp(lerp(c00, c10, ty.w), lerp(c01, c11, ty.w), tz.w);
}

glm::vec4 sampleTf(const TransferFunction& tf, float s) {
    const auto& table = tf.table();
    Tap t = tap(s, std::uint32_t(table.size()));
    return table[t.i0] + (table[t.i1] - table[t.i0]) * t.w;
}

// The volume, its transfer function and the frame's window (classifyMap) together.
struct Classifier {
    const Volume& v;
    const TransferFunction& tf;
    glm::vec2 map;
    glm::vec4 at(glm::vec3 p) const { return sampleTf(tf, map.x * sampleVolume(v, p) + map.y); }
};

float probeOpacity(const shader::ShadingUniforms& sh, const Classifier& c, glm::vec3 p) {
    float a = c.at(p).a;
    return 1.0f - std::pow(std::max(1.0f - a, 0.0f), sh.probe.x);
}

glm::vec3 shade(const shader::ShadingUniforms& sh, const Classifier& cl, glm::vec3 p, glm::vec3 rgb) {
    const Volume& v = cl.v;
    switch (sh.model.x) {
    case SHADING_PHONG: {
        glm::vec3 d(sh.gradientDelta);
        glm::vec3 g(sampleVolume(v, p + glm::vec3(d.x, 0, 0)) - sampleVolume(v, p - glm::vec3(d.x, 0, 0)),
                    sampleVolume(v, p + glm::vec3(0, d.y, 0)) - sampleVolume(v, p - glm::vec3(0, d.y, 0)),
                    sampleVolume(v, p + glm::vec3(0, 0, d.z)) - sampleVolume(v, p - glm::vec3(0, 0, d.z)));
        glm::vec3 n = glm::vec3(sh.gradientToHead * glm::vec4(g, 0.0f));
        float len = glm::length(n);
        if (len <= 1e-6f) return rgb * sh.phong.x;
        n /= len;
        float diffuse = std::abs(glm::dot(n, glm::vec3(sh.lightHead)));
        float specular = std::pow(std::abs(glm::dot(n, glm::vec3(sh.halfHead))), sh.phong.w);
        return rgb * (sh.phong.x + sh.phong.y * diffuse) + glm::vec3(sh.phong.z * specular);
    }
    case SHADING_SHADOW: {
        float transmittance = 1.0f;
        for (int m = 1; m <= SHADING_SHADOW_SAMPLES; ++m)
            transmittance *= 1.0f - probeOpacity(sh, cl, p + float(m) * glm::vec3(sh.light));
        return rgb * transmittance;
    }
    case SHADING_AO: {
        float occlusion = 0.0f;
        for (int m = 0; m < SHADING_AO_SAMPLES; ++m)
            occlusion += probeOpacity(sh, cl, p + glm::vec3(sh.offsets[m]));
        return rgb * (1.0f - occlusion / float(SHADING_AO_SAMPLES));
    }
    case SHADING_RANDOM: {
        glm::vec3 light(0.0f);
        for (int d = 0; d < sh.model.y; ++d) {
            float transmittance = 1.0f;
            for (int m = 1; m <= sh.model.z; ++m)
                transmittance *= 1.0f - probeOpacity(sh, cl, p + float(m) * glm::vec3(sh.offsets[d]));
            light += glm::vec3(sh.colors[d]) * transmittance;
        }
        return rgb * light / float(sh.model.y);
    }
    default:
        return rgb;
    }
}

glm::vec4 castPixel(const FrameSetup& setup, int eye, int i, int j, const Classifier& cl) {
    const shader::FrameUniforms& f = setup.uniforms;
    const glm::vec4 tg = f.eyes[eye].tangents;
    auto direction = [&](int x, int y) {
        float u = (float(x) + 0.5f) / float(f.size.x);
        float w = (float(y) + 0.5f) / float(f.size.y);
        return glm::vec3(tg.x + (tg.y - tg.x) * u, tg.z + (tg.w - tg.z) * w, 1.0f);
    };
    glm::vec3 d = direction(i, j);
    const glm::mat4& m = f.eyes[eye].eyeToTexture;
    glm::vec3 origin = glm::vec3(m * glm::vec4(0, 0, 0, 1));
    glm::vec3 dir = glm::vec3(m * glm::vec4(d, 0));
    float tEnter = -INFINITY, tExit = INFINITY;
    for (int a = 0; a < 3; ++a) {
        float inv = 1.0f / dir[a];
        float t0 = (f.boxMin[a] - origin[a]) * inv, t1 = (f.boxMax[a] - origin[a]) * inv;
        tEnter = std::max(tEnter, std::min(t0, t1));
        tExit = std::min(tExit, std::max(t0, t1));
    }
    tEnter = std::max(tEnter, f.march.x);
    // The depth grid of the ray's 8x8 tile: step over the tile's longest direction (its corners).
    int i0 = i & ~7, j0 = j & ~7;
    float longest =
        std::max(std::max(glm::length(direction(i0, j0)), glm::length(direction(i0 + 7, j0))),
                 std::max(glm::length(direction(i0, j0 + 7)), glm::length(direction(i0 + 7, j0 + 7))));
    float dt = f.march.y / longest;
    float exponent = f.march.w * glm::length(d) / longest;
    glm::vec4 acc(0.0f);
    if (tEnter <= tExit) {
        int kEnd = int(std::floor(tExit / dt));
        for (int k = int(std::ceil(tEnter / dt)); k <= kEnd; ++k) {
            float t = float(k) * dt;
            glm::vec3 p = origin + t * dir;
            bool cut = false; // tested per sample (the GPU clips the ray's interval instead)
            for (int c = 0; c < f.size.w; ++c)
                cut = cut || glm::dot(glm::vec3(f.clipPlanes[c]), p) + f.clipPlanes[c].w < 0.0f;
            if (cut) continue;
            glm::vec4 c = cl.at(p);
            float a = 1.0f - std::pow(std::max(1.0f - c.a, 0.0f), exponent);
            glm::vec3 rgb = a > 0.0f ? shade(setup.shading, cl, p, glm::vec3(c)) : glm::vec3(c);
            glm::vec4 s(rgb * a, a);
            acc += (1.0f - acc.a) * s;
            if (acc.a >= f.march.z) break;
        }
    }
    glm::vec3 rgb = glm::vec3(acc) + (1.0f - acc.a) * glm::vec3(f.background);
    return glm::vec4(rgb, acc.a);
}

} // namespace

ImageRGBA castEyeCpu(const FrameSetup& f, int eye, const Volume& volume, const TransferFunction& tf,
                     unsigned threads) {
    ImageRGBA img(std::uint32_t(f.uniforms.size.x), std::uint32_t(f.uniforms.size.y));
    Classifier cl{volume, tf, glm::vec2(f.uniforms.classifyMap)};
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            for (std::uint32_t y = t; y < img.height; y += threads)
                for (std::uint32_t x = 0; x < img.width; ++x)
                    img.at(x, y) = castPixel(f, eye, int(x), int(y), cl);
        });
    for (auto& th : pool)
        th.join();
    return img;
}

} // namespace sc::render
