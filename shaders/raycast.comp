#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
// Front-to-back emission-absorption ray caster (paper §4). With SC_REPROJECT the left rays also
// composite consecutive samples that fall into one right-eye pixel into a segment and store each
// segment in layer (i mod L) at that right pixel (paper §3.1-3.2).
#include "raycast.h"

layout(local_size_x = RAYCAST_WG_X, local_size_y = RAYCAST_WG_Y) in;

layout(std140, binding = RAYCAST_BINDING_FRAME) uniform FrameBlock { FrameUniforms frame; };
layout(binding = RAYCAST_BINDING_VOLUME) uniform sampler3D volumeTex;
layout(binding = RAYCAST_BINDING_TF) uniform sampler1D tfTex;
layout(std140, binding = RAYCAST_BINDING_SHADING) uniform ShadingBlock { ShadingUniforms shading; };
layout(binding = RAYCAST_BINDING_IMAGE, rgba16f) uniform writeonly image2D eyeImage;
#if SC_REPROJECT
layout(binding = RAYCAST_BINDING_LAYERS, rgba16f) uniform writeonly image2DArray layers;
layout(std430, binding = RAYCAST_BINDING_OVERLAP) buffer OverlapBlock {
    uint overlapCount;
    uint owner[]; // per layer texel: 1 + index of the ray that wrote it
};
layout(std430, binding = RAYCAST_BINDING_SPANS) writeonly buffer SpanBlock { uint spans[]; };
layout(std430, binding = RAYCAST_BINDING_ROWS) buffer RowBlock { uint rows[]; };
#endif
layout(push_constant) uniform PushBlock { RaycastPush pc; };

#include "ray.glsl"

#if SC_REPROJECT
int gI, gRow;              // this invocation's left column and row
int gLast = -1;               // last right column written (any texel)
int gFirst = -1, gDataLast = -1; // first and last right columns with a non-empty segment

void storeTexel(int column, vec4 value) {
    if (column < 0 || column >= frame.size.x) return;
    int L = frame.size.z;
    int layer = ((gI % L) + L) % L; // GLSL % is undefined for negative operands
    imageStore(layers, ivec3(column, gRow, layer), value);
    if ((pc.flags & RAYCAST_FLAG_COUNT_OVERLAP) != 0) {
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

void storeSegment(int column, vec4 segment, int windowBegin) {
    bool empty = segment.a <= 0.0;
    if ((pc.flags & RAYCAST_FLAG_FULL_WRITE) != 0) {
        fillZeros(gLast >= 0 ? gLast + 1 : windowBegin, column);
    } else {
        if (empty) return;
        if ((pc.flags & RAYCAST_FLAG_SPANS) != 0 && gLast >= 0) fillZeros(gLast + 1, column);
    }
    storeTexel(column, segment);
    gLast = column;
    if (!empty) {
        if (gFirst < 0) gFirst = column;
        gDataLast = column;
    }
}

// Depth at which column `c` ends: floor(i + 0.5 - shift(t)) reaches c + 1 where
// shift(t) = i - 0.5 - c, i.e. t = k e / (i - 0.5 - c - k c); never when that is not positive.
float columnEnd(int c) {
    float d = float(gI) - 0.5 - float(c) - frame.reproject.y;
    return d > 0.0 ? frame.reproject.x / d : 3.0e38;
}
#endif

void main() {
    int i = int(gl_GlobalInvocationID.x) + pc.firstColumn;
    int j = int(gl_GlobalInvocationID.y);
#if SC_REPROJECT
    if (i >= frame.window.w || j >= frame.size.y) return;
    gI = i;
    gRow = j;
    int windowBegin = i + frame.window.x;
    int windowLast = i + frame.window.y;
#else
    if (i >= frame.size.x || j >= frame.size.y) return;
#endif

    Ray ray = setupRay(pc.eye, i, j);
    vec4 acc = vec4(0.0);
    if (ray.tBegin <= ray.tEnd) {
#if SC_REPROJECT
        // One segment per right column: march to the depth where the column ends, then store. The
        // store sits outside the sample loop, so neighbouring rays (which cross column boundaries at
        // the same depths) store together instead of every sample paying for a divergent store.
        int k = 0;
        bool done = false;
        float tAfterEnd = uintBitsToFloat(floatBitsToUint(ray.tEnd) + 1u); // tEnd > 0: the next float up
        int column = windowBegin - 1;
        while (!done) {
            float t = ray.tBegin + float(k) * ray.dt;
            int c = int(floor(float(i) + 0.5 - (frame.reproject.x / t + frame.reproject.y)));
            column = clamp(c, column + 1, windowLast);
            float tColumnEnd = column == windowLast ? 3.0e38 : columnEnd(column);
            // The segment is not accumulated on its own: with acc = before over segment,
            // segment = (acc - before) / (1 - before.a), and 1 - before.a >= 1 - ERT threshold.
            vec4 before = acc;
            // One compare per sample: t >= tStop covers both the column's end and the ray's exit
            // (t > tEnd is t >= the next float above tEnd).
            float tStop = min(tColumnEnd, tAfterEnd);
            for (;; ++k) {
                t = ray.tBegin + float(k) * ray.dt;
                if (t >= tStop) { done = t > ray.tEnd; break; }
                blendUnder(acc, classify(ray, t));
                if (acc.a >= frame.march.z) { done = true; break; } // ERT ends the right segments too
            }
            storeSegment(column, (acc - before) / (1.0 - before.a), windowBegin);
        }
#else
        for (int k = 0;; ++k) {
            float t = ray.tBegin + float(k) * ray.dt;
            if (t > ray.tEnd) break;
            blendUnder(acc, classify(ray, t));
            if (acc.a >= frame.march.z) break; // early ray termination
        }
#endif
    }
#if SC_REPROJECT
    if ((pc.flags & RAYCAST_FLAG_FULL_WRITE) != 0) fillZeros(gLast >= 0 ? gLast + 1 : windowBegin, windowLast + 1);
    // Clamped to the image: the composite only asks about columns inside it.
    int dataFirst = max(gFirst, 0), dataLast = min(gDataLast, frame.size.x - 1);
    bool hasData = gFirst >= 0 && dataFirst <= dataLast;
    if ((pc.flags & RAYCAST_FLAG_SPANS) != 0) {
        // The span covers every texel written in [first, last]; zeros in it are real writes.
        uint record = hasData ? uint(dataFirst) | (uint(dataLast) << 16) : SC_EMPTY_SPAN;
        spans[uint(j) * uint(frame.window.w - frame.window.z) + uint(i - frame.window.z)] = record;
    }
    if (hasData) {
        atomicMax(rows[2 * j], uint(frame.size.x - dataFirst));
        atomicMax(rows[2 * j + 1], uint(dataLast + 1));
    }
    if (i < 0 || i >= frame.size.x) return; // guard-band rays feed the right eye only
#endif
    vec3 rgb = acc.rgb + (1.0 - acc.a) * frame.background.rgb;
    imageStore(eyeImage, ivec2(i, j), vec4(rgb, acc.a));
}
