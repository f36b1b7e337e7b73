// Image files: 8-bit PNG (stb_image_write) and RGBA half EXR (OpenEXR), plus a multi-part EXR of
// the layer array for inspection.
#pragma once
#include "core/image.hpp"
#include "io/output_batch.hpp"
#include <filesystem>
#include <string>
#include <vector>

namespace sc::io {

// RGB of the image, clamped to [0,1] and rounded to 8 bits.
std::string encodePng(const ImageRGBA& image);
// Written atomically (io/output_batch.hpp): the old file stays until the new one is complete.
void writePng(const std::filesystem::path& path, const ImageRGBA& image);
// Staged into a batch, which replaces all its files at commit().
void addPng(OutputBatch& batch, const std::filesystem::path& path, const ImageRGBA& image);
void addExr(OutputBatch& batch, const std::filesystem::path& path, const ImageRGBA& image);
// One part per image, named "layer00", "layer01", ...
void addMultiPartExr(OutputBatch& batch, const std::filesystem::path& path,
                     const std::vector<ImageRGBA>& images);
// Two images side by side (2W x H).
ImageRGBA sideBySide(const ImageRGBA& left, const ImageRGBA& right);
// Reads a PNG back (tests); RGB in [0,1], alpha 1.
ImageRGBA readPng(const std::filesystem::path& path);

} // namespace sc::io
