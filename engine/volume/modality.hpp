// What kind of scan a volume is, from what its file says and, failing that, from its values: the
// first look (render/scene_source.cpp) picks a preset, window and shading from it.
#pragma once
#include "volume/volume.hpp"
#include <glm/vec2.hpp>
#include <optional>
#include <string>

namespace sc {

enum class Modality { Unknown, CT, MR };
const char* modalityName(Modality m); // "CT", "MR", "unknown"

struct ModalityGuess {
    Modality modality = Modality::Unknown;
    std::string reason; // what decided it, for the log and summary.json
};

// In order: the file's own statement (Volume::modalityHint: DICOM Modality tag, a Hounsfield rescale,
// MetaImage Modality), values spanning CT's Hounsfield range (air near -1000 HU and bone above
// +300 HU), a NIfTI file (the neuroimaging format: MR unless its values are CT's), an MR sequence
// named in an NRRD's content field or the file name (mr, mri, flair, t1, t2, ...); else unknown.
ModalityGuess detectModality(const Volume& volume);

// The display window (level, width in data units) spanning the lo..hi quantiles of the voxels above
// the data's minimum (the background an MR leaves black); nothing when too few voxels are above it.
std::optional<glm::dvec2> quantileWindow(const Volume& volume, double lo, double hi);

} // namespace sc
