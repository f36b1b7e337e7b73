#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_basic : require
#if SC_SUBPIXEL
#extension GL_KHR_shader_subgroup_shuffle_relative : require
#endif
// Fused stereo ray casting: the left rays of a row span are cast from right to left in chunks of 8;
// each finished right-eye segment is blended at once into that right pixel's accumulator in shared
// memory, and a right pixel is written out as soon as no ray still to come can reach it. There is no
// layer array, no clear and no composite pass.
//
// Why blending at once is front to back: right column c is reached by the left rays
// i in [c - window.y, c - window.x], and of two such rays the one further right sees c nearer (its
// samples project further left). Chunks go right to left, so earlier chunks are in front. Inside a
// chunk the rays share one depth grid and the rounds below keep them in step: ray i + 1 covers
// column c + 1 over exactly the samples where ray i covers c, so ray i + 1 has finished its segment
// of c one segment before ray i starts its own.
//
// Why no two rays of a chunk blend into one accumulator in the same round: segments are chosen by
// relative column r = c - i from one lane-independent, monotone table end(r) (the first sample past
// r): a segment starting at sample k is the smallest r after the previous one with end(r) > k. A
// round ends at the smallest end(r) among the lanes, K; a lane that ends its segment then, or stops
// inside it (opaque, or out of the volume), holds a segment containing sample K - 1 whose end is at
// least K, and with that rule every such lane holds the same r. Their columns i + r then differ.
//
// SC_SUBPIXEL: instead of giving a left sample wholly to the right pixel it falls into, right column
// c at each depth takes the sample interpolated between the two left rays whose projections bracket
// its centre (He & Kaufman 1996), weighted by the sub-pixel distance. The rays i and i + 1 are
// neighbouring lanes on one depth grid, so the neighbour's sample is one shuffle away; lane 7 re-casts
// the previous chunk's first ray as that neighbour (chunks advance by 7 and each chunk's 8 rays form
// the depth-grid tile). Every column still takes one sample per depth, from one lane: front to back.
#include "fused.h"
#include "mesh.h"

layout(std140, binding = FUSED_BINDING_FRAME) uniform FrameBlock { FrameUniforms frame; };
layout(binding = FUSED_BINDING_TF) uniform sampler1D tfTex;
layout(std140, binding = FUSED_BINDING_SHADING) uniform ShadingBlock { ShadingUniforms shading; };
layout(binding = FUSED_BINDING_CELLS) uniform usampler3D cellsTex;
layout(binding = FUSED_BINDING_LEFT, rgba16f) uniform writeonly image2D leftImage;
layout(binding = FUSED_BINDING_RIGHT, rgba16f) uniform writeonly image2D rightImage;
layout(binding = FUSED_BINDING_SURFACES, rgba32f) uniform readonly image2DArray surfaceImage;
layout(binding = FUSED_BINDING_STATUS, std430) buffer StatusBlock { FusedStatus loopStatus; };
layout(push_constant) uniform PushBlock { FusedPush pc; };

layout(constant_id = FUSED_SPEC_RING) const int kRing = 64;
layout(constant_id = FUSED_SPEC_HALF_SLOTS) const int kHalfSlots = 0;
layout(constant_id = FUSED_SPEC_WORKGROUP_SYNC) const bool kWorkgroupSync = false;
layout(constant_id = FUSED_SPEC_INVOCATIONS) const int kInvocations = FUSED_WG_X;
layout(constant_id = FUSED_SPEC_COUNT_LOOPS) const bool kCountLoops = false;
layout(local_size_x_id = FUSED_SPEC_INVOCATIONS) in;
const int kRows = kInvocations / FUSED_WG_X;
// Accumulator of right column c of the invocation's row at words [(c mod kRing) * stride, +stride) of
// its row's ring: 4 floats, or where the floats would not fit the device's shared memory 2 words of
// 16-bit unorm pairs. An accumulator is premultiplied and lies in [0, 1] (a shaded highlight above 1
// saturates there, as on the display); unorm keeps 1/65535 everywhere, finer than a half's 1/2048
// near 1. packHalf2x16 crashed LLVM 15 (SIGILL while compiling) on CPUs without F16C (notes §18).
const int kStride = 4 >> kHalfSlots;
shared uint ring[kRows * kRing * kStride];

// This invocation's place in the workgroup: row gPlace / 8, lane gPlace % 8 (main).
int gPlace;

int slotBase(int c) { return ((gPlace / FUSED_WG_X) * kRing + (c & (kRing - 1))) * kStride; }

vec4 loadSlot(int c) {
    int base = slotBase(c);
    if (kHalfSlots != 0) return vec4(unpackUnorm2x16(ring[base]), unpackUnorm2x16(ring[base + 1]));
    return uintBitsToFloat(uvec4(ring[base], ring[base + 1], ring[base + 2], ring[base + 3]));
}

void storeSlot(int c, vec4 v) {
    int base = slotBase(c);
    if (kHalfSlots != 0) {
        ring[base] = packUnorm2x16(v.xy);
        ring[base + 1] = packUnorm2x16(v.zw);
    } else {
        uvec4 u = floatBitsToUint(v);
        ring[base] = u.x;
        ring[base + 1] = u.y;
        ring[base + 2] = u.z;
        ring[base + 3] = u.w;
    }
}

// llvmpipe's loop limit (kCountLoops; docs/notes.md §13, §20): an invocation marches many rays, and
// gallivm ends all its loops, silently, after 65535 passes in all. The shader counts the passes as
// gallivm does, per subgroup (its SIMD vector): every pass of every loop, the one that leaves it
// included, and one pass of a loop that no lane enters. gLoops: this lane's passes of divergent loops
// since the last fold (ray.glsl adds skipEmpty's); gPasses: the subgroup's total, uniform.
int gLoops = 0;
bool gShadedStep = false; // classify() shaded a sample since the last foldProbes()
int gPasses = 0;
#define SC_COUNT_PROBE_LOOPS
#define SC_PROBE_BLOCKS
#define SC_VOLUME_BINDING FUSED_BINDING_VOLUME
#define SC_VOLUME_CUBES_BINDING FUSED_BINDING_VOLUME_CUBES
#include "ray.glsl"

// Where the subgroup is converged, after skipEmpty's call: its loop runs while any lane needs it, the
// busiest lane's passes, and once where no lane called it.
void foldSkipLoops() {
    if (!kCountLoops) return;
    gPasses += max(subgroupMax(gLoops), 1);
    gLoops = 0;
}

// The probe loops of one classify() site, once per pass of the loop around it (ray.glsl).
void foldProbes() {
    if (kCountLoops) gPasses += probeLoopPasses();
}

// Passes of a loop over columns [from, to) in steps of FUSED_WG_X, one column per lane.
int stridedPasses(int from, int to) { return (max(to - from, 0) + FUSED_WG_X - 1) / FUSED_WG_X + 1; }

#if SC_SUBPIXEL
#define FUSED_STRIDE (FUSED_WG_X - 1)
const float kHalf = 0.5; // segment r of ray i: columns i + r whose centre lies in (x_i, x_i + 1]
#else
#define FUSED_STRIDE FUSED_WG_X
const float kHalf = 0.0; // segment r of ray i: the column i + r that x_i falls into
#endif
const int kInf = 0x3fffffff;

// First sample index past relative column r: lane-independent (raycast.comp's columnEnd for ray 0
// when kHalf = 0). x_i = i + 0.5 - shift(t) is where left ray i's sample at depth t projects.
int segmentEnd(int r, float dt) {
    float d = (kHalf - 0.5) - float(r) - frame.reproject.y;
    if (d <= 0.0) return kInf;
    return int(min(ceil(frame.reproject.x / d / dt), float(kInf)));
}

// The workgroup's collective operations. With subgroups at least as wide as the workgroup they are
// subgroup operations: a subgroup barrier orders the accumulators for all of it, and llvmpipe turns a
// workgroup barrier into a coroutine suspension that spills the march's state (40% slower). Where a
// workgroup spans several subgroups (kWorkgroupSync, a specialization constant: the branch folds away)
// they go through shared memory between workgroup barriers; every call is in workgroup-uniform
// control flow, as the subgroup version already requires of the subgroup. The loops over lanes have
// a fixed trip count once kRows is specialized and are unrolled (llvmpipe's loop limit).
shared int gReduce[kInvocations];
shared vec4 gExchange[kInvocations];

void syncRing() {
    if (kWorkgroupSync) {
        memoryBarrierShared();
        barrier();
    } else {
        subgroupMemoryBarrierShared();
        subgroupBarrier();
    }
}

int groupMin(int x) {
    if (!kWorkgroupSync) return subgroupMin(x);
    barrier(); // the previous reduction's reads are done
    gReduce[gl_LocalInvocationIndex] = x;
    barrier();
    int m = gReduce[0];
    [[unroll]] for (int l = 1; l < kInvocations; ++l) m = min(m, gReduce[l]);
    return m;
}

int groupMax(int x) {
    if (!kWorkgroupSync) return subgroupMax(x);
    barrier();
    gReduce[gl_LocalInvocationIndex] = x;
    barrier();
    int m = gReduce[0];
    [[unroll]] for (int l = 1; l < kInvocations; ++l) m = max(m, gReduce[l]);
    return m;
}

bool groupAny(bool b) { return kWorkgroupSync ? groupMax(b ? 1 : 0) != 0 : anyLane(b); }

#if SC_SUBPIXEL
// The value of the lane to the right in this row. Lane 7 gets the next row's first lane (the last
// invocation its own): it is a helper whose neighbour is never used. Lanes are numbered by
// subgroup invocation where the workgroup is one full subgroup (main), so the shuffle's neighbour is
// the row's next lane whatever order the device gives the invocations.
vec4 groupShuffleDown1(vec4 v) {
    if (!kWorkgroupSync) return subgroupShuffleDown(v, 1);
    barrier();
    gExchange[gl_LocalInvocationIndex] = v;
    barrier();
    return gExchange[min(int(gl_LocalInvocationIndex) + 1, kInvocations - 1)];
}
#endif

void main() {
    // Rows and lanes by subgroup invocation where the workgroup is one full subgroup: Vulkan does not
    // tie gl_SubgroupInvocationID to gl_LocalInvocationIndex, and the sub-pixel shuffle needs the
    // next lane of the row. Otherwise (shared-memory collectives, a partial subgroup) by local index.
    bool oneSubgroup = !kWorkgroupSync && gl_NumSubgroups == 1u && gl_SubgroupSize == uint(kInvocations);
    gPlace = int(oneSubgroup ? gl_SubgroupInvocationID : gl_LocalInvocationIndex);
    int lane = gPlace % FUSED_WG_X;
    // The workgroup's rows lie in one 8-row tile (kRows divides 8). A row past the image takes part in
    // the collectives with nothing to march or write.
    int j = int(gl_WorkGroupID.y) * kRows + gPlace / FUSED_WG_X;
    bool rowInImage = j < frame.size.y;
    // Lavapipe inlines uniform values that control loops and recompiles the shader when they change:
    // the window changes every frame, and each frame paid a compile. Adding a value it cannot know
    // (the dispatch has one workgroup in z) keeps the loop bounds out of its reach (notes §11).
    int opaque = int(gl_WorkGroupID.z);
    ivec4 window = frame.window + opaque;
    int width = frame.size.x + opaque;
    int lo = window.x, hi = window.y + (kHalf > 0.0 ? 1 : 0);
    float threshold = frame.march.z;
    bool stereoErt = (pc.flags & FUSED_FLAG_STEREO_ERT) != 0;
    // Right columns [s0, s1) are this workgroup's; rays [rayLo, rayHi] reach them or are its left pixels.
    int span = pc.span + opaque;
    int s0 = int(gl_WorkGroupID.x) * span, s1 = min(s0 + span, width);
    int rayLo = max(min(s0, s0 - hi), window.z);
    int rayHi = min(max(s1 - 1, s1 - 1 - lo), window.w - 1);
    int top = s1;     // columns >= top are written out
    int zeroed = s1;  // columns >= zeroed have an accumulator
    // Chunks on one grid for every span: multiples of 8, or (sub-pixel, stride 7) the whole row's
    // chunks from its last ray. A ray then belongs to the same chunk, and takes its tile's depth grid,
    // whatever the span, and spans give whole rows' samples.
    int rowHi = min(max(width - 1, width - 1 - lo), window.w - 1); // a whole row's rayHi
    int anchor = rowHi - (FUSED_STRIDE - 1);
    int first = kHalf > 0.0 ? anchor - FUSED_STRIDE * ((anchor - (rayHi - (FUSED_STRIDE - 1))) / FUSED_STRIDE)
                            : rayHi & ~7;
    int chunkPassesMax = 0;
    for (int b = first; b + FUSED_STRIDE - 1 >= rayLo; b -= FUSED_STRIDE) {
        int chunkStart = gPasses;
        int i = b + lane;
        bool helper = lane >= FUSED_STRIDE; // sub-pixel: ray i feeds its left neighbour only
        // Accumulators for the columns this chunk is the first to reach.
        int newLow = max(b + lo, s0);
        for (int c = newLow + lane; c < zeroed; c += FUSED_WG_X) storeSlot(c, vec4(0.0));
        // The chunk loop's pass, this loop's, the ray's cut planes' and (not sub-pixel) the right
        // surfaces' scan (rightSurfaceNeed, window columns where there are meshes).
        if (kCountLoops)
            gPasses += 1 + stridedPasses(newLow, zeroed) + frame.size.w + 1 +
                       (kHalf > 0.0 ? 0 : SC_SURFACES_ON ? hi - lo + 2 : 1);
        zeroed = min(zeroed, newLow);
        syncRing();

        Ray ray = setupRayTile(0, i, j, b);
        // Surfaces: the left eye sees up to its own; the ray marches on as far as the right columns
        // it feeds past it need, and each right column takes samples in front of its own surface
        // only (docs/method.md, "Surfaces").
        vec4 leftSurface = surfaceAt(0, i, j);
        int kLeft = lastBefore(leftSurface.a, ray.dt, ray.kEnd);
#if !SC_SUBPIXEL
        // (Sub-pixel: every lane samples its whole ray, since its left neighbour mixes its samples in.)
        float rightNeed = rightSurfaceNeed(i, j, leftSurface.a, i + lo, i + hi);
        ray.kEnd = max(kLeft, lastBefore(rightNeed, ray.dt, ray.kEnd));
#endif
        float columnSurface = SC_NO_SURFACE; // the right surface of the segment's column
        bool own = rowInImage && !helper && i >= max(s0, 0) && i < s1; // a left pixel of this workgroup
        bool live = rowInImage && !helper && i >= rayLo && i <= rayHi && ray.kBegin <= ray.kEnd;
        // The left accumulator runs for own rays; without stereo-aware ERT every ray runs it and
        // stops when it is opaque (the layers mode's rule), which ends its right segments too.
        bool accActive = own || !stereoErt;
        bool terminated = false, startSegment = true, sampling = false, feeds = false;
        int k = ray.kBegin, kStop = 0, r = lo - 1, column = i + r;
        float segLimit = 2.0; // stereo ERT: the segment's opacity at which its right pixel is opaque
        vec4 acc = vec4(0.0), seg = vec4(0.0), leftAcc = vec4(0.0);
        while (groupAny(live)) {
            int guardPasses = 0; // this lane's passes of the loop below, with the table loops' in each
            if (live && startSegment) {
                k = skipEmpty(ray, k);
                // The next right column this ray has to sample for (without stereo ERT: the next one).
                for (int guard = 0; guard <= hi - lo + 1; ++guard) {
                    // Start from the projection of sample k, then settle on the table.
                    float shift = frame.reproject.x / (float(k) * ray.dt) + frame.reproject.y;
                    // min(max()) rather than clamp(): r + 1 exceeds hi once r reached hi, and clamp
                    // with min > max is undefined in GLSL.
                    int rr = min(max(int(floor(0.5 + kHalf - shift)), r + 1), hi);
                    int settle = 0;
                    while (rr > r + 1 && segmentEnd(rr - 1, ray.dt) > k) --rr, ++settle;
                    int down = settle;
                    while (rr < hi && segmentEnd(rr, ray.dt) <= k) ++rr, ++settle;
                    // Every lane still in this loop is in this pass: the busiest lane's count is the
                    // subgroup's, each of the two loops at most the larger one's passes.
                    if (kCountLoops) guardPasses += 1 + 2 * subgroupMax(max(down, settle - down) + 1);
                    r = rr;
                    column = i + r;
                    kStop = r == hi ? kInf : segmentEnd(r, ray.dt);
                    feeds = column >= s0 && column < s1;
                    columnSurface = feeds ? surfaceAt(1, column, j).a : SC_NO_SURFACE;
                    feeds = feeds && float(k) * ray.dt < columnSurface; // else the surface hides it
                    float ringAlpha = feeds ? loadSlot(column).a : 0.0;
                    feeds = feeds && ringAlpha < threshold;
                    segLimit = stereoErt && !accActive ? (threshold - ringAlpha) / (1.0 - ringAlpha) : 2.0;
                    if (feeds || accActive || k > ray.kEnd) break;
                    if (column >= s1) { k = ray.kEnd + 1; break; } // columns only grow with depth
                    k = kStop;
                }
                guardPasses += 1; // the pass that leaves by the loop's condition
                sampling = (feeds || accActive) && k <= ray.kEnd;
                live = sampling;
                seg = vec4(0.0);
                startSegment = false;
            }
            // The round's pass; the guard and table loops once each where no lane entered the block.
            if (kCountLoops) gPasses += 1 + subgroupMax(guardPasses) + 3;
#if SC_SKIP
            foldSkipLoops();
#endif
            int kFrom = groupMin(live ? k : 0x7fffffff);
            int kTo = min(groupMin(live ? kStop : 0x7fffffff), groupMax(live ? ray.kEnd + 1 : 0));
            for (int kk = kFrom; kk < kTo;) {
#if SC_SUBPIXEL
                // Every lane samples its ray where it is in the volume: its left neighbour may need it.
                vec4 s = vec4(0.0);
                if (kk >= ray.kBegin && kk <= ray.kEnd) s = classify(ray, float(kk) * ray.dt);
                vec4 next = groupShuffleDown1(s);
                if (sampling && kk >= k) {
                    // Weight of ray i + 1: the distance from x_i to the centre of column i + r.
                    float w = clamp(float(r) + frame.reproject.x / (float(kk) * ray.dt) + frame.reproject.y,
                                    0.0, 1.0);
                    if (float(kk) * ray.dt < columnSurface) blendUnder(seg, mix(s, next, w));
#else
                if (sampling && kk >= k) {
                    vec4 s = classify(ray, float(kk) * ray.dt);
                    if (float(kk) * ray.dt < columnSurface) blendUnder(seg, s);
#endif
                    if (accActive) {
                        blendUnder(acc, s);
                        if (kk <= kLeft) leftAcc = acc; // the left eye sees up to its surface
                        if (acc.a >= threshold) {
                            accActive = false;
                            terminated = !stereoErt || !own;
                        }
                    }
                    k = kk + 1;
                    sampling = !terminated && k <= ray.kEnd && (accActive || seg.a < segLimit);
                    if (sampling) {
                        k = skipEmpty(ray, k);
                        sampling = k <= ray.kEnd;
                    }
                }
                // This pass, the probe loops of its sample, skipEmpty's.
                if (kCountLoops) gPasses += 1;
                foldProbes();
#if SC_SKIP
                foldSkipLoops();
                kk = max(kk + 1, groupMin(sampling && k < kTo ? k : kTo));
#else
                ++kk;
#endif
            }
            if (kCountLoops) gPasses += 1; // the pass that leaves the samples
            bool ending = live && (!sampling || k >= kStop);
            bool blend = ending && feeds && seg.a > 0.0;
            if (blend && (pc.flags & FUSED_FLAG_PATH_CORRECTION) != 0) seg = pathCorrected(seg, i, column, j);
            if (blend) { // distinct columns (see the top of the file)
                vec4 a = loadSlot(column);
                storeSlot(column, a + (1.0 - a.a) * seg);
            }
            syncRing();
            if (ending) {
                startSegment = true;
                k = max(k, kStop);
                live = !terminated && k <= ray.kEnd && (accActive || column + 1 < s1);
            }
        }
        if (own) {
            if (leftSurface.a < SC_NO_SURFACE) blendUnder(leftAcc, vec4(leftSurface.rgb, 1.0));
            imageStore(leftImage, ivec2(i, j),
                       vec4(leftAcc.rgb + (1.0 - leftAcc.a) * frame.background.rgb, leftAcc.a));
        }
        // Columns >= b + window.y are reached only by rays >= b, all cast now. The bound only falls:
        // a chunk whose reach ends past the span's top has nothing new to write (and columns >= s1
        // belong to the next span, or lie past the image edge).
        int newTop = b - 1 < rayLo ? s0 : min(max(b + hi, s0), top);
        if (kCountLoops) gPasses += stridedPasses(newTop, top) + 1; // and the rounds' leaving pass
        for (int c = newTop + lane; rowInImage && c < top; c += FUSED_WG_X) {
            vec4 a = loadSlot(c);
            vec4 rightSurface = surfaceAt(1, c, j);
            if (rightSurface.a < SC_NO_SURFACE) blendUnder(a, vec4(rightSurface.rgb, 1.0));
            imageStore(rightImage, ivec2(c, j), vec4(a.rgb + (1.0 - a.a) * frame.background.rgb, a.a));
        }
        top = newTop;
        syncRing();
        chunkPassesMax = max(chunkPassesMax, gPasses - chunkStart);
    }
    if (kCountLoops) {
        gPasses += 1; // the pass that leaves the chunks
        if (subgroupElect()) {
            atomicMax(loopStatus.chunkPasses, uint(chunkPassesMax));
            atomicMax(loopStatus.invocationPasses, uint(gPasses));
        }
    }
}
