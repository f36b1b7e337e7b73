// The live side-by-side stereo view: a GLFW window with a Vulkan swapchain twice the per-eye width,
// each frame rendered in the chosen mode and blitted into the swapchain image (no CPU round trip).
#pragma once
#include "render/renderer.hpp"
#include "render/scene_source.hpp"
#include <filesystem>

namespace sc::present {

struct PreviewOptions {
    VolumeSource volume;
    std::string tf;
    std::optional<glm::dvec2> window; // display window (level, width); else the TF's or the file's
    std::uint32_t maxDim = 0;         // downsample larger volumes (0: never)
    std::string hmd = "vive";
    render::Mode mode = render::kDefaultMode;
    render::Improvements improvements;   // fused mode's switches (keys R, P, X toggle them)
    std::optional<std::uint32_t> layers; // nullopt: the estimate
    render::ShadingOptions shading;
    render::ClipOptions clip; // cuts; keys C (toggle), [ ] (move the last plane), middle drag (tilt)
    std::vector<std::filesystem::path> meshes; // glTF surfaces (key G shows and hides them)
    mesh::Units meshUnits = mesh::Units::Metres;
    bool shadingGiven = false; // --shading: else the first look's (Phong for CT and MR)
    double scale = 1.0;        // eye images at scale x the profile's size, upscaled by the blit
    std::string present = "fifo";
    std::uint32_t frames = 0;         // 0: until the window closes
    std::filesystem::path screenshot; // with frames: the last presented image as PNG
    bool resizeTest = false;          // resize the window during the run (tests)
    std::string keys;                 // tests: press these keys, one per frame from frame 1 ('=' '-' letters)
    bool autoRotate = true;
    bool hud = false;               // start with the control panel shown (key H toggles it)
    std::optional<double> hudDepth; // the panel's eye-space depth in metres; else just in front of the volume
    std::optional<double> targetMs; // the governor's target frame time (0: off); else the device's default
    std::filesystem::path frameLog; // CSV: one line per frame (GPU and wall time, scale, step factor)
    std::string device;
    bool validation = false;
};

// Returns the number of validation messages seen (0 when validation is off).
std::uint32_t runPreview(const PreviewOptions& options);

// The governor's default target: one refresh of the profile (11.1 ms at 90 Hz) on a GPU; off on a
// CPU device (lavapipe), whose frame times belong to the host, not to a display.
double defaultTargetMs(vk::PhysicalDeviceType type, double refreshHz);

} // namespace sc::present
