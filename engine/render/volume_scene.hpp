// What a renderer samples, with the lifetime of the loaded volume: the volume texture, the transfer
// function table, the macro-cell occupancy for empty-space skipping and the samplers. Uploaded once;
// a new TF or window re-uploads only the table or the occupancy. Renderers of any size, layer count
// or mode share one scene (StereoTargets reference it).
#pragma once
#include "render/cells.hpp"
#include "vk/resources.hpp"
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"
#include <optional>
#include <span>

namespace sc::render {

class VolumeScene {
  public:
    // Checks the device's formats and 3D image limit for this volume, then uploads it: packed
    // (packVoxelQuads) on a CPU device where it is 8-bit and the array fits the device's layers,
    // sides, largest allocation and a quarter of its largest heap, else as a 3D texture.
    VolumeScene(const gpu::Context& ctx, const Volume& volume, const TransferFunction& tf);
    VolumeScene(const VolumeScene&) = delete;
    VolumeScene& operator=(const VolumeScene&) = delete;

    // The caller makes sure no frame that samples the table is in flight.
    void setTransferFunction(const TransferFunction& tf);
    // Re-classifies the macro cells for the TF seen through `classifyMap` unless already done.
    void prepareCells(glm::vec2 classifyMap);

    const gpu::Image& volumeImage() const { return volume_; }
    // Whether volumeImage() is the packed array of voxel quads (shaders/volume.glsl) rather than a
    // 3D texture: the ray casts' pipeline variant (shader::Variant::packed) must match it.
    bool packedVolume() const { return packed_; }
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
    bool uploadQuads(const Volume& volume);

    const gpu::Context& ctx_;
    std::string name_;
    std::uint32_t slices_ = 0;
    vk::raii::Sampler linear_{nullptr}, nearest_{nullptr};
    gpu::Image volume_, tfImage_, cells_;
    CellRanges cellRanges_;
    TransferFunction tf_;
    std::optional<glm::vec2> cellsMap_; // the map the occupancy grid was classified for
    std::uint32_t volumeUploads_ = 0;
    bool packed_ = false;
};

// An 8-bit volume as shaders/volume.glsl's packed layout samples it: RGBA8 texels of width x height
// x depth layers, texel (x, y, z) holding the voxels (x, y, z), (x + 1, y, z), (x, y, z + 1) and
// (x + 1, y, z + 1), each coordinate clamped to the volume, written to `out` (4 bytes per voxel).
void packVoxelQuads(const Volume& volume, std::span<std::byte> out);

// Throws a device-limit error naming `what` when the device lacks `need` for format f.
void requireFormat(const gpu::Context& ctx, vk::Format f, vk::FormatFeatureFlags need, const char* what);

} // namespace sc::render
