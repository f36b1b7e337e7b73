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

// The GPU's TF texel filter: colour and log2 transmittance (TransferFunction::gpuTable).
glm::vec4 sampleTf(const TransferFunction& tf, float s) {
    const auto& table = tf.gpuTable();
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

// Opacity over `steps` reference steps from a filtered log2 transmittance (shading.glsl).
float opacityForStep(float log2Transmittance, float steps) {
    return log2Transmittance < 0.0f ? 1.0f - std::exp2(steps * log2Transmittance) : 0.0f;
}

float probeOpacity(const shader::ShadingUniforms& sh, const Classifier& c, glm::vec3 p) {
    return opacityForStep(c.at(p).a, sh.probe.x);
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

// Whether texture-space point p lies on the cut side of any of the first `count` half-spaces.
bool cutAway(const glm::vec4* planes, int count, glm::vec3 p) {
    for (int c = 0; c < count; ++c)
        if (glm::dot(glm::vec3(planes[c]), p) + planes[c].w < 0.0f) return true;
    return false;
}

// Meshes in one eye's space: each triangle's corners, normals and uvs, and its material.
struct EyeTriangle {
    glm::vec3 p[3], n[3], texture[3];
    glm::vec2 uv[3];
    const mesh::Material* material;
    const mesh::Texture* image;
};

std::vector<EyeTriangle> eyeTriangles(const FrameSetup& setup, int eye, std::span<const mesh::Mesh> meshes) {
    const glm::mat4& toEye = setup.mesh.physicalToEye[eye];
    glm::mat3 normalToEye(toEye);
    std::vector<EyeTriangle> out;
    for (const auto& m : meshes)
        for (const auto& d : m.draws)
            for (std::uint32_t k = d.firstIndex; k + 2 < d.firstIndex + d.indexCount + 0u; k += 3) {
                EyeTriangle t{};
                t.material = &m.materials[d.material];
                t.image = t.material->texture >= 0 ? &m.textures[std::size_t(t.material->texture)] : nullptr;
                for (int c = 0; c < 3; ++c) {
                    const mesh::Vertex& v = m.vertices[m.indices[k + std::uint32_t(c)]];
                    t.p[c] = glm::vec3(toEye * glm::vec4(v.position, 1.0f));
                    t.n[c] = normalToEye * v.normal;
                    t.texture[c] = glm::vec3(setup.mesh.physicalToTexture * glm::vec4(v.position, 1.0f));
                    t.uv[c] = v.uv;
                }
                out.push_back(t);
            }
    return out;
}

glm::vec4 sampleTexture(const mesh::Texture& t, glm::vec2 uv) { // bilinear, repeat
    auto texel = [&](int x, int y) {
        x = ((x % int(t.width)) + int(t.width)) % int(t.width);
        y = ((y % int(t.height)) + int(t.height)) % int(t.height);
        const std::uint8_t* q = &t.rgba[(std::size_t(y) * t.width + std::size_t(x)) * 4];
        return glm::vec4(q[0], q[1], q[2], q[3]) / 255.0f;
    };
    float x = uv.x * float(t.width) - 0.5f, y = uv.y * float(t.height) - 0.5f;
    int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    float fx = x - float(x0), fy = y - float(y0);
    return glm::mix(glm::mix(texel(x0, y0), texel(x0 + 1, y0), fx),
                    glm::mix(texel(x0, y0 + 1), texel(x0 + 1, y0 + 1), fx), fy);
}

// The nearest kept surface along eye direction d: rgb lit colour, a its depth (SC_NO_SURFACE: none).
glm::vec4 surfaceAlong(const FrameSetup& setup, glm::vec3 d, const std::vector<EyeTriangle>& triangles) {
    float best = float(SC_NO_SURFACE);
    glm::vec4 out(0.0f, 0.0f, 0.0f, float(SC_NO_SURFACE));
    for (const auto& t : triangles) {
        glm::vec3 e1 = t.p[1] - t.p[0], e2 = t.p[2] - t.p[0], h = glm::cross(d, e2);
        float det = glm::dot(e1, h);
        if (std::abs(det) < 1e-20f) continue;
        glm::vec3 s = -t.p[0];
        float u = glm::dot(s, h) / det;
        glm::vec3 q = glm::cross(s, e1);
        float v = glm::dot(d, q) / det, z = glm::dot(e2, q) / det; // the hit is z * d, at depth z
        if (u < 0.0f || v < 0.0f || u + v > 1.0f || !(z > 0.0f) || z >= best) continue;
        float w0 = 1.0f - u - v;
        glm::vec4 color = t.material->baseColor;
        if (t.image) color *= sampleTexture(*t.image, w0 * t.uv[0] + u * t.uv[1] + v * t.uv[2]);
        if (t.material->alphaMode == mesh::AlphaMode::Mask && color.a < t.material->alphaCutoff) continue;
        glm::vec3 texture = w0 * t.texture[0] + u * t.texture[1] + v * t.texture[2];
        if (cutAway(setup.mesh.clipPlanes, setup.mesh.clip.x, texture)) continue;
        glm::vec3 position = z * d, normal = w0 * t.n[0] + u * t.n[1] + v * t.n[2];
        // mesh.h litSurface
        glm::vec3 view = glm::normalize(-position);
        float len = glm::length(normal);
        glm::vec3 n = len > 1e-20f ? normal / len : view;
        float diffuse = std::abs(glm::dot(n, view));
        glm::vec3 lit =
            glm::vec3(color) * (0.3f + 0.7f * diffuse) + glm::vec3(0.15f * std::pow(diffuse, 40.0f));
        best = z;
        out = glm::vec4(lit, z);
    }
    return out;
}

glm::vec4 castPixel(const FrameSetup& setup, int eye, int i, int j, const Classifier& cl,
                    const std::vector<EyeTriangle>& triangles) {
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
    glm::vec4 surface = triangles.empty() ? glm::vec4(0.0f, 0.0f, 0.0f, float(SC_NO_SURFACE))
                                          : surfaceAlong(setup, d, triangles);
    if (tEnter <= tExit) {
        int kEnd = int(std::floor(tExit / dt));
        if (surface.a < float(SC_NO_SURFACE)) // samples in front of the surface only
            kEnd = int(std::min(float(kEnd), std::ceil(surface.a / dt) - 1.0f));
        for (int k = int(std::ceil(tEnter / dt)); k <= kEnd; ++k) {
            float t = float(k) * dt;
            glm::vec3 p = origin + t * dir;
            if (cutAway(f.clipPlanes, f.size.w, p)) continue; // per sample; the GPU clips the interval
            glm::vec4 c = cl.at(p);
            float a = opacityForStep(c.a, exponent);
            glm::vec3 rgb = a > 0.0f ? shade(setup.shading, cl, p, glm::vec3(c)) : glm::vec3(c);
            glm::vec4 s(rgb * a, a);
            acc += (1.0f - acc.a) * s;
            if (acc.a >= f.march.z) break;
        }
    }
    if (surface.a < float(SC_NO_SURFACE)) acc += (1.0f - acc.a) * glm::vec4(glm::vec3(surface), 1.0f);
    glm::vec3 rgb = glm::vec3(acc) + (1.0f - acc.a) * glm::vec3(f.background);
    return glm::vec4(rgb, acc.a);
}

} // namespace

ImageRGBA castEyeCpu(const FrameSetup& f, int eye, const Volume& volume, const TransferFunction& tf,
                     unsigned threads) {
    return castEyeCpu(f, eye, volume, tf, {}, threads);
}

ImageRGBA castEyeCpu(const FrameSetup& f, int eye, const Volume& volume, const TransferFunction& tf,
                     std::span<const mesh::Mesh> meshes, unsigned threads) {
    std::vector<EyeTriangle> triangles;
    if (f.uniforms.surfaces.x != 0) triangles = eyeTriangles(f, eye, meshes);
    ImageRGBA img(std::uint32_t(f.uniforms.size.x), std::uint32_t(f.uniforms.size.y));
    Classifier cl{volume, tf, glm::vec2(f.uniforms.classifyMap)};
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            for (std::uint32_t y = t; y < img.height; y += threads)
                for (std::uint32_t x = 0; x < img.width; ++x)
                    img.at(x, y) = castPixel(f, eye, int(x), int(y), cl, triangles);
        });
    for (auto& th : pool)
        th.join();
    return img;
}

} // namespace sc::render
