// The volume texture and its one fetch, shared by the ray casts. The including shader defines
// SC_VOLUME_BINDING and SC_VOLUME_CUBES_BINDING; SC_PACKED_VOLUME (a pipeline variant,
// shader::Variant::volume: 0 a 3D texture, 1 and 2 8- and 16-bit voxel cubes) picks the layout.
//
// On a CPU device the volume is packed (render::packVoxelCubes): a 2D array whose texel
// (8x + z % 8, y, z / 8) holds the cube of voxels from (x, y, z) to (x + 1, y + 1, z + 1), clamped to
// the volume. One image load brings a sample's eight corners, and the trilinear weights are applied
// here in float. Three things made llvmpipe's fetches slow (notes-3 §43):
// - its images are linear, so a ray's step in z went to another slice, another line and page; here
//   eight slices of a voxel share a 64-byte line (of 8-bit cubes; two of 16-bit ones);
// - a texel fetch's address takes the mip level's offsets and strides lane by lane (24 scalar loads,
//   though the level is 0), an image load's the strides once for the vector;
// - it loads 32-bit texels with vpgatherdd, which costs 22 cycles at a time on Intel hosts whose
//   microcode mitigates Gather Data Sampling; a 64- or 128-bit texel a scalar load per lane.
// An 8-bit R8 3D texture is also filtered in 8 bits (docs/notes-2.md §37-38). On a GPU the sampler
// filters a 3D texture in hardware.
#ifndef SC_VOLUME_GLSL
#define SC_VOLUME_GLSL
#ifndef SC_PACKED_VOLUME
#define SC_PACKED_VOLUME 0
#endif

// Every layout declares both bindings, so that a program's bindings do not depend on it; the one a
// variant does not read holds a one-texel stand-in (render::VolumeScene::volumeCubes).
layout(binding = SC_VOLUME_BINDING) uniform sampler3D volumeTex;
#if SC_PACKED_VOLUME == 2
layout(binding = SC_VOLUME_CUBES_BINDING, rgba32ui) uniform readonly uimage2DArray volumeCubes;
#else
layout(binding = SC_VOLUME_CUBES_BINDING, rg32ui) uniform readonly uimage2DArray volumeCubes;
#endif

// The volume's size in voxels (volumeValue below, ray.glsl's macro cells).
vec3 volumeSize(float slices) {
#if SC_PACKED_VOLUME
    return vec3(imageSize(volumeCubes).x >> SC_CUBE_RUN_SHIFT, imageSize(volumeCubes).y, slices);
#else
    return vec3(textureSize(volumeTex, 0));
#endif
}

// The normalised value at texture-space p, filtered trilinearly, clamped to the edge as the sampler
// clamps. `slices`: the volume's depth in voxels (frame.classifyMap.z, carried by the Ray).
float volumeValue(vec3 p, float slices) {
#if SC_PACKED_VOLUME
    // In voxels, clamped as clamp-to-edge filters: within half a voxel of a face both corners of that
    // axis are the face's voxel (the texels' x + 1, y + 1 and z + 1 are clamped). The index is
    // clamped again as an integer: a NaN position may pass the float clamp, and an image load out of
    // bounds is undefined.
    ivec3 n = ivec3(volumeSize(slices));
    vec3 v = clamp(p * vec3(n) - 0.5, vec3(0.0), vec3(n - 1));
    vec3 v0 = floor(v);
    vec3 f = v - v0;
    ivec3 i0 = clamp(ivec3(v0), ivec3(0), n - 1);
    const int run = 1 << SC_CUBE_RUN_SHIFT;
    ivec3 texel = ivec3((i0.x << SC_CUBE_RUN_SHIFT) | (i0.z & (run - 1)), i0.y, i0.z >> SC_CUBE_RUN_SHIFT);
#if SC_PACKED_VOLUME == 1
    uvec2 cube = imageLoad(volumeCubes, texel).xy;
    // As an RGBA8 UNORM texel converts: the byte as a float times the float nearest 1/255.
    const uvec4 shifts = uvec4(0u, 8u, 16u, 24u);
    vec4 below = vec4((uvec4(cube.x) >> shifts) & 0xFFu) * (1.0 / 255.0);
    vec4 above = vec4((uvec4(cube.y) >> shifts) & 0xFFu) * (1.0 / 255.0);
    vec4 xz = mix(below, above, f.y); // (x, z), (x + 1, z), (x, z + 1), (x + 1, z + 1)
    vec2 z = mix(xz.xz, xz.yw, f.x);
    return mix(z.x, z.y, f.z);
#else
    // The 3D texture's filter step by step (R16 UNORM as a float times the float nearest 1/65535,
    // then x, y and z, each a + w (b - a) in one rounding): the head CT's images differ from the 3D
    // texture's in 6 of 262144 pixels, by 1/2048.
    uvec4 cube = imageLoad(volumeCubes, texel);
    vec4 low = vec4(cube & 0xFFFFu) * (1.0 / 65535.0);  // x at (y, z), (y, z + 1), (y + 1, z), (y + 1, z + 1)
    vec4 high = vec4(cube >> 16u) * (1.0 / 65535.0);    // x + 1 at the same
    vec4 x = fma(vec4(f.x), high - low, low);
    vec2 y = fma(vec2(f.y), x.zw - x.xy, x.xy);          // at z, z + 1
    return fma(f.z, y.y - y.x, y.x);
#endif
#else
    return texture(volumeTex, p).r;
#endif
}

#endif
