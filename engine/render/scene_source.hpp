// What render, preview and profiler load before they render: the volume (with progress, downsampled
// to --max-dim), its transfer function (the given one or the volume's default) and the display
// window (the given one, else the TF's, else the file's).
#pragma once
#include "volume/load.hpp"
#include "volume/transfer_function.hpp"
#include <glm/vec2.hpp>
#include <optional>
#include <string>

namespace sc::render {

struct SceneRequest {
    VolumeSource volume;
    std::string tf;                   // preset or file; empty: the volume's default
    std::optional<glm::dvec2> window; // level, width in data units
    std::uint32_t maxDim = 0;         // downsample so no side exceeds this (0: never)
    bool quiet = false;               // no load progress
};

struct LoadedScene {
    Volume volume;
    TransferFunction tf;
    std::optional<glm::dvec2> window; // the display window the frames use (nothing: whole range)
};

LoadedScene loadScene(const SceneRequest& request);

// Default transfer function for a volume when none is given.
std::string defaultTransferFunction(const Volume& volume);

// The volume of a job: loaded (with progress for long loads) and downsampled to maxDim.
Volume loadJobVolume(VolumeSource source, std::uint32_t maxDim, bool quiet);

// The display window: the given one, else the TF's (HU presets), else the file's, else none.
std::optional<glm::dvec2> chooseWindow(const std::optional<glm::dvec2>& given, const TransferFunction& tf,
                                       const Volume& volume);

} // namespace sc::render
