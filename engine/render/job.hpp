// The offscreen render job behind stereocast-render: load, set up the rig, render the frames of a
// turn about y in the chosen mode (always with the two-pass reference for V and DSSIM), write images
// and summary.json. Apps only parse options into JobOptions.
#pragma once
#include "mesh/mesh.hpp"
#include "render/renderer.hpp"
#include "render/scene_source.hpp"
#include "stereo/rig.hpp"
#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>

namespace sc::render {

struct JobOptions {
    VolumeSource volume;
    std::string tf; // preset or file; empty: the volume's default
    std::optional<glm::dvec2>
        window;               // level, width in data units; else the TF's, the file's, or the whole range
    std::uint32_t maxDim = 0; // downsample so no side exceeds this (0: never)
    std::string hmd = "vive";
    stereo::RigOptions rig;
    Mode mode = kDefaultMode;
    LayerInit layerInit = LayerInit::Spans;
    Improvements improvements;
    FrameOptions frame;
    bool shadingGiven = false;                 // --shading: else the first look's (Phong for CT and MR)
    std::vector<std::filesystem::path> meshes; // --mesh: glTF files in the volume's physical frame
    mesh::Units meshUnits = mesh::Units::Metres;
    // Frame the TF-visible content rather than the whole box (render/framing.hpp); off when
    // --distance or --radius place the volume exactly, or with --framing box.
    bool frameContent = true;
    std::uint32_t frames = 1;  // frames of a 360 degree turn about y, starting at frame.angleDeg
    std::uint32_t repeat = 1;  // timed repetitions per frame and mode (medians reported)
    bool reference = false;    // write right_reference.* (two-pass right eye)
    bool sequence = false;     // write every frame's side-by-side image
    bool dumpLayers = false;   // write layers.exr (multi-part, one part per layer)
    bool countOverlap = false; // debug counter of overlapping layer writes
    bool explain = false;      // print the rig's parameters and why
    bool writeImages = true;
    std::filesystem::path out = "out";
    std::string device;
    bool validation = false;
    bool quiet = false;
};

// Per-frame record (medians over `repeat`).
struct FrameRecord {
    double angleDeg = 0;
    FrameTimes twoPass, stereo; // stereo: the job's mode
    double dssim = 0;
    double holes25 = 0, holes10 = 0; // shares of the reference's lit pixels off by > 0.25, > 0.1
    std::uint32_t overlappingWrites = 0;
    double meshWallMs = 0; // the surface pass submitted alone (Renderer::surfacePassWallMs), median
};

struct JobResult {
    std::vector<FrameRecord> frames;
    nlohmann::json summary;
    std::filesystem::path summaryPath;
};

JobResult runRenderJob(const JobOptions& options, std::ostream& log);

} // namespace sc::render
