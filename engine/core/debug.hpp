// Every debug switch of the engine, in one place. Each can be set from the environment so tests and
// apps need no rebuild.
#pragma once
#include <cstdlib>
#include <string>

namespace sc::debug {

inline bool envFlag(const char* name) {
    const char* v = std::getenv(name);
    return v && *v && std::string(v) != "0";
}

// STEREOCAST_VALIDATION=1: enable VK_LAYER_KHRONOS_validation with synchronization validation.
inline bool validationFromEnv() {
    return envFlag("STEREOCAST_VALIDATION");
}

// STEREOCAST_DEVICE=substring: pick the physical device whose name contains it (e.g. llvmpipe).
inline std::string deviceFromEnv() {
    const char* v = std::getenv("STEREOCAST_DEVICE");
    return v ? v : "";
}

// STEREOCAST_COUNT_OVERLAP=1: the layers pass counts layer texels written by two different rays,
// which only happens when L is below the estimate (costs an owner buffer of W*H*L uints).
inline bool countOverlapFromEnv() {
    return envFlag("STEREOCAST_COUNT_OVERLAP");
}

// STEREOCAST_SURFACE_EYES=1: the surface pass draws each eye on its own instead of both at once
// with multiview (render/surfaces.cpp), to compare the two or to work around a driver's multiview.
inline bool surfaceEyesFromEnv() {
    return envFlag("STEREOCAST_SURFACE_EYES");
}

// STEREOCAST_FAIL_SUBMIT=N: the N-th queue submission of the process fails as if the device were
// lost (VK_ERROR_DEVICE_LOST), to test that every path ends with a message instead of a terminate.
inline unsigned failSubmitFromEnv() {
    const char* v = std::getenv("STEREOCAST_FAIL_SUBMIT");
    return v ? unsigned(std::strtoul(v, nullptr, 10)) : 0u;
}

// STEREOCAST_FUSED_ROWS=R (1, 2, 4 or 8): fused workgroups of R image rows that synchronise through
// shared memory whatever the subgroups (render/stereo_targets.cpp), to test the row layouts a wider
// GPU subgroup would pick on a device that has none that wide. 0 or unset: the device decides.
inline unsigned fusedRowsFromEnv() {
    const char* v = std::getenv("STEREOCAST_FUSED_ROWS");
    return v ? unsigned(std::strtoul(v, nullptr, 10)) : 0u;
}

// STEREOCAST_FUSED_UNBOUNDED=1: on llvmpipe, fused spans are not bounded by the loop budget and a frame
// past it is not cast again (its counts are still reported), to test the count against llvmpipe's
// own loop limit (tests/test_fused_loops.cpp).
inline bool fusedUnboundedFromEnv() {
    return envFlag("STEREOCAST_FUSED_UNBOUNDED");
}

// STEREOCAST_SHADE_IN_STEP=1: the ray casts shade every sample in the pass that fetches it instead
// of deferring the shading to a pass the subgroup shares (shaders/raycast.comp): the same images,
// for tests and timings.
inline bool shadeInStepFromEnv() {
    return envFlag("STEREOCAST_SHADE_IN_STEP");
}

// STEREOCAST_DEFER_ALWAYS=1: on llvmpipe, the casts defer their shading even where the renderer's
// worst case says the deferred passes would not fit its loop budget (Renderer::deferredShadingFits);
// the shaders' own count must then refuse what llvmpipe would cut short (tests/test_oracle.cpp).
inline bool deferAlwaysFromEnv() {
    return envFlag("STEREOCAST_DEFER_ALWAYS");
}

// STEREOCAST_WHOLE_DISPATCH=1: the casts and the composite run every pixel, also those whose rays
// cannot meet the sampled box, instead of clearing them (render::FrameSetup::eyeRects): the same
// images, to compare and to time.
inline bool wholeDispatchFromEnv() {
    return envFlag("STEREOCAST_WHOLE_DISPATCH");
}

// STEREOCAST_NO_CLEAR_PASS=1: the ray casts look every sample up in the transfer function, also where
// the volume's value alone says it is transparent (shaders/raycast.comp, passClear): the same images,
// to compare and to time.
inline bool noClearPassFromEnv() {
    return envFlag("STEREOCAST_NO_CLEAR_PASS");
}

// STEREOCAST_VOLUME_3D=1: on a CPU device a volume is sampled as a 3D texture (R8 or R16), as every
// volume is on a GPU, instead of the packed array of voxel cubes (shaders/volume.glsl), to compare
// the layouts' images and times.
inline bool volume3dFromEnv() {
    return envFlag("STEREOCAST_VOLUME_3D");
}

// STEREOCAST_VERBOSE=1: print every validation message with its full text (default: first 20).
inline bool verboseFromEnv() {
    return envFlag("STEREOCAST_VERBOSE");
}

} // namespace sc::debug
