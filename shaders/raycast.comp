#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
// Front-to-back emission-absorption ray caster (paper §4). With SC_REPROJECT the left rays also
// composite consecutive samples that fall into one right-eye pixel into a segment and store each
// segment in layer (i mod L) at that right pixel (paper §3.1-3.2). With SC_RECAST it casts the
// right-eye pixels of the hybrid mode's re-cast list, one per invocation, with the two-pass code.
#include "mesh.h"
#include "raycast.h"
#ifndef SC_RECAST
#define SC_RECAST 0
#endif
// The casts defer the shading of the costly models to a pass the subgroup shares (main, below;
// notes-2 §33). Unshaded there is nothing to defer.
#if SC_DEFERS_SHADING(SC_SHADING)
#define SC_DEFER_SHADING 1
#else
#define SC_DEFER_SHADING 0
#endif
// The re-cast's scattered lanes wait in each pass's fetch loop for the lane with the longest way to
// its next visible sample (4.6x the fetches its lanes need on the head CT, notes-2 §35). Under Phong
// a shading costs about as much as 8 fetches, so a pass stops fetching after 8 (TF lookups: the
// clear samples passed between them are not counted, notes-3 §39) and the lanes still seeking go on
// in the next pass, while the others shade. With the probe models a pass's shading
// costs far more than the wait, and with skipping the leaps shorten it: no cap (measured, §35).
#if SC_RECAST && SC_SHADING == SHADING_PHONG && !SC_SKIP
#define SC_RECAST_FETCH_CAP 8
#endif

layout(local_size_x = RAYCAST_WG_X, local_size_y = RAYCAST_WG_Y) in;

layout(std140, binding = RAYCAST_BINDING_FRAME) uniform FrameBlock { FrameUniforms frame; };
layout(binding = RAYCAST_BINDING_TF) uniform sampler1D tfTex;
layout(std140, binding = RAYCAST_BINDING_SHADING) uniform ShadingBlock { ShadingUniforms shading; };
layout(binding = RAYCAST_BINDING_CELLS) uniform usampler3D cellsTex;
#if SC_RECAST
layout(binding = RAYCAST_BINDING_IMAGE, rgba16f) uniform image2D eyeImage; // holds the composite's blend
#else
layout(binding = RAYCAST_BINDING_IMAGE, rgba16f) uniform writeonly image2D eyeImage;
#endif
layout(std430, binding = RAYCAST_BINDING_STATUS) buffer StatusBlock { uint status; };
#if SC_REPROJECT
layout(binding = RAYCAST_BINDING_LAYERS, rgba16f) uniform writeonly image2DArray layers;
layout(std430, binding = RAYCAST_BINDING_OVERLAP) buffer OverlapBlock {
    uint overlapCount;
    uint owner[]; // per layer texel: 1 + index of the ray that wrote it
};
layout(binding = RAYCAST_BINDING_SPANS, r32ui) uniform writeonly uimage2D spans; // x: i - window.z, y: row
layout(std430, binding = RAYCAST_BINDING_ROWS) buffer RowBlock { uint rows[]; };
#endif
#if SC_RECAST
layout(std430, binding = RAYCAST_BINDING_RECAST) readonly buffer RecastBlock {
    RecastHeader recast;
    RecastEntry recastEntries[];
};
#endif
layout(binding = RAYCAST_BINDING_SURFACES, rgba32f) uniform readonly image2DArray surfaceImage;
layout(push_constant) uniform PushBlock { RaycastPush pc; };
layout(constant_id = RAYCAST_SPEC_FLAGS) const int kFlags = 0;
const bool kSurfaces = (kFlags & RAYCAST_FLAG_SURFACES) != 0;
#if SC_DEFER_SHADING // only here: Mesa 22.3 failed to create pipelines with `0 != 0 && kFlags...`
const bool kDeferShading = (kFlags & RAYCAST_FLAG_SHADE_IN_STEP) == 0;
#endif
const bool kPassClear = (kFlags & RAYCAST_FLAG_NO_CLEAR_PASS) == 0;
#define SC_SURFACES_ON kSurfaces

// Loop iterations of this invocation as llvmpipe counts them (per SIMD vector, i.e. per subgroup:
// a loop runs while any active lane needs it): march iterations plus the shading probes' (ray.glsl).
int gLoops = 0;
int gAlonePasses = 0; // passClearAlone's passes, this lane's (the layers cast adds the subgroup's sum)
bool gShadedStep = false; // classify() shaded a sample since the last countProbes()
#define SC_COUNT_PROBE_LOOPS
#define SC_PROBE_LOOPS_TEST_AT_END
#define SC_VOLUME_BINDING RAYCAST_BINDING_VOLUME
#define SC_VOLUME_CUBES_BINDING RAYCAST_BINDING_VOLUME_CUBES
#include "ray.glsl"

// The probe loops of the step just taken (ray.glsl).
void countProbes() { gLoops += probeLoopPasses(); }

#if SC_SKIP
// skipEmpty() (ray.glsl), called where the subgroup is converged. Its loop runs the busiest lane's
// passes for every lane, the one that leaves it included, so each lane counts the subgroup's
// maximum. A lane that needs no skipping starts it past its ray's end: it takes no leap.
int skipConverged(Ray ray, int k, bool needs) {
    int mark = gLoops;
    int next = skipEmpty(ray, needs ? k : ray.kEnd + 1);
    gLoops = mark + subgroupMax(gLoops - mark);
    return needs ? next : k;
}

// Passes that a chunk of SC_SKIP_CHUNK samples costs beyond its samples where the compiler keeps it
// a loop (Mesa does not unroll a loop with a loop inside, and classify()'s probe loops are loops):
// the pass that leaves it, with the idle passes of its probe loops, and the pass of the loop around
// it. Unrolled (unshaded), they are counted though they do not run: an upper bound still.
const int kChunkPasses = 2 + kProbeIdlePasses;

// A chunk of the deferred casts' fetch loops, unrolled by hand: a loop left in it would run passes
// that the count does not see, and the loop count must stay an upper bound.
#if SC_SKIP_CHUNK != 4
#error "the deferred casts unroll their chunks of SC_SKIP_CHUNK samples by hand: 4"
#endif
#define SC_SKIP_CHUNK_OF(step) step step step step

// skipEmpty() in a fetch loop of the deferred casts (main), where the lanes are not converged: the
// loop's pass runs the skip loop's passes of the busiest lane still in it, at least the two that
// run when no lane needs any, and `passes` (a count the lane still fetching longest holds whole)
// takes them. A lane that needs no skipping starts it past its ray's end: it takes no leap.
int skipSeeking(Ray ray, int k, bool needs, inout int passes) {
    int mark = gLoops;
    int next = skipEmpty(ray, needs ? k : ray.kEnd + 1);
    passes += max(2, subgroupMax(gLoops - mark));
    gLoops = mark;
    return needs ? next : k;
}
#endif

// The TF coordinate of sample k, after passing on over samples whose coordinates are clear
// (isClear), which are exactly transparent: they would have left every blend as it is. llvmpipe runs
// an `if` for the whole SIMD vector whatever its lanes need, and only a loop leaves code out, so the
// TF lookup is left out where every lane of the call is at a clear sample before `last`: they pass
// on together (notes-3 §39). Apart, lanes in air kept those in the volume waiting: the plain cast
// took 17 % longer than with no passing at all. One ballot per pass (noLane, the cheapest vote on
// llvmpipe, notes-3 §40); subgroupAll() gave wrong images at 16 lanes in the deferred fetch loop on
// llvmpipe 22.3. `passes` counts the loop's passes.
float passClear(Ray ray, inout int k, int last, inout int passes) {
    if (!kPassClear) return tfCoordinate(ray, float(k) * ray.dt);
    float u;
    bool pass;
    do {
        ++passes;
        u = tfCoordinate(ray, float(k) * ray.dt);
        // The lane's own test too: a wrong vote can then cost speed, never a visible sample. The vote
        // is taken first: in `mine && subgroupMin(..)` llvmpipe 22.3 took the minimum under the
        // short-circuit's branch and passed visible samples (notes-3 §39).
        bool mine = k < last && isClear(ray, u);
        bool all = noLane(!mine);
        pass = mine && all;
        if (pass) ++k;
    } while (pass);
    return u;
}

// passClear for each lane on its own, without a subgroup operation. Its loop runs the busiest lane's
// passes for the whole vector, pass of the fetch loop by pass, which no lane's own count bounds:
// `passes` sums the lane's, and the cast adds the subgroup's sum of them (subgroupAdd, at its end).
float passClearAlone(Ray ray, inout int k, int last, inout int passes) {
    if (!kPassClear) return tfCoordinate(ray, float(k) * ray.dt);
    float u;
    bool pass;
    do {
        ++passes;
        u = tfCoordinate(ray, float(k) * ray.dt);
        pass = k < last && isClear(ray, u);
        if (pass) ++k;
    } while (pass);
    return u;
}

void reportLoops() {
    if ((kFlags & RAYCAST_FLAG_LOOP_LIMIT) != 0 && subgroupMax(gLoops) > SC_LOOP_BUDGET)
        atomicOr(status, SC_STATUS_LOOP_LIMIT);
}

#if SC_REPROJECT
int gI, gRow;              // this invocation's left column and row
int gLayer;                // and its layer (i mod L)
int gLast = -1;               // last right column written (any texel)
int gFirst = -1, gDataLast = -1; // first and last right columns with a non-empty segment

void storeTexel(int column, vec4 value) {
    if (column < 0 || column >= frame.size.x) return;
    int layer = gLayer;
    imageStore(layers, ivec3(column, gRow, layer), value);
    if ((kFlags & RAYCAST_FLAG_COUNT_OVERLAP) != 0) {
        uint texel = (uint(layer) * uint(frame.size.y) + uint(gRow)) * uint(frame.size.x) + uint(column);
        uint id = uint(gI - frame.window.z + 1);
        uint previous = atomicExchange(owner[texel], id);
        if (previous != 0u && previous != id) atomicAdd(overlapCount, 1u);
    }
}

// Zeros for the columns in [from, to) that no segment reached.
void fillZeros(int from, int to) {
    for (int column = from; column < to; ++column) storeTexel(column, vec4(0.0));
}

// Passes of storeSegment()'s fill loop for the subgroup, counted where the store sits in uniform
// flow: llvmpipe runs the loop's first pass even when no lane stores, and the busiest lane's passes
// for all. Without FULL_WRITE or SPANS the pipeline has no fill loop.
int fillPasses(bool storing, int column, int windowBegin) {
    if ((kFlags & (RAYCAST_FLAG_FULL_WRITE | RAYCAST_FLAG_SPANS)) == 0) return 0;
    int from = gLast >= 0 ? gLast + 1 : ((kFlags & RAYCAST_FLAG_FULL_WRITE) != 0 ? windowBegin : column);
    return 1 + subgroupMax(storing ? max(column - from, 0) : 0);
}

void storeSegment(int column, vec4 segment, int windowBegin) {
    bool empty = segment.a <= 0.0;
    if (!empty && (kFlags & RAYCAST_FLAG_PATH_CORRECTION) != 0)
        segment = pathCorrected(segment, gI, column, gRow);
    if ((kFlags & RAYCAST_FLAG_FULL_WRITE) != 0) {
        fillZeros(gLast >= 0 ? gLast + 1 : windowBegin, column);
    } else {
        if (empty) return;
        if ((kFlags & RAYCAST_FLAG_SPANS) != 0 && gLast >= 0) fillZeros(gLast + 1, column);
    }
    storeTexel(column, segment);
    gLast = column;
    if (!empty) {
        if (gFirst < 0) gFirst = column;
        gDataLast = column;
    }
}

// The segment of right column `column` that sample k begins: its column (each segment takes the
// next column at least; a ray ends at windowLast), the index that ends it and the blend before it.
void beginSegment(int k, Ray ray, inout int column, out int kStop, out vec4 before, out vec4 accCut,
                  out vec4 seg, out float columnSurface, vec4 acc) {
    float t = float(k) * ray.dt;
    int c = int(floor(float(gI) + 0.5 - (frame.reproject.x / t + frame.reproject.y)));
    int windowLast = gI + frame.window.y;
    column = min(max(c, column + 1), windowLast); // a ray ends at windowLast: column + 1 fits
    kStop = column == windowLast ? ray.kEnd + 1 : columnEnd(gI, column, ray.dt, ray.kEnd + 1);
    before = acc;
    accCut = acc;
    seg = vec4(0.0);
    // The column's own surface cuts the segment: it keeps the samples in front (mesh.h).
    columnSurface = surfaceAt(1, column, gRow).a;
}

#endif

#if SC_REPROJECT
// A lane of the rounds (main) takes its sample s at index kk.
#define SC_ROUND_TAKE(s)                                                                               \
    blendUnder(acc, s);                                                                                \
    /* Without surfaces the left eye and every segment take all samples: leftAcc and accCut would */  \
    /* equal acc, and the code is left out. */                                                         \
    bool inFront = !kSurfaces || float(kk) * ray.dt < columnSurface;                                   \
    if (kSurfaces && kk <= kLeft) leftAcc = acc; /* the left eye sees up to its surface */             \
    if (kSurfaces && inFront) accCut = acc;                                                            \
    if (directSegments && inFront) blendUnder(seg, s);                                                 \
    terminated = acc.a >= threshold; /* ERT ends the right segments too */                             \
    k = kk + 1;
#endif

void main() {
    int i = int(gl_GlobalInvocationID.x) + pc.firstColumn; // SC_RECAST: the listed pixel's
    int j = int(gl_GlobalInvocationID.y) + pc.firstRow;
#if SC_REPROJECT
    if (i < frame.window.z || i >= frame.window.w || j >= frame.size.y) return;
    gI = i;
    gRow = j;
    gLayer = layerOf(i, frame.size.z, frame.window.z);
    int windowBegin = i + frame.window.x;
    int windowLast = i + frame.window.y;
#elif SC_RECAST
    // The list's pixels in the order the composite appended them; the image does not depend on it.
    uint index = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * RECAST_WG +
                 gl_LocalInvocationIndex;
    if (index >= min(recast.count, recast.capacity)) return;
    RecastEntry entry = recastEntries[index];
    i = int(entry.pixel & 0xFFFFu);
    j = int(entry.pixel >> 16);
#else
    if (i >= frame.size.x || j >= frame.size.y) return;
#endif

    Ray ray = setupRay(pc.eye, i, j);
    float threshold = frame.march.z; // ERT: a uniform read in the loops is loaded again each pass
    vec4 acc = vec4(0.0);
    int kFirst = ray.kBegin;
    vec4 surface = surfaceAt(pc.eye, i, j); // the eye's own surface: the ray's samples end there
#if SC_REPROJECT
    // A left ray hidden behind its own surface still owes the right eye the samples it sees: it
    // marches on as far as the right columns it feeds past its surface need, and stores its left
    // colour as it was at its own surface (docs/method.md, "Surfaces").
    int kLeft = lastBefore(surface.a, ray.dt, ray.kEnd);
    float rightNeed = rightSurfaceNeed(i, j, surface.a, windowBegin, windowLast);
    ray.kEnd = max(kLeft, lastBefore(rightNeed, ray.dt, ray.kEnd));
    vec4 leftAcc = vec4(0.0);
#else
    ray.kEnd = lastBefore(surface.a, ray.dt, ray.kEnd);
#endif
#if SC_RECAST
    // Continue the composite's blend from the depth where its doubt began: the samples in front are
    // the ones it could vouch for.
    acc = imageLoad(eyeImage, ivec2(i, j));
    kFirst = max(kFirst, int(min(ceil(entry.depth / ray.dt), float(ray.kEnd + 1))));
    // The composite stopped short of the ERT threshold in float32, but the image holds float16, which
    // can round up to it. The ray has then terminated and takes no sample, however it marches.
    if (acc.a >= threshold) ray.kEnd = kFirst - 1;
#endif
#if SC_REPROJECT
    // Segments, one per right column, marched in rounds that keep the subgroup's lanes in step: each
    // round runs the sample indices [kFrom, kTo) with kFrom the earliest pending sample and kTo the
    // earliest segment end among the lanes, so loop bounds are uniform, and the lanes whose segment
    // ended store together after the round. With the tile's shared depth grid, neighbouring rays end
    // their segments at the same index and a ray costs no more rounds than it has segments. Each
    // lane still takes exactly its own samples in order, whatever the subgroup holds.
    bool live = ray.kBegin <= ray.kEnd;
    bool startSegment = true, terminated = false;
    int k = ray.kBegin, kStop = 0, column = windowBegin - 1;
    vec4 before = vec4(0.0), seg = vec4(0.0), accCut = vec4(0.0);
    float columnSurface = SC_NO_SURFACE;
    // A segment is acc's growth over it: (acc - before) / (1 - before.a), one blend per sample. Past
    // an ERT threshold of 0.99 before.a can near 1 and that quotient loses its digits, so the segment
    // is then blended on its own as well (the pipeline's flag: the whole dispatch takes one path).
    const bool directSegments = (kFlags & RAYCAST_FLAG_DIRECT_SEGMENTS) != 0;
#if SC_SKIP
    // The first sample that may be occupied. After it, the end of each chunk skips (below), so a
    // round begins at an occupied sample or past the ray's end.
    k = skipConverged(ray, k, live);
    if (live && k > ray.kEnd) live = false; // only empty cells, nothing to store
#endif
#if SC_DEFER_SHADING
    if (kDeferShading) {
        // With a costly shading model the lanes do not march in rounds but each on its own, with the
        // shading deferred as in the plain march below: in each pass a lane fetches on, unshaded, to its
        // next visible sample, passing over the segments that hold none, and the subgroup then shades
        // once, every lane at its own sample. A lane stores a segment in the pass its last visible sample
        // ends it. In rounds a lane could only shade with the others at the same index, and a round is
        // one right pixel deep (notes-2 §33). Each lane takes the same samples in the same order as in
        // the rounds; a segment without a visible sample is exactly empty, which storeSegment() would
        // not have stored (spans, clear) or whose zeros the next store or the end fills (full write).
        bool dirty = false; // the segment holds a visible sample
        int kSegment = k;   // the index the segment was begun at
        if (live) beginSegment(k, ray, column, kStop, before, accCut, seg, columnSurface, acc);
        ++gLoops; // a pass more than the loop runs (it tests its end)
        // Tested at the end, like the fetch loop inside: a pass with no live lane changes nothing.
        do {
            Sample visible = Sample(vec3(0.0), vec3(0.0), 0.0);
            bool found = false;
            int passes = 0; // the fetch loop runs the busiest lane's passes for all
            bool seeking = live;
            // A lane whose segment holds a sample stops at the segment's end, to store it below; one
            // whose segment is empty fetches on past segment ends, which it begins after the loop.
            int seekEnd = dirty ? kStop : ray.kEnd + 1;
#if SC_SKIP
#define SC_SEEK_LAYERS_FETCH visible = fetchSample(ray, float(k) * ray.dt);
#else
// Each lane passes clear samples on its own here (passClearAlone): passClear's subgroup minimum came
// out wrong at 16 lanes in this loop on llvmpipe 22.3 (notes-3 §39), and its ballot was right but
// slower: the lanes seek apart here (the layers cast 4 % slower, notes-3 §40).
#define SC_SEEK_LAYERS_FETCH                                                                           \
    float u = passClearAlone(ray, k, seekEnd - 1, gAlonePasses);                                       \
    visible = sampleAt(ray, float(k) * ray.dt, u);
#endif
#define SC_SEEK_LAYERS_STEP                                                                            \
    if (seeking) {                                                                                     \
        if (k >= seekEnd) {                                                                            \
            seeking = false;                                                                           \
        } else {                                                                                       \
            SC_SEEK_LAYERS_FETCH                                                                       \
            found = visible.a > 0.0;                                                                   \
            seeking = !found;                                                                          \
            if (!found) ++k;                                                                           \
        }                                                                                              \
    }
            // Tested at the end: a loop's leaving pass runs its whole body, with no lane active
            // (llvmpipe), and one lane at least seeks here.
            do {
                ++passes;
#if SC_SKIP
                // A chunk of samples, then a leap over empty cells, as in the rounds (notes-2 §31).
                // A leap may pass segment ends: the segments in between are empty, and a segment
                // with a sample ends as it would have, at transparent samples.
                SC_SKIP_CHUNK_OF(SC_SEEK_LAYERS_STEP)
                k = skipSeeking(ray, k, seeking && k < seekEnd, passes);
#else
                SC_SEEK_LAYERS_STEP
#endif
            } while (seeking);
            gLoops += 1 + subgroupMax(passes);
            // The empty segments fetched past, begun one after another as the casts in step begin
            // them: each at the later of its predecessor's end and its predecessor's first index.
            // Out of the fetch loop, the subgroup computes a segment's column and end index once per
            // pass instead of in every fetch (notes-2 §34).
            if (live && !dirty && !found) live = false; // the ray ended in empty segments
            bool passing = live && !dirty;
            int begins = 1; // the loop's leaving pass
            while (passing && kStop <= k) {
                ++begins;
                kSegment = max(kStop, kSegment);
                beginSegment(kSegment, ray, column, kStop, before, accCut, seg, columnSurface, acc);
            }
            gLoops += subgroupMax(begins);
            if (found) {
                vec4 s = shadeSample(ray, visible);
                blendUnder(acc, s);
                bool inFront = !kSurfaces || float(k) * ray.dt < columnSurface;
                if (kSurfaces && k <= kLeft) leftAcc = acc;
                if (kSurfaces && inFront) accCut = acc;
                if (directSegments && inFront) blendUnder(seg, s);
                terminated = acc.a >= threshold;
                dirty = true;
                ++k;
            }
            countProbes();
            bool ends = live && dirty && (terminated || k >= kStop);
            gLoops += fillPasses(ends, column, windowBegin);
            if (ends) {
                vec4 cut = kSurfaces ? accCut : acc;
                storeSegment(column, directSegments ? seg : (cut - before) / (1.0 - before.a), windowBegin);
                dirty = false;
                live = !terminated && k <= ray.kEnd;
                kSegment = k;
                if (live) beginSegment(k, ray, column, kStop, before, accCut, seg, columnSurface, acc);
            }
        } while (anyLane(live));
    } else
#endif
    // Tested at the end, like the rounds inside: a pass with no live lane changes nothing.
    do {
        if (live && startSegment) {
            beginSegment(k, ray, column, kStop, before, accCut, seg, columnSurface, acc);
            startSegment = false;
        }
        int kFrom = subgroupMin(live ? k : 0x7fffffff);
        int kTo = subgroupMin(live ? kStop : 0x7fffffff);
#if SC_SKIP
        // The round, its samples and the pass that leaves them (an upper bound, with kChunkPasses and
        // skipConverged's count).
        gLoops += 2 + max(kTo - kFrom, 0);
        for (int kk = kFrom; kk < kTo;) {
            // skipEmpty() once per SC_SKIP_CHUNK indices, not after every sample, as in the plain
            // cast below (notes-2 §31). The indices are uniform, so the chunk ends with the round.
            [[unroll]] for (int q = 0; q < SC_SKIP_CHUNK; ++q, ++kk) {
                if (kk >= kTo) break;
                if (live && !terminated && kk >= k) {
                    vec4 s = classify(ray, float(kk) * ray.dt);
                    SC_ROUND_TAKE(s)
                }
                countProbes();
            }
            gLoops += kChunkPasses;
            k = skipConverged(ray, k, live && !terminated);
            // The round leaps together to the next index any lane still needs.
            kk = max(kk, subgroupMin(live && !terminated && k < kTo ? k : kTo));
        }
#else
        // The round tests its end after each pass: llvmpipe runs the whole body of the pass that
        // leaves a loop, with no lane active, so a `for` cost a sample more per round. A round has a
        // sample: every live lane's k lies before its kStop. The count: the pass of the loop around.
        ++gLoops;
        int kk = kFrom;
        if (kFrom < kTo) do {
            ++gLoops;
            // The indices at which every lane that needs its sample has a clear one pass together,
            // the round's last excepted (as passClear). With no lane needing one, an index passes.
            float u;
            if (kPassClear) {
                bool pass;
                do {
                    ++gLoops;
                    u = tfCoordinate(ray, float(kk) * ray.dt);
                    bool needs = live && !terminated && kk >= k;
                    bool all = noLane(needs && !isClear(ray, u)); // first, as passClear
                    pass = kk + 1 < kTo && all;
                    if (pass) ++kk;
                } while (pass);
            } else {
                u = tfCoordinate(ray, float(kk) * ray.dt);
            }
            if (live && !terminated && kk >= k) {
                vec4 s = shadeSample(ray, sampleAt(ray, float(kk) * ray.dt, u));
                SC_ROUND_TAKE(s)
            }
            countProbes();
            ++kk;
        } while (kk < kTo);
#endif
        bool ends = live && (terminated || k >= kStop || k > ray.kEnd);
        gLoops += fillPasses(ends, column, windowBegin);
        if (ends) {
            // With acc = before over segment: segment = (acc - before) / (1 - before.a), and
            // 1 - before.a >= 1 - ERT threshold >= 0.01 unless the segment was blended directly.
            vec4 cut = kSurfaces ? accCut : acc;
            storeSegment(column, directSegments ? seg : (cut - before) / (1.0 - before.a), windowBegin);
            startSegment = true;
            live = !terminated && k <= ray.kEnd;
        }
    } while (anyLane(live));
#else
#if SC_DEFER_SHADING
    if (kDeferShading) {
        // A plain march shades a sample in the pass that fetches it, and llvmpipe (like a GPU's
        // SIMD unit) runs a pass's shading for every lane when any lane has a visible sample: a
        // subgroup paid for the union of its lanes' visible samples. Here each lane fetches on,
        // unshaded, to its next visible sample, and then the subgroup shades once, every lane at
        // its own: it pays for the most that one lane has (notes-2 §33). The same samples are
        // blended in the same order; the transparent ones passed over would have added exactly 0.
#if SC_SKIP
        int k = skipConverged(ray, kFirst, true);
#else
        int k = kFirst;
#endif
        bool marching = k <= ray.kEnd;
        ++gLoops; // a pass more than the loop runs (it tests its end)
        // Tested at the end, like the loops inside: a pass with no lane marching changes nothing.
        do {
            Sample visible = Sample(vec3(0.0), vec3(0.0), 0.0);
            int passes = 0; // the fetch loop runs the busiest lane's passes for all
            int lookups = 0; // the fetch loop's passes, each a TF lookup (SC_RECAST_FETCH_CAP)
            bool seeking = marching, found = false;
#if SC_SKIP
#define SC_SEEK_PLAIN_FETCH visible = fetchSample(ray, float(k) * ray.dt);
#else
#define SC_SEEK_PLAIN_FETCH                                                                            \
    float u = passClear(ray, k, ray.kEnd, passes);                                                     \
    visible = sampleAt(ray, float(k) * ray.dt, u);
#endif
#define SC_SEEK_PLAIN_STEP                                                                             \
    if (seeking) {                                                                                     \
        SC_SEEK_PLAIN_FETCH                                                                            \
        if (visible.a > 0.0) {                                                                         \
            seeking = false;                                                                           \
            found = true;                                                                              \
        } else {                                                                                       \
            ++k;                                                                                       \
            seeking = k <= ray.kEnd;                                                                   \
        }                                                                                              \
    }
            // Tested at the end: a loop's leaving pass runs its whole body, with no lane active
            // (llvmpipe), and one lane at least seeks here.
            do {
                ++passes;
#if SC_SKIP
                // A chunk of samples, then a leap over empty cells (notes-2 §29).
                SC_SKIP_CHUNK_OF(SC_SEEK_PLAIN_STEP)
                k = skipSeeking(ray, k, seeking, passes);
                seeking = seeking && k <= ray.kEnd;
#else
                SC_SEEK_PLAIN_STEP
#endif
#ifdef SC_RECAST_FETCH_CAP
                if (++lookups >= SC_RECAST_FETCH_CAP) seeking = false; // on in the next pass
#endif
            } while (seeking);
            marching = marching && k <= ray.kEnd;
            gLoops += 1 + subgroupMax(passes);
            if (marching && found) {
                blendUnder(acc, shadeSample(ray, visible));
                ++k;
                marching = acc.a < threshold && k <= ray.kEnd; // early ray termination
            }
            countProbes();
        } while (anyLane(marching));
    } else
#endif
    {
#if SC_SKIP
        // Skipping checks a cell every SC_SKIP_CHUNK samples, not every sample. llvmpipe runs the first
        // pass of a loop even when no lane needs it, so each skipEmpty() call costs a cell fetch; once per
        // sample that ate what the leaps saved (notes-2 §29). The chunk's samples between checks may lie
        // in an empty cell: their opacity is exactly 0, so they leave acc as it is.
        // The loop is uniform, so that skipConverged() and the count see the whole subgroup.
        bool marching = true;
        int k = skipConverged(ray, kFirst, true);
        ++gLoops; // the pass that leaves the loop
        while (anyLane(marching && k <= ray.kEnd)) {
            gLoops += kChunkPasses;
            [[unroll]] for (int q = 0; q < SC_SKIP_CHUNK; ++q) {
                ++gLoops;
                if (marching && k <= ray.kEnd) {
                    blendUnder(acc, classify(ray, float(k) * ray.dt));
                    ++k;
                    marching = acc.a < threshold; // early ray termination
                }
                countProbes();
            }
            k = skipConverged(ray, k, marching);
        }
#else
        gLoops += 2 + kProbeIdlePasses; // the pass that leaves the loop: passClear's first, the probes'
        for (int k = kFirst; k <= ray.kEnd; ++k) {
            ++gLoops;
            float u = passClear(ray, k, ray.kEnd, gLoops);
            blendUnder(acc, shadeSample(ray, sampleAt(ray, float(k) * ray.dt, u)));
            countProbes();
            if (acc.a >= threshold) break; // early ray termination
        }
#endif
    }
#endif
#if SC_REPROJECT
    if ((kFlags & RAYCAST_FLAG_FULL_WRITE) != 0) {
        gLoops += fillPasses(true, windowLast + 1, windowBegin);
        fillZeros(gLast >= 0 ? gLast + 1 : windowBegin, windowLast + 1);
    }
    // Clamped to the image: the composite only asks about columns inside it.
    int dataFirst = max(gFirst, 0), dataLast = min(gDataLast, frame.size.x - 1);
    bool hasData = gFirst >= 0 && dataFirst <= dataLast;
    if ((kFlags & RAYCAST_FLAG_SPANS) != 0) {
        // The span covers every texel written in [first, last]; zeros in it are real writes.
        uint record = hasData ? uint(dataFirst) | (uint(dataLast) << 16) : SC_EMPTY_SPAN;
        // Stopped early: the terminating segment is the last one stored (it is never empty), so the
        // columns past gDataLast up to the window's end lack this ray's samples; none when they all
        // lie past the image.
        int missingFirst = max(gDataLast + 1, 0), missingLast = min(windowLast, frame.size.x - 1);
        bool marks = (kFlags & RAYCAST_FLAG_MARK_TERMINATION) != 0 && terminated &&
                     missingFirst <= missingLast;
        if (marks) record |= SC_SPAN_TERMINATED;
        imageStore(spans, ivec2(i - frame.window.z, j), uvec4(record));
        if (marks) {
            atomicMax(rows[2 * j], uint(frame.size.x - missingFirst));
            atomicMax(rows[2 * j + 1], uint(missingLast + 1));
        }
    }
    if (hasData) {
        atomicMax(rows[2 * j], uint(frame.size.x - dataFirst));
        atomicMax(rows[2 * j + 1], uint(dataLast + 1));
    }
    gLoops += subgroupAdd(gAlonePasses);
    reportLoops();
    if (i < 0 || i >= frame.size.x) return; // guard-band rays feed the right eye only
    if (kSurfaces) acc = leftAcc;
#else
    reportLoops();
#endif
    if (surface.a < SC_NO_SURFACE) blendUnder(acc, vec4(surface.rgb, 1.0)); // opaque surfaces
    vec3 rgb = acc.rgb + (1.0 - acc.a) * frame.background.rgb;
    imageStore(eyeImage, ivec2(i, j), vec4(rgb, acc.a));
}
