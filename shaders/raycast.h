// Ray-cast pipeline (raycast.comp): bindings, push constants, workgroup size. Two variants are built
// from the same source: `raycast` (one eye, the two-pass baseline) and `raycast_layers` (left eye plus
// re-projection of segments into the layer array, SC_REPROJECT=1), and a third, `raycast_recast`
// (SC_RECAST=1), casts the right-eye pixels of the hybrid mode's re-cast list (recast.h).
#ifndef SC_SHADERS_RAYCAST_H
#define SC_SHADERS_RAYCAST_H
#include "frame.h"
#include "recast.h"
#include "shading.h"

#define RAYCAST_WG_X 8
#define RAYCAST_WG_Y 8

#define RAYCAST_BINDING_FRAME 0     // uniform FrameUniforms
#define RAYCAST_BINDING_VOLUME 1    // sampler3D, single channel, normalised scalar
#define RAYCAST_BINDING_TF 2        // sampler1D, RGBA transfer function
#define RAYCAST_BINDING_IMAGE 3     // image2D rgba16f: the eye image (premultiplied over background)
#define RAYCAST_BINDING_LAYERS 4    // image2DArray rgba16f: re-projection layers (layers variant)
#define RAYCAST_BINDING_OVERLAP 5   // buffer: overlapping-write counter (layers variant, debug)
#define RAYCAST_BINDING_SPANS 6     // uimage2D r32ui: per left ray, the right columns it wrote (layers)
#define RAYCAST_BINDING_ROWS 7      // buffer: per row, the right columns any ray put data in (layers variant)
#define RAYCAST_BINDING_SHADING 8   // uniform ShadingUniforms
#define RAYCAST_BINDING_CELLS 9     // usampler3D: 1 where a macro cell can hold a visible sample
#define RAYCAST_BINDING_STATUS 10   // buffer: uint status, SC_STATUS_* bits set by any invocation
#define RAYCAST_BINDING_RECAST 11   // buffer: RecastHeader + pixels (recast variant, recast.h)
#define RAYCAST_BINDING_SURFACES 12 // image2DArray rgba32f: both eyes' surfaces (mesh.h), read
#define RAYCAST_BINDING_VOLUME_CUBES 13 // uimage2DArray rg32ui / rgba32ui: voxel cubes (volume.glsl)

// The pipeline's flags, a specialization constant (RAYCAST_SPEC_FLAGS: llvmpipe runs both sides of
// every branch, so a feature a frame does not use must not be in its code; notes §19): how texels
// without a segment are handled, the frame's features, and debug. With neither FULL_WRITE nor SPANS
// the array was cleared: rays write non-empty segments only.
#define RAYCAST_SPEC_FLAGS 2         // after shading.glsl's 0 and 1
#define RAYCAST_FLAG_FULL_WRITE 2    // write every texel of the ray's window, zeros where no segment
#define RAYCAST_FLAG_SPANS 4         // write [first, last] non-empty columns, record the span per ray
#define RAYCAST_FLAG_COUNT_OVERLAP 8 // count texels written by two rays (needs the owner buffer)
// RAYCAST_FLAG_PATH_CORRECTION: segment opacity corrected for the right ray's path length (ray.glsl).
#define RAYCAST_FLAG_PATH_CORRECTION 16
#define RAYCAST_FLAG_LOOP_LIMIT 32 // llvmpipe: report rays whose loop iterations near its limit
// Hybrid mode: a ray that stops early (ERT) marks its span SC_SPAN_TERMINATED and widens its row's
// range to the columns it would still have reached, so the composite sees what is missing there.
#define RAYCAST_FLAG_MARK_TERMINATION 64
#define RAYCAST_FLAG_SURFACES 128 // frames draw meshes (FrameUniforms::surfaces.x != 0, mesh.h)
// Segments blended on their own beside the accumulator: past an ERT threshold of 0.99 the difference
// (acc - before) / (1 - before.a) loses its digits (raycast.comp).
#define RAYCAST_FLAG_DIRECT_SEGMENTS 256
// Debug (STEREOCAST_SHADE_IN_STEP): the casts shade in step, every lane at the same pass, as before
// they deferred the shading (raycast.comp, notes-2 §33): the same images, to compare and to time.
#define RAYCAST_FLAG_SHADE_IN_STEP 512
// The casts without skipping fetch the volume alone, without the TF lookup, at samples whose values
// the TF makes exactly transparent (FrameUniforms::tfClear; raycast.comp, passClear), which costs up
// to SC_CLEAR_PASS_EXTRA_PASSES loop passes a sample more. This flag turns that off: where the TF has
// no transparent entries, where the passes would not fit llvmpipe's budget, and for debug
// (STEREOCAST_NO_CLEAR_PASS): the same images.
#define RAYCAST_FLAG_NO_CLEAR_PASS 1024
#define SC_CLEAR_PASS_EXTRA_PASSES 1

// The shading models whose casts defer the shading (raycast.comp; unshaded there is nothing to
// defer), and the loop passes the deferred casts may spend beyond a cast in step on one sample: the
// pass and its fetch loop's, with skipping the skip loop's two, and the layers cast's fill loop and
// the loop that begins the segments its fetch loop passed (notes-2 §33-34). The renderer shades a
// frame in step where they would pass llvmpipe's budget.
#define SC_DEFERS_SHADING(model)                                                                             \
    ((model) == SHADING_PHONG || (model) == SHADING_SHADOW || (model) == SHADING_AO ||                       \
     (model) == SHADING_RANDOM)
#define SC_DEFERRED_EXTRA_PASSES(skip, layers) (((skip) ? 4 : 2) + ((layers) ? 2 : 0))

// Status bits (RAYCAST_BINDING_STATUS, zeroed before each pass): SC_STATUS_LOOP_LIMIT (frame.h).

// A ray's span record: first | last << 16 (right columns); SC_EMPTY_SPAN when it wrote nothing.
// With RAYCAST_FLAG_MARK_TERMINATION bit 31 says the ray stopped early (ERT) at column `last`: the
// columns past it lack its samples. An empty span with the bit: it stopped before column 0.
#define SC_EMPTY_SPAN 0x0000FFFFu
#define SC_SPAN_LAST_MASK 0x7FFFu
#define SC_SPAN_TERMINATED 0x80000000u
// Row records, two uints per row, zeroed each frame: [0] = max over rays of (width - first data
// column), [1] = max over rays of (last data column + 1). Both are maxima so that zero is the
// identity; a row with no data keeps [0] = 0, i.e. an empty range [width, 0).

SC_SHADER_NAMESPACE_BEGIN
struct RaycastPush {
    int eye;         // 0 left, 1 right (which EyeUniforms to use)
    int firstColumn; // column of invocation x = 0 (negative with a left guard band)
    int firstRow;    // row of invocation y = 0 (FrameSetup::eyeRects); 0 for the re-cast's list
    int pad1;
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::RaycastPush) <= SC_MAX_PUSH_CONSTANT_BYTES);
#endif

#endif
