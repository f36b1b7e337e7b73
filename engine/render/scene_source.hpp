// What render, preview and profiler load before they render: the volume (with progress, downsampled
// to --max-dim), its transfer function (the given one, else the first look's) and the display
// window (the given one, else the TF's, else the file's). The first look: a CT opens with the bone
// preset in Hounsfield units, an MR with the mri preset over its tissue's value range, both lit.
#pragma once
#include "render/shading.hpp"
#include "volume/load.hpp"
#include "volume/modality.hpp"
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

// What the loader chose when the options left it open, and why (printed, and in summary.json).
struct FirstLook {
    ModalityGuess modality;
    bool tfChosen = false;    // the TF is the first look's (no --tf)
    std::string windowSource; // where the display window came from
    bool shade = false;       // Phong suggested: a CT or MR (an explicit --shading wins)
};

struct LoadedScene {
    Volume volume;
    TransferFunction tf;
    std::optional<glm::dvec2> window; // the display window the frames use (nothing: whole range)
    FirstLook look;
};

LoadedScene loadScene(const SceneRequest& request);

// One line: the modality and why, the TF, the window and the shading the scene opens with.
std::string describeFirstLook(const LoadedScene& scene, const ShadingOptions& shading, bool shadingGiven);

// The volume of a job: loaded (with progress for long loads) and downsampled to maxDim.
Volume loadJobVolume(VolumeSource source, std::uint32_t maxDim, bool quiet);

// The display window: the given one, else the TF's (HU presets), else the file's, else none.
std::optional<glm::dvec2> chooseWindow(const std::optional<glm::dvec2>& given, const TransferFunction& tf,
                                       const Volume& volume);

} // namespace sc::render
