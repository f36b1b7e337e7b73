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
    auto at = [&](int x, int y, int z) { return v.texel(std::uint32_t(x), std::uint32_t(y), std::uint32_t(z)); };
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

glm::vec4 castPixel(const shader::FrameUniforms& f, int eye, int i, int j, const Volume& v, const TransferFunction& tf) {
    const glm::vec4 tg = f.eyes[eye].tangents;
    float u = (float(i) + 0.5f) / float(f.size.x);
    float w = (float(j) + 0.5f) / float(f.size.y);
    glm::vec3 d(tg.x + (tg.y - tg.x) * u, tg.z + (tg.w - tg.z) * w, 1.0f);
    const glm::mat4& m = f.eyes[eye].eyeToTexture;
    glm::vec3 origin = glm::vec3(m * glm::vec4(0, 0, 0, 1));
    glm::vec3 dir = glm::vec3(m * glm::vec4(d, 0));
    float tEnter = -INFINITY, tExit = INFINITY;
    for (int a = 0; a < 3; ++a) {
        float inv = 1.0f / dir[a];
        float t0 = (0.0f - origin[a]) * inv, t1 = (1.0f - origin[a]) * inv;
        tEnter = std::max(tEnter, std::min(t0, t1));
        tExit = std::min(tExit, std::max(t0, t1));
    }
    float tBegin = std::max(tEnter, f.march.x);
    float dt = f.march.y / glm::length(d);
    glm::vec4 acc(0.0f);
    if (tBegin <= tExit) {
        for (int k = 0;; ++k) {
            float t = tBegin + float(k) * dt;
            if (t > tExit) break;
            glm::vec4 c = sampleTf(tf, sampleVolume(v, origin + t * dir));
            float a = 1.0f - std::pow(std::max(1.0f - c.a, 0.0f), f.march.w);
            glm::vec4 s(glm::vec3(c) * a, a);
            acc += (1.0f - acc.a) * s;
            if (acc.a >= f.march.z) break;
        }
    }
    glm::vec3 rgb = glm::vec3(acc) + (1.0f - acc.a) * glm::vec3(f.background);
    return glm::vec4(rgb, acc.a);
}

} // namespace

ImageRGBA castEyeCpu(const shader::FrameUniforms& f, int eye, const Volume& volume, const TransferFunction& tf,
                     unsigned threads) {
    ImageRGBA img(std::uint32_t(f.size.x), std::uint32_t(f.size.y));
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            for (std::uint32_t y = t; y < img.height; y += threads)
                for (std::uint32_t x = 0; x < img.width; ++x) img.at(x, y) = castPixel(f, eye, int(x), int(y), volume, tf);
        });
    for (auto& th : pool) th.join();
    return img;
}

} // namespace sc::render
