#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_basic : require
// Right-eye composite (paper §3.2-3.3): right column c can only be reached by the left rays
// i in [c - window.y, c - window.x]; the right-most of them holds its front-most segment, so the
// entry layer is (c - window.x) mod L and the blend walks i downwards, layer index modulo L.
//
// SC_HYBRID: the blend also estimates its own error, and lists the pixels whose estimate ends past
// the tolerance for the right-eye ray caster (recast.h). Two things can make the blend differ from
// the right ray's own composite, both weighted by the transmittance in front:
// - a left ray stopped early (ERT) before this column: its samples are missing;
// - the neighbouring left rays see something else over the same depth intervals (ray i +- 1 at
//   column c +- 1, see ray.glsl's column rule): the right ray passes up to half a pixel beside the
//   rays it takes its segments from (lateralBound, blend).
#include "composite.h"
#include "mesh.h"
#include "raycast.h"
#ifndef SC_HYBRID
#define SC_HYBRID 0
#endif

layout(local_size_x = COMPOSITE_WG_X, local_size_y = COMPOSITE_WG_Y) in;

layout(std140, binding = COMPOSITE_BINDING_FRAME) uniform FrameBlock { FrameUniforms frame; };
layout(binding = COMPOSITE_BINDING_LAYERS, rgba16f) uniform readonly image2DArray layers;
layout(binding = COMPOSITE_BINDING_IMAGE, rgba16f) uniform writeonly image2D rightImage;
layout(binding = COMPOSITE_BINDING_SPANS, r32ui) uniform readonly uimage2D spans; // x: i - window.z, y: row
layout(std430, binding = COMPOSITE_BINDING_ROWS) readonly buffer RowBlock { uint rows[]; };
#if SC_HYBRID
layout(std430, binding = COMPOSITE_BINDING_RECAST) buffer RecastBlock {
    RecastHeader recast;
    RecastEntry recastEntries[];
};
#endif
layout(binding = COMPOSITE_BINDING_SURFACES, rgba32f) uniform readonly image2DArray surfaceImage;
layout(push_constant) uniform PushBlock { CompositePush pc; };

// Every uniform and push constant the composite reads, loaded once, before any branch: llvmpipe
// loads a uniform per lane, with a bounds check, at every read in a loop (docs/notes.md §24), and
// under any branch (notes-3 §42); at the top of main once for the whole vector.
struct Constants {
    vec2 reproject;         // frame.reproject.xy
    ivec4 window;           // frame.window
    int width, L;           // frame.size.x, frame.size.z
    float threshold;        // frame.march.z (ERT)
    bool useSpans;          // pc.useSpans != 0
    float tolerance;        // pc.tolerance
    ivec4 rect;             // pc.rect
    mat4 rightEyeToTexture; // frame.eyes[1] (pixelChord)
    vec4 tangents;
    int height;             // frame.size.y
    vec3 boxMin, boxMax;
    float nearPlane;        // frame.march.x
    vec3 background;        // frame.background.rgb
    bool surfaces;          // frame.surfaces.x != 0
};

Constants loadConstants() {
    return Constants(frame.reproject.xy, frame.window, frame.size.x, frame.size.z, frame.march.z,
                     pc.useSpans != 0, pc.tolerance, pc.rect, frame.eyes[1].eyeToTexture,
                     frame.eyes[1].tangents, frame.size.y, frame.boxMin.xyz, frame.boxMax.xyz, frame.march.x,
                     frame.background.rgb, frame.surfaces.x != 0);
}

// Depth at which left ray i's samples begin to fall into right column c: floor(i + 0.5 - shift(t))
// reaches c from t = reproject.x / (i + 0.5 - c - reproject.y) on (ray.glsl, columnEnd); 0 when
// every depth does.
float segmentNear(Constants k, int i, int c) {
    float d = float(i) + 0.5 - float(c) - k.reproject.y;
    return d > 0.0 ? k.reproject.x / d : 0.0;
}

// Depth at which they leave it again: where ray i - 1's begin (no limit when none do).
float segmentFar(Constants k, int i, int c) {
    float d = float(i) - 0.5 - float(c) - k.reproject.y;
    return d > 0.0 ? k.reproject.x / d : SC_NO_SURFACE;
}

// The depths at which pixel p's column and its two neighbours' can hold samples: where the right
// ray through p lies within 2 pixels (in eye x) of the sampled box. Every sample of a segment that
// the walk reads at p (its own, and the neighbours' at p.x +- 1) lies on its left ray inside the box,
// at a depth where that ray re-projects into the column, so within 1.5 pixels of p's ray; p's ray
// there lies inside the box widened, per texture axis, by what 2 pixels along eye x move (a margin
// for the rounding). Linear in depth, so each face gives a half-line.
vec2 pixelChord(Constants k, ivec2 p) {
    vec4 tg = k.tangents;
    mat4 eyeToTexture = k.rightEyeToTexture;
    vec3 o = eyeToTexture[3].xyz;
    vec3 d = (eyeToTexture * vec4(pixelDirection(tg, ivec2(k.width, k.height), p.x, p.y), 0.0)).xyz;
    vec3 m = abs(eyeToTexture[0].xyz) * (2.0 * (tg.y - tg.x) / float(k.width));
    vec3 bLo = d + m, gLo = k.boxMin - o; // t * bLo >= gLo
    vec3 bHi = m - d, gHi = o - k.boxMax; // t * bHi >= gHi
    float lo = k.nearPlane, hi = SC_NO_SURFACE;
    for (int a = 0; a < 3; ++a) {
        if (bLo[a] > 0.0) lo = max(lo, gLo[a] / bLo[a]);
        else if (bLo[a] < 0.0) hi = min(hi, gLo[a] / bLo[a]);
        else if (gLo[a] > 0.0) hi = -1.0;
        if (bHi[a] > 0.0) lo = max(lo, gHi[a] / bHi[a]);
        else if (bHi[a] < 0.0) hi = min(hi, gHi[a] / bHi[a]);
        else if (gHi[a] > 0.0) hi = -1.0;
    }
    return vec2(lo, hi);
}

// Spans: texels outside the span of a ray hold stale data from earlier frames and read as empty.
uint spanOf(Constants k, int i, int row) {
    return k.useSpans ? imageLoad(spans, ivec2(i - k.window.z, row)).r : (SC_SPAN_LAST_MASK << 16);
}
int spanLast(uint span) { return int((span >> 16) & SC_SPAN_LAST_MASK); }

// Ray i's segment at `column`; `layer` is ray i's (layerOf, carried along by the callers).
vec4 segmentOf(int layer, int column, int row, uint span) {
    if (column < int(span & 0xFFFFu) || column > spanLast(span)) return vec4(0.0);
    return imageLoad(layers, ivec3(column, row, layer));
}

#if SC_HYBRID
// Ray n's segment at `column`, the same depth interval one pixel aside; segment s (ray i's) where
// the neighbour lies outside the cast rays or the image, so that it adds no difference.
vec4 neighbourSegment(Constants k, int n, int layer, int column, int row, vec4 s) {
    if (n < k.window.z || n >= k.window.w || column < 0 || column >= k.width) return s;
    return segmentOf(layer, column, row, spanOf(k, n, row));
}

// How far the right ray's blend can be off the layers' blend, from the differences `up` and `down`
// to the blends of the neighbouring left rays over the same depth intervals (see blend). The right
// ray passes at most half a pixel beside the rays it takes its segments from, towards one neighbour
// over one part of each interval and towards the other over the rest. Where the field is monotone
// across the three (differences of opposite signs, or one of them 0) its samples lie within half
// the larger difference; where the middle one is an extremum (a feature as thin as a ray, both
// differences of one sign), within half their sum.
float lateralBound(vec4 up, vec4 down) {
    vec4 d = 0.5 * max(abs(up + down), max(abs(up), abs(down)));
    return max(max(d.r, d.g), max(d.b, d.a));
}
#endif

// The blend of pixel p's layers; `doubtful` when (hybrid) its error estimate ends past the
// tolerance, and then the blend in front of `depth`, where the segment begins from which on the
// estimate stayed past it. With a surface at `surfaceDepth` (mesh.h), the blend ends at it: a
// segment the surface cuts through holds only the samples in front of it (the left rays cut it
// there, raycast.comp), and the segments behind are left out.
//
// Hybrid (docs/method.md, "Hybrid mode"): beside its own blend (rays i at column p.x), the walk
// blends the segments of rays i + 1 at p.x + 1 and i - 1 at p.x - 1 over the same depth intervals
// (ray.glsl's column rule): the layers blends of the neighbouring pixels. Whole blends compared, a
// thin shell that neighbouring rays meet in different intervals counts once, as the right ray meets
// it once. Differences that cancel over depth still count at kSegmentWeight of their sum segment
// by segment: ripples (the Marschner-Lobb phantom) can cancel in the blends but not in what the
// right ray sees.
const float kSegmentWeight = 0.5;

vec4 blend(Constants k, ivec2 p, float surfaceDepth, inout bool doubtful, inout float depth) {
    // Columns outside the row's data range see only background: no layer holds anything for them.
    int rowBegin = max(k.width - int(rows[2 * p.y]), k.rect.x);
    int rowEnd = min(int(rows[2 * p.y + 1]), k.rect.z);
    if (p.x < rowBegin || p.x >= rowEnd || p.y < k.rect.y || p.y >= k.rect.w) return vec4(0.0);
    int first = min(p.x - k.window.x, k.window.w - 1); // front-most ray that was cast
    int last = max(p.x - k.window.y, k.window.z);
    vec2 chord = pixelChord(k, p);
    if (chord.x > chord.y) return vec4(0.0);
    if (k.reproject.x > 0.0) {
        float c = float(p.x) + k.reproject.y;
        // In float first: a near chord end can put the ray index past any int.
        if (chord.x > 0.0) first = int(min(ceil(c + 0.5 + k.reproject.x / chord.x), float(first)));
        if (chord.y < SC_NO_SURFACE) last = int(max(floor(c - 0.5 + k.reproject.x / chord.y), float(last)));
    }
    vec4 acc = vec4(0.0);
    int L = k.L;
    int layer = layerOf(first, L, k.window.z);
#if SC_HYBRID
    vec4 accUp = vec4(0.0), accDown = vec4(0.0); // the neighbours' blends
    float missing = 0.0;     // samples of left rays that stopped early, weighted as they enter
    bool settled = false;    // the checks stop (see drift)
    bool over = false;       // the estimate is past the tolerance
    float segments = 0.0;    // the lateral differences segment by segment, weighted as they enter
    vec4 accAtDoubt = vec4(0.0);
    float depthAtDoubt = 0.0;
#endif
    // Tested at the end: llvmpipe runs the whole body of the pass that leaves a loop, with no lane
    // active (notes-3 §39).
    int i = first;
    if (first >= last) do {
        float near = segmentNear(k, i, p.x), far = segmentFar(k, i, p.x);
        if (near >= surfaceDepth) break; // this segment and every one behind lie past the surface
        bool cutBySurface = surfaceDepth < far;
        uint span = spanOf(k, i, p.y);
        vec4 s = segmentOf(layer, p.x, p.y, span);
        vec4 accNext = acc + (1.0 - acc.a) * s;
#if SC_HYBRID
        if (!settled) {
            float open = 1.0 - acc.a;
            // Ray i stopped early: past its last column its samples are missing; in that column its
            // segment ends at the terminating sample, so what lies behind it there is missing too.
            bool terminated = (span & SC_SPAN_TERMINATED) != 0u;
            bool stopped = terminated && (p.x > spanLast(span) || int(span & 0xFFFFu) > spanLast(span));
            bool cut = terminated && p.x == spanLast(span);
            missing += stopped ? open : (cut ? open * (1.0 - s.a) : 0.0);
            vec4 up = neighbourSegment(k, i + 1, layerAbove(layer, L), p.x + 1, p.y, s);
            vec4 down = neighbourSegment(k, i - 1, layerBelow(layer, L), p.x - 1, p.y, s);
            segments += open * lateralBound(up - s, down - s);
            accUp += (1.0 - accUp.a) * up;
            accDown += (1.0 - accDown.a) * down;
            float lateral = max(lateralBound(accUp - accNext, accDown - accNext), kSegmentWeight * segments);
            // Capped at 1, so that a tolerance of 1 re-casts nothing (the layers mode).
            float estimate = min(lateral + missing, 1.0);
            if (estimate > k.tolerance && !over) {
                accAtDoubt = acc; // the re-cast continues from where this segment begins
                depthAtDoubt = near;
            }
            over = estimate > k.tolerance;
            // Behind, each blend moves by about its transmittance at most, and the whole-blend term
            // with them. A heuristic early-out, as before: the missing and segment terms could still
            // grow, and Phong's specular term exceeds a sample's opacity (docs/method.md).
            float drift = (1.0 - accNext.a) + max(1.0 - accUp.a, 1.0 - accDown.a);
            settled = estimate + drift <= k.tolerance;
        }
#endif
        acc = accNext;
        if (acc.a >= k.threshold || cutBySurface) break;
        --i;
        layer = layerBelow(layer, L);
    } while (i >= last);
#if SC_HYBRID
    if (over) {
        doubtful = true;
        depth = depthAtDoubt;
        return accAtDoubt;
    }
#endif
    return acc;
}

#if SC_HYBRID
// Appends the subgroup's doubtful pixels with one atomic, and grows the indirect dispatch to cover
// the list. Called in uniform control flow (every invocation of the dispatch reaches it).
void appendRecast(bool doubtful, ivec2 p, float depth) {
    uint want = doubtful ? 1u : 0u;
    uint total = subgroupAdd(want);
    if (total == 0u) return;
    uint offset = subgroupExclusiveAdd(want);
    uint base = 0u;
    if (subgroupElect()) {
        base = atomicAdd(recast.count, total);
        uint groups = (base + total + RECAST_WG - 1u) / RECAST_WG;
        atomicMax(recast.groupsX, min(groups, RECAST_MAX_GROUPS_X));
        atomicMax(recast.groupsY, (groups + RECAST_MAX_GROUPS_X - 1u) / RECAST_MAX_GROUPS_X);
    }
    base = subgroupMax(base); // the elected lane's; the others hold 0
    if (doubtful && base + offset < recast.capacity)
        recastEntries[base + offset] = RecastEntry(uint(p.x) | (uint(p.y) << 16), depth);
    else if (doubtful)
        atomicOr(recast.overflow, 1u);
}
#endif

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy) + ivec2(pc.originX, pc.originY);
    bool doubtful = false;
    float depth = 0.0;
    Constants k = loadConstants(); // before any branch (Constants)
    if (p.x < k.width && p.y < k.height) {
        vec4 surface = k.surfaces ? imageLoad(surfaceImage, ivec3(p, 1))
                                              : vec4(0.0, 0.0, 0.0, SC_NO_SURFACE);
        vec4 acc = blend(k, p, surface.a, doubtful, depth);
        // A doubtful pixel keeps the bare blend for the ray caster to continue (recast.h), which
        // also composites the surface.
        if (!doubtful && surface.a < SC_NO_SURFACE) acc += (1.0 - acc.a) * vec4(surface.rgb, 1.0);
        vec3 rgb = doubtful ? acc.rgb : acc.rgb + (1.0 - acc.a) * k.background;
        imageStore(rightImage, p, vec4(rgb, acc.a));
    }
#if SC_HYBRID
    appendRecast(doubtful, p, depth);
#endif
}
