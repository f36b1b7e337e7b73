// The volume texture and its one fetch, shared by the ray casts. The including shader defines
// SC_VOLUME_BINDING; SC_PACKED_VOLUME (a pipeline variant, shader::Variant::packed) picks the layout.
//
// An 8-bit volume is packed (render::packSlices): an RGBA8 2D array whose layer Z holds the slices
// 3Z .. 3Z + 3 in r, g, b and a (the last ones clamped to the volume's last slice), so that any two
// neighbouring slices lie in one texel. One bilinear fetch of that array filters x and y for both of
// a sample's slices, and the z weight is applied here. llvmpipe gathers such 32-bit texels with
// vpgatherdd, four per sample, where it loads the eight corners of an R8 3D texture byte by byte
// (docs/notes-2.md §37). 16-bit volumes stay an R16 3D texture: packed in RG16 or RGBA16, llvmpipe
// filtered them more slowly than the 3D texture.
#ifndef SC_VOLUME_GLSL
#define SC_VOLUME_GLSL
#ifndef SC_PACKED_VOLUME
#define SC_PACKED_VOLUME 0
#endif

#if SC_PACKED_VOLUME
layout(binding = SC_VOLUME_BINDING) uniform sampler2DArray volumeTex;
#else
layout(binding = SC_VOLUME_BINDING) uniform sampler3D volumeTex;
#endif

// The normalised value at texture-space p, filtered trilinearly, clamped to the edge as the sampler
// clamps. `slices`: the volume's depth in voxels (frame.classifyMap.z, carried by the Ray).
float volumeValue(vec3 p, float slices) {
#if SC_PACKED_VOLUME
    // The z coordinate in voxels, clamped as clamp-to-edge filters: within half a voxel of either
    // face both slices of the lerp are the face's. The layer z0 / 3 in float, from z0 + 1/2 so that
    // its floor keeps a margin of 1/6 to any rounding of the product (a division may be a multiply
    // by a reciprocal rounded down); a CPU device has no vector integer division.
    float z = clamp(p.z * slices - 0.5, 0.0, slices - 1.0);
    float z0 = floor(z);
    float layer = floor((z0 + 0.5) * (1.0 / 3.0));
    float k = z0 - 3.0 * layer; // 0, 1 or 2: the channel of slice z0
    vec4 t = texture(volumeTex, vec3(p.xy, layer));
    float below = k < 0.5 ? t.r : (k < 1.5 ? t.g : t.b);
    float above = k < 0.5 ? t.g : (k < 1.5 ? t.b : t.a);
    return mix(below, above, z - z0);
#else
    return texture(volumeTex, p).r;
#endif
}

// The volume's size in voxels (macro cells: ray.glsl's skipEmpty).
vec3 volumeSize(float slices) {
#if SC_PACKED_VOLUME
    return vec3(textureSize(volumeTex, 0).xy, slices);
#else
    return vec3(textureSize(volumeTex, 0));
#endif
}

#endif
