// Image files: 8-bit PNG (stb_image_write) and RGBA half EXR (OpenEXR), plus a multi-part EXR of
// the layer array for inspection.
#pragma once
#include "core/image.hpp"
#include <filesystem>
#include <string>
#include <vector>

namespace sc::io {

// RGB of the image, clamped to [0,1] and rounded to 8 bits.
void writePng(const std::filesystem::path& path, const ImageRGBA& image);
void writeExr(const std::filesystem::path& path, const ImageRGBA& image);
// One part per image, named "layer00", "layer01", ...
void writeMultiPartExr(const std::filesystem::path& path, const std::vector<ImageRGBA>& images);
// Two images side by side (2W x H).
ImageRGBA sideBySide(const ImageRGBA& left, const ImageRGBA& right);
// Reads a PNG back (tests); RGB in [0,1], alpha 1.
ImageRGBA readPng(const std::filesystem::path& path);

} // namespace sc::io
