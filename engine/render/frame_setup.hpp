// Builds the per-frame uniforms (shaders/frame.h) from the rig, the volume and its pose.
#pragma once
#include "render/clipping.hpp"
#include "render/framing.hpp"
#include "render/shading.hpp"
#include "shaders/frame.h"
#include "shaders/mesh.h"
#include "stereo/rig.hpp"
#include "volume/volume.hpp"
#include <glm/mat4x4.hpp>
#include <optional>

namespace sc::render {

struct FrameOptions {
    double angleDeg = 0.0;            // rotation of the volume about the y axis
    double pitchDeg = 0.0;            // then about the x axis (the preview's vertical drag)
    glm::vec3 background{0.0f};       // composited behind the volume
    double stepFactor = 1.0;          // step = stepFactor * (half the smallest voxel extent)
    double terminationOpacity = 0.99; // early ray termination threshold
    std::optional<glm::dvec2> window; // level, width in data units; nothing: the whole value range
    // Leap over macro cells the transfer function makes transparent. Off by default: the figures in
    // docs/results.md were measured without it, and the layers pass gains less from it than the
    // plain cast (docs/notes.md §10).
    bool skipEmpty = false;
    ShadingOptions shading;
    // Framing by content (render/framing.hpp): this box of the volume, not the whole, is posed at the
    // rig's distance, its bounding sphere filling kContentViewShare of the view (never more than the
    // rig's radius), and rays sample only inside it. Nothing: the whole volume fills the rig's sphere.
    std::optional<TextureBox> content;
    ClipOptions clip;      // cuts in the volume's physical frame (render/clipping.hpp)
    bool surfaces = false; // meshes are drawn: rays stop at them (render/surfaces.hpp)
};

struct FrameSetup {
    shader::FrameUniforms uniforms{};
    shader::ShadingUniforms shading{};
    shader::MeshUniforms mesh{};       // the surface pass's view of this pose (both eyes)
    CastVariant variant;               // which pipeline variant casts this frame (shading model, skipping)
    stereo::ReprojectionWindow window; // for this pose (depths of the rotated box)
    glm::dmat4 textureToHead{1.0};     // volume texture space -> head space (metres)
    double stepMetres = 0.0;
    // Upper bound on the samples any ray of this frame takes (guard-band rays included): the depth
    // range over the smallest depth step. llvmpipe's loop limit is checked against it (renderer).
    std::uint32_t maxSamplesPerRay = 0;
    // Per eye, the pixels [x0, x1) x [y0, y1) whose rays can meet the sampled box: its projection
    // widened by two pixels; every row and column with surfaces or where the box reaches towards the
    // eye (eyeRects). Columns may pass the image's sides (the left eye's guard-band rays), up to
    // +-2^24 for "all". The casts and the composite run these only (renderer); the rest is cleared.
    glm::ivec4 eyeRects[2]{glm::ivec4(-(1 << 24), 0, 1 << 24, 1 << 24),
                           glm::ivec4(-(1 << 24), 0, 1 << 24, 1 << 24)};
};

// Metres per physical unit so the volume's bounding sphere has the rig's radius.
double volumeScale(const Volume& volume, double radius);

// Radius in metres of a framed content's bounding sphere (FrameOptions::content) for this rig.
double contentRadius(const stereo::StereoRig& rig);

FrameSetup makeFrame(const stereo::StereoRig& rig, const Volume& volume, const FrameOptions& options);

} // namespace sc::render
