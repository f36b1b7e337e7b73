#include "present/hud_panel.hpp"
#include <algorithm>
#include <cmath>
#include <imgui.h>

namespace sc::present {
namespace {

constexpr float kEditorHeight = 120.0f;
constexpr float kPickRadius = 8.0f;

int nearestPoint(const std::vector<TfPoint>& points, glm::dvec2 mouse, glm::dvec2 origin, glm::dvec2 size) {
    int best = -1;
    double bestDistance = kPickRadius;
    for (std::size_t i = 0; i < points.size(); ++i) {
        double d = glm::length(editorPoint(points[i], origin, size) - mouse);
        if (d <= bestDistance) best = int(i), bestDistance = d;
    }
    return best;
}

// The histogram under the TF, over the current window, log-scaled so that air does not flatten it.
void drawHistogram(ImDrawList* draw, const PanelState& s, glm::dvec2 origin, glm::dvec2 size) {
    if (!s.histogram || s.histogram->counts.empty()) return;
    const Histogram& h = *s.histogram;
    double lo = s.window ? s.window->x - 0.5 * s.window->y : h.min;
    double hi = s.window ? s.window->x + 0.5 * s.window->y : h.max;
    const int columns = std::max(1, int(size.x / 2));
    std::vector<double> bars(std::size_t(columns), 0.0);
    double top = 0;
    for (int c = 0; c < columns; ++c) {
        double v0 = lo + (hi - lo) * c / columns, v1 = lo + (hi - lo) * (c + 1) / columns;
        double span = (h.max - h.min) / double(h.counts.size());
        if (span <= 0) break;
        long b0 = long(std::floor((v0 - h.min) / span)), b1 = long(std::floor((v1 - h.min) / span));
        double sum = 0;
        for (long b = std::max(0L, b0); b <= std::min(long(h.counts.size()) - 1, b1); ++b)
            sum += h.counts[std::size_t(b)];
        bars[std::size_t(c)] = std::log1p(sum);
        top = std::max(top, bars[std::size_t(c)]);
    }
    if (top <= 0) return;
    double w = size.x / columns;
    for (int c = 0; c < columns; ++c) {
        double bar = bars[std::size_t(c)] / top * size.y;
        draw->AddRectFilled(ImVec2(float(origin.x + c * w), float(origin.y + size.y - bar)),
                            ImVec2(float(origin.x + (c + 1) * w), float(origin.y + size.y)),
                            IM_COL32(90, 90, 110, 255));
    }
}

// Drag a point (left), add one (double click), remove one (right click; two always stay).
bool editTf(PanelState& s, PanelLayout& layout) {
    ImGui::TextWrapped("Opacity over value: drag a point; double-click adds one, right-click removes one");
    ImVec2 cursor = ImGui::GetCursorScreenPos();
    glm::dvec2 origin(cursor.x, cursor.y);
    glm::dvec2 size(std::max(64.0f, ImGui::GetContentRegionAvail().x), kEditorHeight);
    layout.editorOrigin = origin - glm::dvec2(ImGui::GetWindowPos().x, ImGui::GetWindowPos().y);
    layout.editorSize = size;
    ImGui::InvisibleButton("tf-editor", ImVec2(float(size.x), float(size.y)),
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddRectFilled(cursor, ImVec2(float(origin.x + size.x), float(origin.y + size.y)),
                        IM_COL32(30, 30, 38, 255));
    drawHistogram(draw, s, origin, size);
    ImVec2 m = ImGui::GetIO().MousePos;
    glm::dvec2 mouse(m.x, m.y);
    int& dragging = s.dragging;
    bool changed = false;
    auto& P = s.points;
    if (ImGui::IsItemClicked(ImGuiMouseButton_Left)) dragging = nearestPoint(P, mouse, origin, size);
    // The points may have been replaced since the press (a preset): a stale index is dropped.
    if (!ImGui::IsItemActive() || dragging >= int(P.size())) dragging = -1;
    if (dragging >= 0 && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
        auto i = std::size_t(dragging);
        float lo = i > 0 ? P[i - 1].value : 0.0f, hi = i + 1 < P.size() ? P[i + 1].value : 1.0f;
        P[i].value = std::clamp(float((mouse.x - origin.x) / size.x), lo, hi);
        P[i].alpha = std::clamp(float(1.0 - (mouse.y - origin.y) / size.y), 0.0f, 1.0f);
        changed = true;
    }
    if (ImGui::IsItemHovered() && ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left) &&
        nearestPoint(P, mouse, origin, size) < 0) {
        float value = std::clamp(float((mouse.x - origin.x) / size.x), 0.0f, 1.0f);
        auto at = std::find_if(P.begin(), P.end(), [&](const TfPoint& p) { return p.value > value; });
        glm::vec3 color = at == P.begin() ? P.front().color
                          : at == P.end() ? P.back().color
                                          : glm::mix((at - 1)->color, at->color, 0.5f);
        P.insert(at,
                 TfPoint{value, color, std::clamp(float(1.0 - (mouse.y - origin.y) / size.y), 0.0f, 1.0f)});
        changed = true;
    }
    // Not while a point is held: the held point could be the one removed.
    if (ImGui::IsItemClicked(ImGuiMouseButton_Right) && dragging < 0 && P.size() > 2) {
        int i = nearestPoint(P, mouse, origin, size);
        if (i >= 0) P.erase(P.begin() + i), changed = true;
    }
    for (std::size_t i = 0; i + 1 < P.size(); ++i) {
        glm::dvec2 a = editorPoint(P[i], origin, size), b = editorPoint(P[i + 1], origin, size);
        draw->AddLine(ImVec2(float(a.x), float(a.y)), ImVec2(float(b.x), float(b.y)),
                      IM_COL32(230, 230, 230, 255), 1.5f);
    }
    for (std::size_t i = 0; i < P.size(); ++i) {
        glm::dvec2 a = editorPoint(P[i], origin, size);
        ImU32 fill = ImGui::ColorConvertFloat4ToU32(ImVec4(P[i].color.r, P[i].color.g, P[i].color.b, 1.0f));
        draw->AddCircleFilled(ImVec2(float(a.x), float(a.y)), 5.0f, fill);
        draw->AddCircle(ImVec2(float(a.x), float(a.y)), 5.0f,
                        int(i) == dragging ? IM_COL32(255, 200, 0, 255) : IM_COL32(255, 255, 255, 255));
    }
    return changed;
}

bool combo(const char* label, int& index, const std::vector<std::string>& items) {
    std::vector<const char*> names;
    for (const auto& n : items)
        names.push_back(n.c_str());
    return ImGui::Combo(label, &index, names.data(), int(names.size()));
}

void plotTimes(const PanelState& s) {
    if (s.times.empty()) return;
    std::vector<float> stereo, cast, composite, recast;
    for (const auto& t : s.times)
        stereo.push_back(t.stereo), cast.push_back(t.cast), composite.push_back(t.composite),
            recast.push_back(t.recast);
    float top = *std::max_element(stereo.begin(), stereo.end()) * 1.1f + 1e-3f;
    char label[64];
    auto plot = [&](const char* name, const std::vector<float>& v) {
        std::snprintf(label, sizeof label, "%s %.1f ms", name, double(v.back()));
        ImGui::PlotLines(label, v.data(), int(v.size()), 0, nullptr, 0.0f, top, ImVec2(0, 32));
    };
    plot("frame", stereo);
    plot("cast", cast);
    plot("composite", composite);
    plot("recast", recast);
}

} // namespace

Histogram volumeHistogram(const Volume& volume, std::uint32_t bins) {
    Histogram h;
    h.min = volume.valueMin;
    h.max = volume.valueMax;
    h.counts.assign(std::max(1u, bins), 0.0);
    const std::size_t most = std::size_t(16) << 20;
    std::size_t n = volume.voxelCount(), stride = std::max<std::size_t>(1, (n + most - 1) / most);
    for (std::size_t i = 0; i < n; i += stride) {
        double t =
            volume.format == TexelFormat::R8 ? volume.texels8[i] / 255.0 : volume.texels16[i] / 65535.0;
        h.counts[std::min(h.counts.size() - 1, std::size_t(t * double(h.counts.size())))] += 1.0;
    }
    return h;
}

glm::dvec2 editorPoint(const TfPoint& p, glm::dvec2 origin, glm::dvec2 size) {
    return {origin.x + double(p.value) * size.x, origin.y + (1.0 - double(p.alpha)) * size.y};
}

PanelChanges drawPanel(PanelState& s, PanelLayout& layout) {
    PanelChanges c;
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(io.DisplaySize);
    ImGui::SetNextWindowBgAlpha(0.88f);
    ImGui::Begin("stereocast", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings);
    ImGui::TextUnformatted(s.device.c_str());
    ImGui::Text("%s per eye, panel at %.2f m", s.eyeSize.c_str(), s.depth);
    c.mode = combo("mode", s.mode, s.modeNames);
    c.improvements |= ImGui::Checkbox("stereo-aware ERT", &s.stereoErt);
    ImGui::SameLine();
    c.improvements |= ImGui::Checkbox("sub-pixel", &s.subpixel);
    c.improvements |= ImGui::Checkbox("path correction", &s.pathCorrection);
    ImGui::SameLine();
    ImGui::Checkbox("swap eyes", &s.swapEyes);
    ImGui::SameLine();
    ImGui::Checkbox("rotate", &s.autoRotate);
    c.shading = combo("shading", s.shading, s.shadingNames);
    ImGui::Separator();
    c.tfPreset = combo("transfer function", s.tf, s.tfNames);
    c.tfPoints = editTf(s, layout);
    if (s.window) {
        float level = float(s.window->x), width = float(s.window->y);
        float speed = std::max(0.1f, width * 0.002f);
        // Dragged, not typed: the panel gets no keyboard (keys are the viewer's shortcuts).
        bool l = ImGui::DragFloat("level", &level, speed, 0.0f, 0.0f, "%.3f", ImGuiSliderFlags_NoInput);
        bool w = ImGui::DragFloat("width", &width, speed, 0.0f, 0.0f, "%.3f", ImGuiSliderFlags_NoInput);
        if (l || w) s.window = glm::dvec2(level, std::max(1e-6f, width)), c.window = true;
        ImGui::TextDisabled("right drag: left/right width, up/down level");
    }
    ImGui::Separator();
    bool autoLayers = !s.manualLayers;
    if (ImGui::Checkbox("layers from the estimate", &autoLayers))
        s.manualLayers = !autoLayers, c.layers = true;
    if (ImGui::SliderInt("L", &s.layers, 2, 256)) s.manualLayers = true, c.layers = true;
    if (s.hasSurfaces) c.surfaces = ImGui::Checkbox("surfaces", &s.showSurfaces);
    if (s.hasCuts) {
        c.cuts |= ImGui::Checkbox("cuts", &s.cutsOn);
        c.cuts |= ImGui::SliderFloat("cut offset", &s.cutOffset, -s.cutRange, s.cutRange);
    }
    ImGui::Separator();
    plotTimes(s);
    ImGui::Text("V %.2f   L %u   h %.3f m   %.1f fps", s.v, s.l, s.h, s.fps);
    if (s.recastShare >= 0) ImGui::Text("re-cast %.1f%% of the right eye's pixels", 100.0 * s.recastShare);
    if (s.fusedSharedBytes > 0) ImGui::Text("fused: %u B of shared memory per workgroup", s.fusedSharedBytes);
    if (s.holes25 >= 0)
        ImGui::Text("right eye vs two-pass: DSSIM %.2f%%, holes %.2f%%", 100.0 * s.dssim, 100.0 * s.holes25);
    ImGui::TextWrapped("governor: %s", s.governor.c_str());
    ImGui::End();
    return c;
}

} // namespace sc::present
