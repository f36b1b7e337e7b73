// Shading of one classified sample. Requires `shading` (ShadingUniforms), `tfTex` and volume.glsl.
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
#define SC_PROBE_BLOCK_LOOP [[unroll]] // a block's probes: constant bounds, so unrolled
#else
const bool kProbeBlocks = false;
#define SC_PROBE_BLOCK_LOOP SC_PROBE_LOOP // random directions: the steps are a loop of their own
#endif
// Probes per pass of the shadow and AO loops; one, a plain loop, unless blocked.
const int kShadowBlock = kProbeBlocks ? SC_SHADOW_BLOCK : 1;
const int kAoBlock = kProbeBlocks ? SC_AO_BLOCK : 1;

// SC_PROBE_LOOPS_TEST_AT_END (raycast.comp): the probe loops test their ends after each pass (their
// trip counts are at least 1). llvmpipe runs the whole body of a loop's leaving pass with no lane
// active: a probe more per loop, 5 of 21 at 16 random-direction samples (notes-3 §39). The counts
// below still include those passes: an upper bound. fused.comp keeps its loops as they are.

// Loop passes of one classify() call on llvmpipe (shading.h).
#if SC_SHADING == SHADING_RANDOM
const int kProbeLoopPasses = SC_PROBE_PASSES(SC_SHADING, kRandomDirections, kRandomSteps, kProbeBlocks);
const int kProbeIdlePasses = SC_PROBE_IDLE_PASSES(SC_SHADING, kRandomSteps, kProbeBlocks);
#else
const int kProbeLoopPasses = SC_PROBE_PASSES(SC_SHADING, 1, 0, kProbeBlocks);
const int kProbeIdlePasses = SC_PROBE_IDLE_PASSES(SC_SHADING, 0, kProbeBlocks);
#endif

// Opacity over `steps` reference steps of a TF entry's log2 transmittance per reference step (the
// alpha that tfTex holds, TransferFunction::gpuTable): 1 - (1 - alpha)^steps, one exp2 where pow
// would be a log2 and an exp2 (docs/notes.md §26). Transparent samples stay exactly 0.
float opacityForStep(float log2Transmittance, float steps) {
    return log2Transmittance < 0.0 ? 1.0 - exp2(steps * log2Transmittance) : 0.0;
}

// Opacity of a probe sample, corrected for the probe's step length. `map`: the ray's classifyMap
// (ray.glsl): the TF coordinate's scale and offset, the probe step's correction exponent, and the
// volume's slices (volume.glsl).
float probeOpacity(vec3 p, vec4 map) {
    return opacityForStep(texture(tfTex, map.x * volumeValue(p, map.w) + map.y).a, map.z);
}

// SC_SHADING selects the model at compile time: one pipeline per model keeps the unshaded march free
// of the probe loops (with them merely present, llvmpipe ran the layers variant 7x slower).
// `map` and `light0`: the ray's classifyMap and light (ray.glsl). A uniform read inside a probe loop
// is read again on every pass; each is read once before its loop.
vec3 shade(vec3 p, vec3 rgb, vec4 map, vec3 light0) {
#if SC_SHADING == SHADING_PHONG
    {
        vec3 d = shading.gradientDelta.xyz;
        vec3 g = vec3(volumeValue(p + vec3(d.x, 0, 0), map.w) - volumeValue(p - vec3(d.x, 0, 0), map.w),
                      volumeValue(p + vec3(0, d.y, 0), map.w) - volumeValue(p - vec3(0, d.y, 0), map.w),
                      volumeValue(p + vec3(0, 0, d.z), map.w) - volumeValue(p - vec3(0, 0, d.z), map.w));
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
        vec3 towardsLight = shading.light.xyz;
        // Constant bounds inside, so that the compiler knows the trip count and unrolls it.
#ifdef SC_PROBE_LOOPS_TEST_AT_END
        int b = 0;
        SC_PROBE_LOOP do {
            [[unroll]] for (int q = 1; q <= kShadowBlock; ++q)
                transmittance *= 1.0 - probeOpacity(p + float(b + q) * towardsLight, map);
            b += kShadowBlock;
        } while (b < SHADING_SHADOW_SAMPLES);
#else
        SC_PROBE_LOOP for (int b = 0; b < SHADING_SHADOW_SAMPLES; b += kShadowBlock)
            [[unroll]] for (int q = 1; q <= kShadowBlock; ++q)
                transmittance *= 1.0 - probeOpacity(p + float(b + q) * towardsLight, map);
#endif
        return rgb * transmittance;
    }
#elif SC_SHADING == SHADING_AO
    {
        float occlusion = 0.0;
#ifdef SC_PROBE_LOOPS_TEST_AT_END
        int b = 0;
        SC_PROBE_LOOP do {
            [[unroll]] for (int q = 0; q < kAoBlock; ++q)
                occlusion += probeOpacity(p + shading.offsets[b + q].xyz, map);
            b += kAoBlock;
        } while (b < SHADING_AO_SAMPLES);
#else
        SC_PROBE_LOOP for (int b = 0; b < SHADING_AO_SAMPLES; b += kAoBlock)
            [[unroll]] for (int q = 0; q < kAoBlock; ++q)
                occlusion += probeOpacity(p + shading.offsets[b + q].xyz, map);
#endif
        return rgb * (1.0 - occlusion / float(SHADING_AO_SAMPLES));
    }
#elif SC_SHADING == SHADING_RANDOM
    {
        vec3 light = vec3(0.0);
        const int directions = kRandomDirections, steps = kRandomSteps;
        if (steps == 0) return rgb * light0; // 0 samples: one unoccluded light
#ifdef SC_PROBE_LOOPS_TEST_AT_END
        int d = 0;
        SC_PROBE_LOOP do {
            float transmittance = 1.0;
            vec3 direction = shading.offsets[d].xyz;
            int m = 1;
            SC_PROBE_BLOCK_LOOP do {
                transmittance *= 1.0 - probeOpacity(p + float(m) * direction, map);
                ++m;
            } while (m <= steps);
            light += shading.colors[d].rgb * transmittance;
            ++d;
        } while (d < directions);
#else
        SC_PROBE_LOOP for (int d = 0; d < directions; ++d) {
            float transmittance = 1.0;
            vec3 direction = shading.offsets[d].xyz;
            SC_PROBE_BLOCK_LOOP for (int m = 1; m <= steps; ++m)
                transmittance *= 1.0 - probeOpacity(p + float(m) * direction, map);
            light += shading.colors[d].rgb * transmittance;
        }
#endif
        return rgb * light / float(directions);
    }
#elif SC_SHADING == SHADING_RANDOM_UNOCCLUDED
    return rgb * light0;
#else
    return rgb;
#endif
}

#endif
