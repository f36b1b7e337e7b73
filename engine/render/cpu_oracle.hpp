// The CPU oracle: a plain C++ evaluation of the same emission-absorption integral as raycast.comp
// (same sample positions, exact trilinear interpolation, the same TF table with linear lookup, the
// same opacity correction and early termination). Tests compare GPU images against it.
#pragma once
#include "core/image.hpp"
#include "mesh/mesh.hpp"
#include "render/frame_setup.hpp"
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"
#include <span>

namespace sc::render {

// Ray casts one eye (0 left, 1 right) of `frame` on the CPU, shading included; rows are spread over
// `threads` threads.
ImageRGBA castEyeCpu(const FrameSetup& frame, int eye, const Volume& volume, const TransferFunction& tf,
                     unsigned threads = 0);

// The same with meshes (frames with FrameOptions::surfaces): each ray is intersected with every
// triangle (brute force, Moeller-Trumbore in eye space), stops at the nearest hit that MASK and the
// mesh cuts keep, and composites over its lit colour (mesh.h litSurface; textures sampled bilinearly).
ImageRGBA castEyeCpu(const FrameSetup& frame, int eye, const Volume& volume, const TransferFunction& tf,
                     std::span<const mesh::Mesh> meshes, unsigned threads = 0);

} // namespace sc::render
