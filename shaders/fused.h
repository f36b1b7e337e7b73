// Fused pipeline (fused.comp): the left eye ray cast and the right eye re-projected in one dispatch,
// with the right-eye accumulators in workgroup shared memory instead of a global layer array.
#ifndef SC_SHADERS_FUSED_H
#define SC_SHADERS_FUSED_H
#include "frame.h"
#include "shading.h"

// A workgroup row of 8 invocations walks one row span from right to left, 8 rays (a chunk) at a time.
// A chunk is the columns of an 8x8 depth-grid tile (ray.glsl), so its rays cross right-pixel
// boundaries at the same sample indices. A workgroup holds 1, 2, 4 or 8 such rows (FUSED_SPEC_INVOCATIONS),
// neighbouring image rows of one tile: they share the depth grid too, so all its invocations march in
// step, each row with its own ring of accumulators. The host picks the rows so that the workgroup is
// one subgroup of the size it requires (subgroup size control, Vulkan 1.3), and subgroup-uniform
// control flow is workgroup-uniform; where it cannot guarantee that, the collective operations go
// through shared memory (FUSED_SPEC_WORKGROUP_SYNC).
#define FUSED_WG_X 8
#define FUSED_MAX_ROWS 8

#define FUSED_BINDING_FRAME 0        // uniform FrameUniforms
#define FUSED_BINDING_VOLUME 1       // sampler3D
#define FUSED_BINDING_TF 2           // sampler1D
#define FUSED_BINDING_LEFT 3         // image2D rgba16f: the left eye
#define FUSED_BINDING_SHADING 4      // uniform ShadingUniforms
#define FUSED_BINDING_CELLS 5        // usampler3D: macro-cell occupancy (empty-space skipping)
#define FUSED_BINDING_RIGHT 6        // image2D rgba16f: the right eye
#define FUSED_BINDING_SURFACES 7     // image2DArray rgba32f: both eyes' surfaces (mesh.h), read
#define FUSED_BINDING_STATUS 8       // buffer FusedStatus: llvmpipe's loop counts (FUSED_SPEC_COUNT_LOOPS)
#define FUSED_BINDING_VOLUME_CUBES 9 // uimage2DArray rg32ui / rgba32ui: voxel cubes (volume.glsl)

// Specialization constants (after shading.glsl's 0 and 1).
#define FUSED_SPEC_RING 2       // right-pixel accumulators per workgroup row, a power of two
#define FUSED_SPEC_HALF_SLOTS 3 // 1: accumulators as packed 16-bit pairs (8 bytes), 0: floats (16 bytes)
// 1: the workgroup's rounds, votes and shuffles go through shared memory and workgroup barriers, for
// devices whose subgroups are narrower than the workgroup (lavapipe at 4 lanes); 0: subgroup
// operations (the workgroup is one subgroup).
#define FUSED_SPEC_WORKGROUP_SYNC 4
// Invocations per workgroup (local_size_x): FUSED_WG_X per image row, rows of 8 lanes one after
// the other, so that a workgroup of one subgroup can require full subgroups (x a multiple of it).
#define FUSED_SPEC_INVOCATIONS 5
// 1 on llvmpipe: count the loop passes as its loop limiter does and report them (FusedStatus).
#define FUSED_SPEC_COUNT_LOOPS 6
// Shared memory of those collectives per invocation (an int and a vec4), beside the rings.
#define FUSED_COLLECTIVE_BYTES_PER_INVOCATION (4 + 16)

// FusedPush.flags
#define FUSED_FLAG_STEREO_ERT 1      // a ray stops when its pixel and the right pixels it feeds are opaque
#define FUSED_FLAG_PATH_CORRECTION 2 // segment opacity corrected for the right ray's path length

SC_SHADER_NAMESPACE_BEGIN
struct FusedPush {
    int span;  // right columns per workgroup; rays that reach them from outside are cast too (halo)
    int flags; // FUSED_FLAG_*
    int pad0, pad1;
};
// The status buffer as a fused dispatch writes it (zeroed before it): the largest loop-pass counts
// of one chunk of 8 rays and of one invocation over the dispatch. An invocation past SC_LOOP_BUDGET
// may have been cut short; the host casts the frame again with narrower spans (Renderer::render).
struct FusedStatus {
    uint chunkPasses;      // the most loop passes one chunk took in any invocation
    uint invocationPasses; // the most loop passes of one invocation
    uint pad0, pad1;
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::FusedStatus) == 16);
static_assert(sizeof(sc::shader::FusedPush) <= SC_MAX_PUSH_CONSTANT_BYTES);
#endif

#endif
