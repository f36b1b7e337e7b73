// Composite pipeline (composite.comp): blends, per right pixel, the layers that can reach it front
// to back, starting at its entry layer. The hybrid variant (SC_HYBRID) also lists the pixels whose
// blend it cannot vouch for (recast.h), which the right-eye ray caster then casts.
#ifndef SC_SHADERS_COMPOSITE_H
#define SC_SHADERS_COMPOSITE_H
#include "frame.h"
#include "recast.h"

#define COMPOSITE_WG_X 8
#define COMPOSITE_WG_Y 8

#define COMPOSITE_BINDING_FRAME 0    // uniform FrameUniforms
#define COMPOSITE_BINDING_LAYERS 1   // image2DArray rgba16f (read)
#define COMPOSITE_BINDING_IMAGE 2    // image2D rgba16f: the right eye image
#define COMPOSITE_BINDING_SPANS 3    // uimage2D r32ui: per left ray span records (raycast.h)
#define COMPOSITE_BINDING_ROWS 4     // buffer: per row data range (raycast.h, RAYCAST_BINDING_ROWS)
#define COMPOSITE_BINDING_RECAST 5   // buffer: RecastHeader + pixels (hybrid variant)
#define COMPOSITE_BINDING_SURFACES 6 // image2DArray rgba32f: both eyes' surfaces (mesh.h), read

SC_SHADER_NAMESPACE_BEGIN
struct CompositePush {
    int useSpans; // 1: skip layers whose ray did not write this column (span records)
    // Hybrid: a pixel is re-cast once the estimate of its error (composite.comp) passes this.
    float tolerance;
    int originX, originY; // the dispatch's first pixel
    // Right pixels [x, z) x [y, w) that can hold more than background (FrameSetup::eyeRects[1]),
    // clamped to the image: the blend of any other is background, whatever the dispatch covers.
    ivec4 rect;
};
SC_SHADER_NAMESPACE_END

#ifdef __cplusplus
static_assert(sizeof(sc::shader::CompositePush) <= SC_MAX_PUSH_CONSTANT_BYTES);
#endif

#endif
