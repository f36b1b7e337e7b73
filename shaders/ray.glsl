// Ray set-up and classification shared by the ray-cast variants. Requires `frame` (FrameUniforms),
// `shading` (ShadingUniforms), `volumeTex` and `tfTex` to be declared by the including shader.
#ifndef SC_RAY_GLSL
#define SC_RAY_GLSL
#include "shading.glsl"

struct Ray {
    vec3 origin;         // texture space, at t = 0 (the eye)
    vec3 direction;      // texture space per unit eye depth
    int kBegin, kEnd;    // samples at depths t = k * dt for k in [kBegin, kEnd]; empty when the ray misses
    float dt;            // depth increment per step
    float alphaExponent; // opacity correction for this ray's step
};

// Eye-space direction of column i (may lie outside [0, width) for guard-band rays) and row j.
vec3 eyeDirection(int eye, int i, int j) {
    vec4 tg = frame.eyes[eye].tangents;
    float u = (float(i) + 0.5) / float(frame.size.x);
    float v = (float(j) + 0.5) / float(frame.size.y);
    return vec3(mix(tg.x, tg.y, u), mix(tg.z, tg.w, v), 1.0);
}

// Samples lie on a grid of depths shared by the rays of an 8x8 tile (columns i & ~7 .. +7): the
// depth step is the world step over the tile's longest direction (a corner's: |d| is convex), so no
// ray of the tile steps further than the nominal step, and rays of a tile cross right-pixel
// boundaries at the same sample indices (raycast.comp keeps the SIMD lanes of a tile in step).
Ray setupRay(int eye, int i, int j) {
    vec3 d = eyeDirection(eye, i, j);
    mat4 eyeToTexture = frame.eyes[eye].eyeToTexture;
    Ray r;
    r.origin = (eyeToTexture * vec4(0.0, 0.0, 0.0, 1.0)).xyz;
    r.direction = (eyeToTexture * vec4(d, 0.0)).xyz;
    // Slab test against [0,1]^3; a zero component gives +-inf, which the min/max handle.
    vec3 inv = 1.0 / r.direction;
    vec3 t0 = (vec3(0.0) - r.origin) * inv;
    vec3 t1 = (vec3(1.0) - r.origin) * inv;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    float tEnter = max(max(max(tmin.x, tmin.y), tmin.z), frame.march.x);
    float tExit = min(min(tmax.x, tmax.y), tmax.z);
    int i0 = i & ~7, j0 = j & ~7;
    float longest = max(max(length(eyeDirection(eye, i0, j0)), length(eyeDirection(eye, i0 + 7, j0))),
                        max(length(eyeDirection(eye, i0, j0 + 7)), length(eyeDirection(eye, i0 + 7, j0 + 7))));
    r.dt = frame.march.y / longest;
    r.alphaExponent = frame.march.w * length(d) / longest;
    r.kBegin = 1;
    r.kEnd = 0;
    if (tEnter <= tExit) {
        r.kBegin = int(ceil(tEnter / r.dt));
        r.kEnd = int(floor(tExit / r.dt));
    }
    return r;
}

// Classified sample at depth t: TF colour with opacity corrected for the step, premultiplied.
vec4 classify(Ray r, float t) {
    vec3 p = r.origin + t * r.direction;
    vec4 c = texture(tfTex, frame.classifyMap.x * texture(volumeTex, p).r + frame.classifyMap.y);
    float a = 1.0 - pow(max(1.0 - c.a, 0.0), r.alphaExponent);
#if SC_SHADING == SHADING_NONE
    return vec4(c.rgb * a, a);
#else
    // Transparent samples are not shaded: they contribute nothing either way. One unoccluded light
    // is a single multiply, cheaper than the branch.
#if SC_SHADING == SHADING_RANDOM_UNOCCLUDED
    bool shaded = true;
#else
    bool shaded = a > 0.0;
#endif
    vec3 rgb = shaded ? shade(p, c.rgb) : c.rgb;
    return vec4(rgb * a, a);
#endif
}

// Front-to-back "over": dst in front of src.
void blendUnder(inout vec4 dst, vec4 src) {
    dst += (1.0 - dst.a) * src;
}

#endif
