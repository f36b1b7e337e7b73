// One entry point for every volume source: a built-in name or a file.
#pragma once
#include "volume/volume.hpp"
#include <functional>
#include <optional>

namespace sc {

struct VolumeSource {
    std::string spec = "phantom";                           // built-in name or file path
    std::optional<std::string> dims;                        // raw: "XxYxZ" (else taken from the file name)
    std::optional<std::string> type;                        // raw: u8|u16|i16|f32
    std::optional<glm::vec3> spacing;                       // raw: voxel extent
    std::uint32_t builtinSize = 0;                          // built-ins: grid size (0: default)
    std::function<void(std::size_t, std::size_t)> progress; // long loads (DICOM series): done, total
};

Volume loadVolume(const VolumeSource& source);

} // namespace sc
