// What a renderer samples, with the lifetime of the loaded volume: the volume texture, the transfer
// function table, the macro-cell occupancy for empty-space skipping and the samplers. Uploaded once;
// a new TF or window re-uploads only the table or the occupancy. Renderers of any size, layer count
// or mode share one scene (StereoTargets reference it).
#pragma once
#include "render/cells.hpp"
#include "shaders/spirv.hpp"
#include "vk/resources.hpp"
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"
#include <optional>
#include <span>

namespace sc::render {

class VolumeScene {
  public:
    // Checks the device's formats and 3D image limit for this volume, then uploads it: packed
    // (packVoxelCubes) on a CPU device where the array fits the device's layers, sides, largest
    // allocation and half of its largest heap, else as a 3D texture.
    VolumeScene(const gpu::Context& ctx, const Volume& volume, const TransferFunction& tf);
    VolumeScene(const VolumeScene&) = delete;
    VolumeScene& operator=(const VolumeScene&) = delete;

    // The caller makes sure no frame that samples the table is in flight.
    void setTransferFunction(const TransferFunction& tf);
    // Re-classifies the macro cells for the TF seen through `classifyMap` unless already done.
    void prepareCells(glm::vec2 classifyMap);

    // The casts' two volume bindings (shaders/volume.glsl): the 3D texture they sample and the
    // array of voxel cubes they load. The one the volume is not in holds a one-texel stand-in, which
    // the variants of the other layout declare but never read.
    const gpu::Image& volumeTexture() const { return packed() ? standIn_ : volume_; }
    const gpu::Image& volumeCubes() const { return packed() ? volume_ : standIn_; }
    // The volume's layout, a 3D texture or the packed array of voxel cubes (shaders/volume.glsl): the
    // ray casts' pipeline variant (shader::Variant::volume) must match it.
    shader::VolumeLayout volumeLayout() const { return layout_; }
    bool packed() const { return layout_ != shader::VolumeLayout::Texture3D; }
    // The volume's depth in voxels, which frames carry to the shaders (FrameUniforms::classifyMap.z).
    std::uint32_t slices() const { return slices_; }
    const gpu::Image& tfImage() const { return tfImage_; }
    const TransferFunction& transferFunction() const { return tf_; }
    const gpu::Image& cellsImage() const { return cells_; }
    vk::Sampler linear() const { return *linear_; }
    vk::Sampler nearest() const { return *nearest_; }
    const std::string& name() const { return name_; }
    // Uploads of the volume texture so far: 1 for the scene's life (the preview's tests check it).
    std::uint32_t volumeUploads() const { return volumeUploads_; }

  private:
    bool uploadCubes(const Volume& volume);

    const gpu::Context& ctx_;
    std::string name_;
    std::uint32_t slices_ = 0;
    vk::raii::Sampler linear_{nullptr}, nearest_{nullptr};
    gpu::Image volume_, standIn_, tfImage_, cells_;
    CellRanges cellRanges_;
    TransferFunction tf_;
    std::optional<glm::vec2> cellsMap_; // the map the occupancy grid was classified for
    std::uint32_t volumeUploads_ = 0;
    shader::VolumeLayout layout_ = shader::VolumeLayout::Texture3D;
};

// A volume as shaders/volume.glsl's packed layouts sample it: texels (8x + z % 8, y, z / 8) of an
// array of 8w x h x ceil(d / 8) holding the cube of voxels a sample at voxel (x, y, z) interpolates,
// in the order (x, y, z), (x + 1, y, z), (x, y, z + 1), (x + 1, y, z + 1), then the same four at
// y + 1, each coordinate clamped to the volume; the slices past the volume are zero. 8 bytes a texel
// for an 8-bit volume, 16 (little-endian 16-bit values) for a 16-bit one.
void packVoxelCubes(const Volume& volume, std::span<std::byte> out);
// The array layers [firstLayer, firstLayer + layerCount) of the same, each of eight slices.
void packVoxelCubeLayers(const Volume& volume, std::uint32_t firstLayer, std::uint32_t layerCount,
                         std::span<std::byte> out);
// The bytes packVoxelCubes writes for the volume.
std::uint64_t voxelCubesBytes(const Volume& volume);

// Throws a device-limit error naming `what` when the device lacks `need` for format f.
void requireFormat(const gpu::Context& ctx, vk::Format f, vk::FormatFeatureFlags need, const char* what);

} // namespace sc::render
