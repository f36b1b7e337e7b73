// The volume texture and its one fetch, shared by the ray casts. The including shader defines
// SC_VOLUME_BINDING; SC_PACKED_VOLUME (a pipeline variant, shader::Variant::packed) picks the layout.
//
// On a CPU device an 8-bit volume is packed (render::packVoxelQuads): an RGBA8 2D array of one layer
// per slice whose texel (x, y, z) holds the voxels (x, y, z), (x + 1, y, z), (x, y, z + 1) and
// (x + 1, y, z + 1), clamped to the volume. Two texel fetches, at y and y + 1, bring a sample's eight
// corners, and the trilinear weights are applied here in float. llvmpipe loads such 32-bit texels
// with one vpgatherdd per fetch, where it loads the eight corners of an R8 3D texture byte by byte
// and filters them in 8 bits (docs/notes-2.md §37-38). 16-bit volumes, and every volume on a GPU,
// whose samplers filter a 3D texture in hardware, stay a 3D texture: packed as RG16 pairs, llvmpipe
// fetched the head CT 1.8x more slowly.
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
    // In voxels, clamped as clamp-to-edge filters: within half a voxel of a face both corners of that
    // axis are the face's voxel (the texels' x + 1 and z + 1 are clamped, y + 1 here). The index is
    // clamped again as an integer: a NaN position may pass the float clamp, and a texel fetch out of
    // bounds is undefined.
    ivec3 n = ivec3(textureSize(volumeTex, 0).xy, int(slices));
    vec3 v = clamp(p * vec3(n) - 0.5, vec3(0.0), vec3(n - 1));
    vec3 v0 = floor(v);
    vec3 f = v - v0;
    ivec3 i0 = clamp(ivec3(v0), ivec3(0), n - 1);
    vec4 below = texelFetch(volumeTex, i0, 0);
    vec4 above = texelFetch(volumeTex, ivec3(i0.x, min(i0.y + 1, n.y - 1), i0.z), 0);
    vec4 xz = mix(below, above, f.y); // (x, z), (x + 1, z), (x, z + 1), (x + 1, z + 1)
    vec2 z = mix(xz.xz, xz.yw, f.x);
    return mix(z.x, z.y, f.z);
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
