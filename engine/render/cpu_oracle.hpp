// The CPU oracle: a plain C++ evaluation of the same emission-absorption integral as raycast.comp
// (same sample positions, exact trilinear interpolation, the same TF table with linear lookup, the
// same opacity correction and early termination). Tests compare GPU images against it.
#pragma once
#include "core/image.hpp"
#include "render/frame_setup.hpp"
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"

namespace sc::render {

// Ray casts one eye (0 left, 1 right) of `frame` on the CPU, shading included; rows are spread over
// `threads` threads.
ImageRGBA castEyeCpu(const FrameSetup& frame, int eye, const Volume& volume, const TransferFunction& tf,
                     unsigned threads = 0);

} // namespace sc::render
