// What the control panel shows and edits (present/hud.hpp draws it). The preview owns the state;
// drawPanel changes it in place and says what changed, and the preview applies that (a new TF, a
// rebuild for another L, ...).
#pragma once
#include "volume/transfer_function.hpp"
#include "volume/volume.hpp"
#include <deque>
#include <glm/vec2.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sc::present {

// Counts of the volume's values over its whole range, for the TF editor's backdrop.
struct Histogram {
    double min = 0, max = 1;
    std::vector<double> counts;
};
// Every voxel, or an even sample of at most 16 Mi of them.
Histogram volumeHistogram(const Volume& volume, std::uint32_t bins = 1024);

// One frame's GPU times for the plot (ms).
struct FrameTimes {
    float stereo = 0, cast = 0, composite = 0, recast = 0;
};

struct PanelState {
    // Edited.
    int mode = 0; // index into modeNames
    std::vector<std::string> modeNames;
    bool stereoErt = false, subpixel = false, pathCorrection = false, swapEyes = false, autoRotate = true;
    int shading = 0;
    std::vector<std::string> shadingNames;
    int tf = 0;
    std::vector<std::string> tfNames;
    std::vector<TfPoint> points;      // the TF's control points (value in the window's [0,1])
    std::optional<glm::dvec2> window; // level, width in data units (nothing: the whole range)
    bool manualLayers = false;
    int layers = 32;
    bool hasSurfaces = false, showSurfaces = true;
    bool hasCuts = false, cutsOn = false;
    float cutOffset = 0; // along the last plane's normal, physical units
    float cutRange = 1;  // the slider's half range (the volume's diagonal)
    int dragging = -1;   // the TF editor's held point (-1: none); dropped when the points change
    // Shown.
    const Histogram* histogram = nullptr;
    std::deque<FrameTimes> times; // newest last
    double v = 0, dssim = -1, holes25 = -1;
    std::uint32_t l = 0;
    double h = 0, depth = 0;
    double fps = 0, recastShare = -1;   // recastShare: the hybrid mode's re-cast pixels, else -1
    std::uint32_t fusedSharedBytes = 0; // fused mode's shared memory per workgroup, else 0
    std::string device, governor, eyeSize;
};

struct PanelChanges {
    bool mode = false, improvements = false, shading = false, tfPreset = false, tfPoints = false,
         window = false, layers = false, surfaces = false, cuts = false;
};

// The panel's layout in its own pixels, for tests that drive it with real input.
struct PanelLayout {
    glm::dvec2 editorOrigin{0}, editorSize{0}; // the TF editor's canvas
};

// ImGui calls for one frame (between Hud::newFrame and Hud::endFrame).
PanelChanges drawPanel(PanelState& state, PanelLayout& layout);

// The TF editor's mapping of a control point to canvas pixels and back: value along x, opacity up.
glm::dvec2 editorPoint(const TfPoint& p, glm::dvec2 origin, glm::dvec2 size);

} // namespace sc::present
