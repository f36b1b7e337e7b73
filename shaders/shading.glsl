// Shading of one classified sample. Requires `shading` (ShadingUniforms), `volumeTex`, `tfTex`.
#ifndef SC_SHADING_GLSL
#define SC_SHADING_GLSL

#if SC_SHADING == SHADING_RANDOM
// Direction count and steps are specialization constants: the JIT then sees fixed trip counts (with
// counts read from the uniform block, llvmpipe ran even the 0-sample case 2.5x slower than no shading).
layout(constant_id = 0) const int kRandomDirections = 1;
layout(constant_id = 1) const int kRandomSteps = 0;
#endif

// Probe loops stay loops: llvmpipe compiles and runs them faster than unrolled code, which it
// executes for every sample whether or not a lane shades it (docs/notes.md §13, §20). A shader whose
// invocations march many rays defines SC_PROBE_BLOCKS: each pass of a probe loop then takes a few
// probes (shading.h), in the same order, so a shaded sample costs fewer of llvmpipe's loop passes.
#define SC_PROBE_LOOP [[dont_unroll]]
#ifdef SC_PROBE_BLOCKS
const bool kProbeBlocks = true;
#else
const bool kProbeBlocks = false;
#endif

// Loop passes of one classify() call on llvmpipe (shading.h).
#if SC_SHADING == SHADING_RANDOM
const int kProbeLoopPasses = SC_PROBE_PASSES(SC_SHADING, kRandomDirections, kRandomSteps, kProbeBlocks);
const int kProbeIdlePasses = SC_PROBE_IDLE_PASSES(SC_SHADING, kRandomSteps, kProbeBlocks);
#else
const int kProbeLoopPasses = SC_PROBE_PASSES(SC_SHADING, 1, 0, kProbeBlocks);
const int kProbeIdlePasses = SC_PROBE_IDLE_PASSES(SC_SHADING, 0, kProbeBlocks);
#endif

// Opacity of a probe sample, corrected for the probe's step length.
float probeOpacity(vec3 p) {
    float a = texture(tfTex, frame.classifyMap.x * texture(volumeTex, p).r + frame.classifyMap.y).a;
    return 1.0 - pow(max(1.0 - a, 0.0), shading.probe.x);
}

// SC_SHADING selects the model at compile time: one pipeline per model keeps the unshaded march free
// of the probe loops (with them merely present, llvmpipe ran the layers variant 7x slower).
vec3 shade(vec3 p, vec3 rgb) {
#if SC_SHADING == SHADING_PHONG
    {
        vec3 d = shading.gradientDelta.xyz;
        vec3 g = vec3(texture(volumeTex, p + vec3(d.x, 0, 0)).r - texture(volumeTex, p - vec3(d.x, 0, 0)).r,
                      texture(volumeTex, p + vec3(0, d.y, 0)).r - texture(volumeTex, p - vec3(0, d.y, 0)).r,
                      texture(volumeTex, p + vec3(0, 0, d.z)).r - texture(volumeTex, p - vec3(0, 0, d.z)).r);
        vec3 n = (shading.gradientToHead * vec4(g, 0.0)).xyz;
        float len = length(n);
        if (len <= 1e-6) return rgb * shading.phong.x;
        n /= len;
        float diffuse = abs(dot(n, shading.lightHead.xyz));
        float specular = pow(abs(dot(n, shading.halfHead.xyz)), shading.phong.w);
        return rgb * (shading.phong.x + shading.phong.y * diffuse) + vec3(shading.phong.z * specular);
    }
#elif SC_SHADING == SHADING_SHADOW
    {
        float transmittance = 1.0;
#ifdef SC_PROBE_BLOCKS
        // Constant bounds inside, so that the compiler knows the trip count and unrolls it.
        SC_PROBE_LOOP for (int b = 0; b < SHADING_SHADOW_SAMPLES; b += SC_SHADOW_BLOCK)
            [[unroll]] for (int q = 1; q <= SC_SHADOW_BLOCK; ++q)
                transmittance *= 1.0 - probeOpacity(p + float(b + q) * shading.light.xyz);
#else
        SC_PROBE_LOOP for (int m = 1; m <= SHADING_SHADOW_SAMPLES; ++m)
            transmittance *= 1.0 - probeOpacity(p + float(m) * shading.light.xyz);
#endif
        return rgb * transmittance;
    }
#elif SC_SHADING == SHADING_AO
    {
        float occlusion = 0.0;
#ifdef SC_PROBE_BLOCKS
        SC_PROBE_LOOP for (int b = 0; b < SHADING_AO_SAMPLES; b += SC_AO_BLOCK)
            [[unroll]] for (int q = 0; q < SC_AO_BLOCK; ++q)
                occlusion += probeOpacity(p + shading.offsets[b + q].xyz);
#else
        SC_PROBE_LOOP for (int m = 0; m < SHADING_AO_SAMPLES; ++m)
            occlusion += probeOpacity(p + shading.offsets[m].xyz);
#endif
        return rgb * (1.0 - occlusion / float(SHADING_AO_SAMPLES));
    }
#elif SC_SHADING == SHADING_RANDOM
    {
        vec3 light = vec3(0.0);
        const int directions = kRandomDirections, steps = kRandomSteps;
        if (steps == 0) return rgb * shading.colors[0].rgb; // 0 samples: one unoccluded light
        SC_PROBE_LOOP for (int d = 0; d < directions; ++d) {
            float transmittance = 1.0;
#ifdef SC_PROBE_BLOCKS
            [[unroll]]
#else
            SC_PROBE_LOOP
#endif
            for (int m = 1; m <= steps; ++m)
                transmittance *= 1.0 - probeOpacity(p + float(m) * shading.offsets[d].xyz);
            light += shading.colors[d].rgb * transmittance;
        }
        return rgb * light / float(directions);
    }
#elif SC_SHADING == SHADING_RANDOM_UNOCCLUDED
    return rgb * shading.colors[0].rgb;
#else
    return rgb;
#endif
}

#endif
