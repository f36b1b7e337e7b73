#include "render/scene_source.hpp"
#include <cstdio>

namespace sc::render {
namespace {

// MR intensities have no units: the window spans the tissue, from the 1st to the 99.5th
// percentile of the voxels above the background, so a few bright voxels do not darken the rest.
constexpr double kMrWindowLo = 0.01, kMrWindowHi = 0.995;

std::string windowText(const glm::dvec2& w) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "level %g width %g", w.x, w.y);
    return buf;
}

// The transfer function when none is given: by modality, else by built-in name.
std::string defaultTransferFunction(const Volume& v, Modality modality) {
    if (modality == Modality::CT) return "ct-bone-hu";
    if (modality == Modality::MR) return "mri";
    if (v.name == "phantom" || v.name == "sphere" || v.name == "marschner-lobb") return "phantom";
    return "grayscale";
}

} // namespace

Volume loadJobVolume(VolumeSource source, std::uint32_t maxDim, bool quiet) {
    if (!quiet && !source.progress)
        source.progress = [](std::size_t done, std::size_t total) {
            if (total < 16) return;
            std::fprintf(stderr, "\rstereocast: loading %zu/%zu", done, total);
            if (done == total) std::fprintf(stderr, "\n");
        };
    Volume v = loadVolume(source);
    return maxDim ? downsample(v, maxDim) : v;
}

std::optional<glm::dvec2> chooseWindow(const std::optional<glm::dvec2>& given, const TransferFunction& tf,
                                       const Volume& volume) {
    if (given) return given;
    if (tf.window()) return tf.window();
    return volume.window;
}

LoadedScene loadScene(const SceneRequest& r) {
    LoadedScene s{.volume = loadJobVolume(r.volume, r.maxDim, r.quiet)};
    FirstLook& look = s.look;
    look.modality = detectModality(s.volume);
    Modality m = look.modality.modality;
    look.shade = m != Modality::Unknown;
    look.tfChosen = r.tf.empty();
    s.tf = TransferFunction::load(r.tf.empty() ? defaultTransferFunction(s.volume, m) : r.tf);
    // An MR file seldom suggests a window: the tissue's range becomes the file's suggestion, so
    // every TF without a window of its own (the preview's presets too) shows it.
    bool fileWindow = s.volume.window.has_value();
    if (m == Modality::MR && !fileWindow)
        s.volume.window = quantileWindow(s.volume, kMrWindowLo, kMrWindowHi);
    s.window = chooseWindow(r.window, s.tf, s.volume);
    look.windowSource = r.window        ? "--window"
                        : s.tf.window() ? "the preset's (" + s.tf.name() + ")"
                        : fileWindow    ? "the file's"
                        : s.volume.window
                            ? "the MR tissue's range (1st to 99.5th percentile above background)"
                            : "the whole value range";
    return s;
}

std::string describeFirstLook(const LoadedScene& s, const ShadingOptions& shading, bool shadingGiven) {
    const FirstLook& look = s.look;
    std::string lit = shading.model == ShadingModel::None ? "unshaded"
                      : shading.model == ShadingModel::Phong
                          ? "Phong shading"
                          : std::string(shadingModelName(shading.model)) + " shading";
    if (shading.model == ShadingModel::Random) lit += " with " + std::to_string(shading.samples) + " samples";
    std::string out = std::string(modalityName(look.modality.modality)) + " (" + look.modality.reason +
                      "): transfer function " + s.tf.name() + (look.tfChosen ? "" : " (--tf)") + ", window " +
                      (s.window ? windowText(*s.window) : std::string("none")) + " from " +
                      look.windowSource + ", " + lit + (shadingGiven ? " (--shading)" : "");
    return out;
}

} // namespace sc::render
