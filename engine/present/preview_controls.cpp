// The preview's controls: keys, the panel's edits, the right-drag window/level, the governor's
// choices and the cut plane (present/preview_impl.hpp).
#include "present/preview_impl.hpp"
#include <cctype>
#include <cmath>
#include <cstdio>

namespace sc::present::detail {
namespace {

// The panel's mode list, in its order (hud_panel.cpp names them).
constexpr render::Mode kPanelModes[] = {render::Mode::Hybrid, render::Mode::Layers, render::Mode::Fused,
                                        render::Mode::TwoPass};

std::size_t modeIndex(render::Mode m) {
    return std::size_t(std::find(std::begin(kPanelModes), std::end(kPanelModes), m) -
                       std::begin(kPanelModes));
}

} // namespace

int keyForChar(char c) {
    if (c == '=' || c == '+') return GLFW_KEY_EQUAL;
    if (c == '!') return GLFW_KEY_F12;     // --keys: the screenshot key
    if (c == '.') return GLFW_KEY_UNKNOWN; // --keys: no key this frame
    if (c == '-') return GLFW_KEY_MINUS;
    if (c == ' ') return GLFW_KEY_SPACE;
    if (c == '[') return GLFW_KEY_LEFT_BRACKET;
    if (c == ']') return GLFW_KEY_RIGHT_BRACKET;
    if (std::isalpha(static_cast<unsigned char>(c)))
        return GLFW_KEY_A + (std::toupper(static_cast<unsigned char>(c)) - 'A');
    inputError(std::string("--keys: no key for '") + c + "'");
}

bool Preview::handleKeys() {
    bool rebuild = false;
    for (int key : input_.keys) {
        switch (key) {
        case GLFW_KEY_ESCAPE:
        case GLFW_KEY_Q:
            glfwSetWindowShouldClose(window_, GLFW_TRUE);
            break;
        case GLFW_KEY_SPACE:
            view_.autoRotate = !view_.autoRotate;
            break;
        case GLFW_KEY_M: // hybrid -> layers -> fused -> two-pass -> hybrid, the panel's order
            view_.mode = kPanelModes[(modeIndex(view_.mode) + 1) % std::size(kPanelModes)];
            break;
        case GLFW_KEY_G:
            showMeshes_ = !showMeshes_;
            std::fprintf(stderr, "stereocast-preview: surfaces %s\n",
                         showMeshes_ && surfaces_ ? "shown" : "hidden");
            break;
        case GLFW_KEY_R:
            improvements_.stereoErt = !improvements_.stereoErt;
            break;
        case GLFW_KEY_P:
            improvements_.pathCorrection = !improvements_.pathCorrection;
            break;
        case GLFW_KEY_X:
            improvements_.subpixel = !improvements_.subpixel;
            break;
        case GLFW_KEY_S:
            view_.shadingIndex = (view_.shadingIndex + 1) % std::size(kShadings);
            shading_ = kShadings[view_.shadingIndex];
            break;
        case GLFW_KEY_T:
            selectTf((view_.tfIndex + 1) % tfs_.size());
            break;
        case GLFW_KEY_H:
            view_.hud = !view_.hud, placementPrinted_ = false;
            std::fprintf(stderr, "stereocast-preview: panel %s\n", view_.hud ? "shown" : "hidden");
            break;
        case GLFW_KEY_F12:
            shotRequested_ = true;
            break;
        case GLFW_KEY_E:
            view_.swapEyes = !view_.swapEyes;
            break;
        case GLFW_KEY_C:
            toggleCut();
            break;
        case GLFW_KEY_LEFT_BRACKET:
        case GLFW_KEY_RIGHT_BRACKET:
            moveCut(key == GLFW_KEY_RIGHT_BRACKET ? 1.0 : -1.0);
            break;
        case GLFW_KEY_L:
            view_.manualLayers = !view_.manualLayers, rebuild = true;
            break;
        case GLFW_KEY_EQUAL:
        case GLFW_KEY_KP_ADD:
            view_.manualLayers = true, view_.layers = std::min(2048u, view_.layers + 1), rebuild = true;
            break;
        case GLFW_KEY_MINUS:
        case GLFW_KEY_KP_SUBTRACT:
            view_.manualLayers = true, view_.layers = std::max(2u, view_.layers - 1), rebuild = true;
            break;
        default:
            break;
        }
    }
    input_.keys.clear();
    return rebuild;
}

// A preset (key T, the panel): its window replaces the dragged one, and the view reframes to it.
void Preview::selectTf(std::size_t index) {
    view_.tfIndex = index;
    panel_.dragging = -1; // a point held in the editor belonged to the old points
    SC_VK(ctx_.device().waitIdle());
    loaded_.tf = TransferFunction::load(tfs_[view_.tfIndex]);
    scene_.setTransferFunction(loaded_.tf);
    view_.window = render::chooseWindow(o_.window, loaded_.tf, loaded_.volume);
    reframe();
}

// Right drag: each pixel right widens the window by 0.5% (e^(1/200)), each pixel up raises the
// level by 0.25% of the width. Without a window the drag starts from the whole value range.
void Preview::applyWindowDrag() {
    if (input_.wlX == 0 && input_.wlY == 0) return;
    glm::dvec2 w = view_.window.value_or(glm::dvec2(0.5 * (loaded_.volume.valueMin + loaded_.volume.valueMax),
                                                    loaded_.volume.valueMax - loaded_.volume.valueMin));
    w.x -= input_.wlY * 0.0025 * w.y;
    // The width stays within 10^-4 .. 100 times the value range: an endless drag cannot reach 0 or
    // infinity.
    double range = std::max(1e-12, loaded_.volume.valueMax - loaded_.volume.valueMin);
    w.y = std::clamp(w.y * std::exp(input_.wlX / 200.0), 1e-4 * range, 100.0 * range);
    w.x = std::clamp(w.x, loaded_.volume.valueMin - 100.0 * range, loaded_.volume.valueMax + 100.0 * range);
    view_.window = w;
    input_.wlX = input_.wlY = 0;
    moving_ = true;
}

void Preview::placeHud() {
    vk::Extent2D ext = swapchain_->extent();
    double depth = o_.hudDepth.value_or(defaultPanelDepth(*rig_, content_.has_value()));
    hud_->place(
        placePanel(*rig_, {double(ext.width / 2), double(ext.height)}, glm::dvec2(hud_->panelSize()), depth));
}

// Window coordinates (GLFW's cursor) -> swapchain pixels, which differ on scaled displays.
glm::dvec2 Preview::toFramebuffer(glm::dvec2 p) const {
    int w = 0, h = 0;
    glfwGetWindowSize(window_, &w, &h);
    vk::Extent2D ext = swapchain_->extent();
    return w > 0 && h > 0 ? p * glm::dvec2(double(ext.width) / w, double(ext.height) / h) : p;
}

bool Preview::drawHud(double dt) {
    placeHud();
    // Buttons: one queued press or release of each per frame (ImGui must see both), at the position
    // where it happened; without one, the pointer's position now.
    glm::dvec2 pointer(input_.lastX, input_.lastY);
    bool placed = false;
    for (int b = 0; b < 2; ++b) {
        auto it = std::find_if(input_.panelEvents.begin(), input_.panelEvents.end(),
                               [b](const auto& e) { return e.button == b; });
        if (it == input_.panelEvents.end()) continue;
        panelButtons_[b] = it->down;
        if (!placed) pointer = {it->x, it->y}, placed = true;
        input_.panelEvents.erase(it);
    }
    bool held[2] = {panelButtons_[0], panelButtons_[1]};
    glm::dvec2 local{-1e6};
    if (!hud_->toPanel(toFramebuffer(pointer), double(swapchain_->extent().width / 2), local) && !held[0] &&
        !held[1])
        local = glm::dvec2(-1e6);
    hud_->mouse(local, held[0], held[1], input_.panelWheel, dt);
    input_.panelWheel = 0;
    PanelState& p = panel_;
    p.mode = int(modeIndex(view_.mode));
    p.stereoErt = improvements_.stereoErt, p.subpixel = improvements_.subpixel;
    p.pathCorrection = improvements_.pathCorrection, p.swapEyes = view_.swapEyes;
    p.autoRotate = view_.autoRotate;
    p.shading = int(view_.shadingIndex);
    if (p.modeNames.empty()) { // fixed lists: filled once
        for (render::Mode m : kPanelModes)
            p.modeNames.push_back(render::modeName(m));
        for (const auto& k : kShadings)
            p.shadingNames.push_back(render::shadingModelName(k.model));
        p.tfNames = tfs_;
    }
    p.tf = int(view_.tfIndex), p.points = loaded_.tf.points(), p.window = view_.window;
    p.manualLayers = view_.manualLayers, p.layers = int(view_.layers);
    p.hasSurfaces = surfaces_.has_value(), p.showSurfaces = showMeshes_;
    p.hasCuts = !clip_.planes.empty() || clip_.box.has_value(), p.cutsOn = clip_.enabled;
    p.cutOffset = float(view_.cutOffset);
    p.cutRange = float(volumeDiagonal());
    p.histogram = &histogram_;
    const Times& t = times_;
    p.times.push_back({float(shownFrameMs()), float(t.cast), float(t.composite), float(t.recast)});
    if (p.times.size() > 120) p.times.pop_front();
    p.v = t.speedup();
    p.dssim = t.dssim.value_or(-1), p.holes25 = t.holes25.value_or(-1);
    p.l = rig_->layers(), p.h = rig_->nearPlane(), p.depth = hud_->placement().depth;
    p.device = ctx_.deviceName();
    p.fps = t.fps;
    p.recastShare = view_.mode == render::Mode::Hybrid ? recastShare() : -1.0;
    p.fusedSharedBytes = view_.mode == render::Mode::Fused ? renderer_->fusedSharedBytes() : 0;
    p.governor = governor_.describe();
    p.eyeSize = std::to_string(eyeW_) + "x" + std::to_string(eyeH_);
    hud_->newFrame(dt);
    PanelChanges c = drawPanel(p, panelLayout_);
    hud_->endFrame();
    if (!placementPrinted_) {
        const PanelPlacement& pl = hud_->placement();
        std::fprintf(
            stderr,
            "stereocast-preview: panel at depth %.3f m, %gx%g px: left half (%g, %g), right half (%g, "
            "%g), disparity %g px; TF editor at (%g, %g) %gx%g in the panel\n",
            pl.depth, pl.size.x, pl.size.y, pl.leftOrigin.x, pl.leftOrigin.y, pl.rightOrigin.x,
            pl.rightOrigin.y, pl.disparity(), panelLayout_.editorOrigin.x, panelLayout_.editorOrigin.y,
            panelLayout_.editorSize.x, panelLayout_.editorSize.y);
        placementPrinted_ = true;
    }
    if (held[0] || held[1]) moving_ = true;
    return applyPanel(c);
}

bool Preview::applyPanel(const PanelChanges& c) {
    const PanelState& p = panel_;
    if (c.mode) view_.mode = kPanelModes[std::clamp(p.mode, 0, 3)];
    improvements_.stereoErt = p.stereoErt, improvements_.subpixel = p.subpixel;
    improvements_.pathCorrection = p.pathCorrection;
    view_.swapEyes = p.swapEyes, view_.autoRotate = p.autoRotate;
    if (c.shading) view_.shadingIndex = std::size_t(p.shading), shading_ = kShadings[view_.shadingIndex];
    if (c.tfPreset)
        selectTf(std::size_t(p.tf));
    else if (c.tfPoints) {
        SC_VK(ctx_.device().waitIdle());
        std::string name = loaded_.tf.name();
        if (name.find(" (edited)") == std::string::npos) name += " (edited)";
        loaded_.tf = TransferFunction::fromPoints(name, p.points, loaded_.tf.window());
        scene_.setTransferFunction(loaded_.tf);
    }
    if (c.window) view_.window = p.window;
    if (c.surfaces) showMeshes_ = p.showSurfaces;
    if (c.cuts) clip_.enabled = p.cutsOn, view_.cutOffset = p.cutOffset;
    bool any = c.mode || c.improvements || c.shading || c.tfPreset || c.tfPoints || c.window || c.layers ||
               c.surfaces || c.cuts;
    if (any) moving_ = true;
    if (!c.layers) return false;
    view_.manualLayers = p.manualLayers;
    if (p.manualLayers) view_.layers = std::uint32_t(std::clamp(p.layers, 2, 2048));
    return true;
}

// Eyes at `scale` x the profile's size, at least 16 pixels a side.
void Preview::setEyeSize(double scale) {
    eyeW_ = std::max(16u, std::uint32_t(std::lround(scale * profile_.width)));
    eyeH_ = std::max(16u, std::uint32_t(std::lround(scale * profile_.height)));
}

// The GPU time of the frame last shown: the stereo frame, or both eyes of a two-pass one.
double Preview::shownFrameMs() const {
    return times_.stereo > 0 && pendingMode_ != render::Mode::TwoPass ? times_.stereo
                                                                      : times_.left + times_.right;
}

// After the last frame's times are in: the governor's next quality. A new scale rebuilds the targets.
bool Preview::govern() {
    if (!governor_.enabled()) return false;
    double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    Quality q = governor_.update(shownFrameMs(), pendingQuality_, pendingMoving_, now);
    bool rescale = q.scale != rendered_.scale;
    rendered_ = q;
    if (!rescale) return false;
    setEyeSize(q.scale);
    return true;
}

void Preview::logFrame() {
    if (!frameLog_.is_open()) return;
    double ms = shownFrameMs();
    char line[160];
    std::snprintf(line, sizeof line, "%u,%.3f,%.3f,%.4f,%.2f,%d,%d\n", pendingFrame_, ms, lastWallMs_,
                  pendingQuality_.scale, pendingQuality_.stepFactor, pendingMoving_ ? 1 : 0,
                  governor_.still() ? 1 : 0);
    frameLog_ << line;
    if (!frameLog_) inputError("--frame-log: cannot write " + o_.frameLog.string());
}

std::filesystem::path Preview::nextShotPath() {
    ++shots_;
    std::filesystem::path base =
        o_.screenshot.empty() ? std::filesystem::path("stereocast-preview.png") : o_.screenshot;
    return base.parent_path() / (base.stem().string() + "-" + std::to_string(shots_) + ".png");
}

// C: cuts off and on. With no cut given, the first press adds a plane through the volume's centre,
// across its slice axis (k), that keeps the higher half: at the start view of a volume without an
// orientation, the far half, so the inside opens.
void Preview::toggleCut() {
    if (!clip_.box && clip_.planes.empty()) {
        glm::dmat4 m = textureToPhysical(loaded_.volume);
        glm::dvec3 centre(m * glm::dvec4(0.5, 0.5, 0.5, 1.0)), forward = glm::normalize(glm::dvec3(m[2]));
        clip_.planes.push_back(glm::dvec4(forward, -glm::dot(forward, centre)));
        clip_.enabled = true;
    } else {
        clip_.enabled = !clip_.enabled;
    }
    std::fprintf(stderr, "stereocast-preview: cuts %s\n", clip_.enabled ? "on" : "off");
}

double Preview::volumeDiagonal() const {
    glm::dmat4 m = textureToPhysical(loaded_.volume);
    return glm::length(glm::dvec3(m * glm::dvec4(1, 1, 1, 1)) - glm::dvec3(m * glm::dvec4(0, 0, 0, 1)));
}

// [ and ]: the active plane moves by 2% of the volume's diagonal along its normal.
void Preview::moveCut(double steps) {
    if (clip_.planes.empty()) return;
    view_.cutOffset += 0.02 * volumeDiagonal() * steps;
    std::fprintf(stderr, "stereocast-preview: cut plane moved to %.1f along its normal\n", view_.cutOffset);
}

render::ClipOptions Preview::currentClip() const {
    render::ClipOptions clip = clip_;
    if (!clip.planes.empty())
        clip.planes.back() = render::movedPlane(clip.planes.back(), view_.cutOffset, view_.cutTilt);
    return clip;
}

} // namespace sc::present::detail
