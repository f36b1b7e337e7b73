// Ray set-up and classification shared by the ray-cast variants. Requires `frame` (FrameUniforms),
// `shading` (ShadingUniforms), `tfTex` and `cellsTex` to be declared by the including shader, and
// SC_VOLUME_BINDING defined (volume.glsl), and GL_KHR_shader_subgroup_ballot enabled.
#ifndef SC_RAY_GLSL
#define SC_RAY_GLSL
#include "volume.glsl"
#include "shading.glsl"

// Votes as ballots: llvmpipe 22.3 runs a vote or a reduction as a scalar loop over the lanes with a
// branch in each, a ballot as a loop without one (notes-3 §40). Both count the active lanes only.
bool anyLane(bool b) { return subgroupBallot(b) != uvec4(0u); }
bool noLane(bool b) { return subgroupBallot(b) == uvec4(0u); }

// Whether frames draw meshes; a shader may make it a constant (raycast.comp: its pipeline's flags).
#ifndef SC_SURFACES_ON
#define SC_SURFACES_ON (frame.surfaces.x != 0)
#endif

struct Ray {
    vec3 origin;         // texture space, at t = 0 (the eye)
    vec3 direction;      // texture space per unit eye depth
    int kBegin, kEnd;    // samples at depths t = k * dt for k in [kBegin, kEnd]; empty when the ray misses
    float dt;            // depth increment per step
    float alphaExponent; // opacity correction for this ray's step
    // Uniforms every sample reads, loaded once per ray: llvmpipe loads a uniform per lane, with a
    // bounds check, each time the code reads it (docs/notes.md §24).
    vec4 classifyMap;    // xy: frame.classifyMap (value -> TF coordinate), z: shading.probe.x,
                         // w: the volume's slices (frame.classifyMap.z, volume.glsl)
    vec3 light;          // shading.colors[0].rgb: the unoccluded light of random-direction shading
    vec2 clear;          // frame.tfClear.xy: TF coordinates that are exactly transparent (isClear)
};

// Eye-space direction of column i (may lie outside [0, width) for guard-band rays) and row j.
vec3 eyeDirection(int eye, int i, int j) {
    return pixelDirection(frame.eyes[eye].tangents, frame.size.xy, i, j);
}

// Samples lie on a grid of depths shared by the rays of an 8x8 tile (columns i & ~7 .. +7): the
// depth step is the world step over the tile's longest direction (a corner's: |d| is convex), so no
// ray of the tile steps further than the nominal step, and rays of a tile cross right-pixel
// boundaries at the same sample indices (raycast.comp keeps the SIMD lanes of a tile in step).
// setupRayTile: the same with the tile's first column given (fused.comp's sub-pixel chunks).
Ray setupRayTile(int eye, int i, int j, int i0) {
    vec3 d = eyeDirection(eye, i, j);
    mat4 eyeToTexture = frame.eyes[eye].eyeToTexture;
    Ray r;
    r.origin = (eyeToTexture * vec4(0.0, 0.0, 0.0, 1.0)).xyz;
    r.direction = (eyeToTexture * vec4(d, 0.0)).xyz;
    // Slab test against the sampled box ([0,1]^3 or the visible content); a zero component gives
    // +-inf, which the min/max handle.
    vec3 inv = 1.0 / r.direction;
    vec3 t0 = (frame.boxMin.xyz - r.origin) * inv;
    vec3 t1 = (frame.boxMax.xyz - r.origin) * inv;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    float tEnter = max(max(max(tmin.x, tmin.y), tmin.z), frame.march.x);
    float tExit = min(min(tmax.x, tmax.y), tmax.z);
    // Cuts: the samples a convex set of half-spaces keeps along a ray are one interval.
    for (int c = 0; c < frame.size.w; ++c) {
        vec4 plane = frame.clipPlanes[c];
        float at0 = dot(plane.xyz, r.origin) + plane.w, slope = dot(plane.xyz, r.direction);
        if (slope > 0.0)
            tEnter = max(tEnter, -at0 / slope);
        else if (slope < 0.0)
            tExit = min(tExit, -at0 / slope);
        else if (at0 < 0.0)
            tExit = -1.0; // parallel to the plane, on its cut side
    }
    int j0 = j & ~7;
    float longest = max(max(length(eyeDirection(eye, i0, j0)), length(eyeDirection(eye, i0 + 7, j0))),
                        max(length(eyeDirection(eye, i0, j0 + 7)),
                            length(eyeDirection(eye, i0 + 7, j0 + 7))));
    r.classifyMap = vec4(frame.classifyMap.xy, shading.probe.x, frame.classifyMap.z);
    r.light = shading.colors[0].rgb;
    r.clear = frame.tfClear.xy;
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

Ray setupRay(int eye, int i, int j) { return setupRayTile(eye, i, j, i & ~7); }

// A sample before shading: its position (texture space), TF colour and step-corrected opacity.
struct Sample {
    vec3 p;
    vec3 rgb;
    float a;
};

// fetchSample in two steps, for the casts that pass transparent samples without the TF lookup
// (raycast.comp, passClear): the sample's TF coordinate, the volume's value through the window...
float tfCoordinate(Ray r, float t) {
    return r.classifyMap.x * volumeValue(r.origin + t * r.direction, r.classifyMap.w) + r.classifyMap.y;
}

// ... whether the TF is exactly transparent there (false for NaN), ...
bool isClear(Ray r, float u) { return u >= r.clear.x && u <= r.clear.y; }

// ... and the sample classified at coordinate u.
Sample sampleAt(Ray r, float t, float u) {
    vec4 c = texture(tfTex, u);
    return Sample(r.origin + t * r.direction, c.rgb, opacityForStep(c.a, r.alphaExponent));
}

Sample fetchSample(Ray r, float t) { return sampleAt(r, t, tfCoordinate(r, t)); }

// The sample shaded, premultiplied. fetchSample and shadeSample are classify() in two steps, for the
// casts that fetch ahead of their shading (raycast.comp, notes-2 §33).
vec4 shadeSample(Ray r, Sample s) {
#if SC_SHADING == SHADING_NONE
    return vec4(s.rgb * s.a, s.a);
#else
    // Transparent samples are not shaded: they contribute nothing either way. One unoccluded light
    // is a single multiply, cheaper than the branch.
#if SC_SHADING == SHADING_RANDOM_UNOCCLUDED
    bool shaded = true;
#else
    bool shaded = s.a > 0.0;
#endif
    vec3 rgb = shaded ? shade(s.p, s.rgb, r.classifyMap, r.light) : s.rgb;
#ifdef SC_COUNT_PROBE_LOOPS
    gShadedStep = gShadedStep || shaded; // probeLoopPasses() counts the probe loops' passes
#endif
    return vec4(rgb * s.a, s.a);
#endif
}

// Classified sample at depth t: TF colour with opacity corrected for the step, shaded, premultiplied.
vec4 classify(Ray r, float t) { return shadeSample(r, fetchSample(r, t)); }

#ifdef SC_COUNT_PROBE_LOOPS
// The passes of the probe loops of the classify() call just made, as llvmpipe runs them for the
// whole subgroup: in full when any of its lanes shaded, once when none did. Called where the
// subgroup's lanes are in step (after the divergent sampling branch), so that lanes that did not
// sample count the passes they sat through too. The including shader declares gShadedStep.
int probeLoopPasses() {
    if (kProbeLoopPasses == 0) return 0;
    int passes = anyLane(gShadedStep) ? kProbeLoopPasses : kProbeIdlePasses;
    gShadedStep = false;
    return passes;
}
#endif

// A segment composited along left ray (i, j) holds the opacity of the left ray's path through its
// depth interval; right ray (c, j) crosses the same interval on a path |d_right| / |d_left| as long.
// Opacity correction for that ratio; the colour keeps its chromaticity (premultiplied, scaled with a).
// Branch-free: early returns around the pow cost llvmpipe time in the fused march.
vec4 pathCorrected(vec4 segment, int i, int c, int j) {
    float ratio = length(eyeDirection(1, c, j)) / length(eyeDirection(0, i, j));
    float a = 1.0 - exp2(ratio * log2(max(1.0 - segment.a, 1e-7)));
    return segment * (segment.a > 0.0 ? a / segment.a : 1.0);
}

// Empty-space skipping. Returns the first sample index at or after k that may lie in an occupied
// macro cell: while sample k's cell is empty, jump to the last sample before the cell's exit (at
// least one step). Cells carry a one-voxel apron and a one-entry TF margin (render/cells.cpp), so
// every skipped sample would have had opacity exactly 0: the image is unchanged.
#if SC_SKIP
// Samples between two skipEmpty() calls in raycast.comp's casts (the plain march, the layers rounds
// and the deferred casts' fetch loops; notes-2 §29, §31, §33).
#ifndef SC_SKIP_CHUNK
#define SC_SKIP_CHUNK 4
#endif
#if SC_SKIP_CHUNK < 1
#error "SC_SKIP_CHUNK must be at least 1: the casts advance by a chunk per pass"
#endif
int skipEmpty(Ray ray, int k) {
    ivec3 cellCount = textureSize(cellsTex, 0);
    vec3 cellsPerUnit = volumeSize(ray.classifyMap.w) / float(SC_CELL_SIZE);
#ifdef SC_COUNT_PROBE_LOOPS
    ++gLoops; // every call runs at least one pass of this loop, the one that leaves it
#endif
    for (int guard = 0; guard < 4096 && k <= ray.kEnd; ++guard) {
#ifdef SC_COUNT_PROBE_LOOPS
        ++gLoops;
#endif
        vec3 p = ray.origin + float(k) * ray.dt * ray.direction;
        ivec3 cell = clamp(ivec3(floor(p * cellsPerUnit)), ivec3(0), cellCount - 1);
        if (texelFetch(cellsTex, cell, 0).r != 0u) return k;
        // Leave the cell: the nearest far face along the ray (texture space).
        vec3 lo = vec3(cell) / cellsPerUnit, hi = vec3(cell + 1) / cellsPerUnit;
        vec3 inv = 1.0 / ray.direction;
        vec3 tFar = max((lo - ray.origin) * inv, (hi - ray.origin) * inv);
        float tExit = min(min(tFar.x, tFar.y), tFar.z);
        k = max(k + 1, int(floor(tExit / ray.dt)));
    }
    return k;
}
#else
// Compiled out: even a call that returns at once slowed llvmpipe's march by 15-35% (notes §10).
#define skipEmpty(ray, k) (k)
#endif

// First sample index of left ray i past right column c: floor(i + 0.5 - shift(t)) reaches c + 1 where
// shift(t) = i - 0.5 - c, i.e. at depth t = k e / (i - 0.5 - c - k c) (never when that is not
// positive), so samples k < ceil(t / dt) belong to c. Capped at `limit`.
int columnEnd(int i, int c, float dt, int limit) {
    float d = float(i) - 0.5 - float(c) - frame.reproject.y;
    if (d <= 0.0) return limit;
    return int(min(ceil(frame.reproject.x / d / dt), float(limit)));
}

// The eye's surface at pixel (i, j) (mesh.h): rgb its colour, a its depth, SC_NO_SURFACE for none.
// Requires `surfaceImage` (image2DArray rgba32f) and mesh.h.
vec4 surfaceAt(int eye, int i, int j) {
    // Fused workgroups hold rows past the image's last (fused.comp): they see no surface.
    if (!SC_SURFACES_ON || i < 0 || i >= frame.size.x || j >= frame.size.y)
        return vec4(0.0, 0.0, 0.0, SC_NO_SURFACE);
    return imageLoad(surfaceImage, ivec3(i, j, eye));
}

// The last sample index in front of depth z (samples lie at k * dt): every index when z is none.
int lastBefore(float z, float dt, int kEnd) {
    return z >= SC_NO_SURFACE ? kEnd : int(min(float(kEnd), ceil(z / dt) - 1.0));
}

// How far left ray i of row j must march for the right eye once past its own surface at depth
// zLeft (docs/method.md, "Surfaces"). The samples beyond zLeft fall into right columns from
// c(zLeft) on (columns grow with depth; one column of slack) up to c1, and each column whose surface
// lies past where the ray enters it needs them up to that surface or to where the ray leaves it.
float rightSurfaceNeed(int i, int j, float zLeft, int c0, int c1) {
    if (!SC_SURFACES_ON || zLeft >= SC_NO_SURFACE) return SC_NO_SURFACE;
    int cLeft = int(floor(float(i) + 0.5 - (frame.reproject.x / zLeft + frame.reproject.y))) - 1;
    float need = 0.0;
    for (int c = max(max(c0, cLeft), 0); c <= min(c1, frame.size.x - 1); ++c) {
        // Ray i is in column c from k e / (d + 1) to k e / d (columnEnd's rule).
        float d = float(i) - 0.5 - float(c) - frame.reproject.y;
        float enters = d + 1.0 > 0.0 ? frame.reproject.x / (d + 1.0) : 0.0;
        float leaves = d > 0.0 ? frame.reproject.x / d : SC_NO_SURFACE;
        float surface = surfaceAt(1, c, j).a;
        // The segment ends at the column's surface (the casts cut it there) or where the ray leaves.
        if (enters < surface) need = max(need, min(surface, leaves));
    }
    return need;
}

// Front-to-back "over": dst in front of src.
void blendUnder(inout vec4 dst, vec4 src) {
    dst += (1.0 - dst.a) * src;
}

#endif
