#include "render/scene_source.hpp"
#include <cstdio>

namespace sc::render {

std::string defaultTransferFunction(const Volume& v) {
    if (v.name == "phantom" || v.name == "sphere" || v.name == "marschner-lobb") return "phantom";
    return "grayscale";
}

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
    s.tf = TransferFunction::load(r.tf.empty() ? defaultTransferFunction(s.volume) : r.tf);
    s.window = chooseWindow(r.window, s.tf, s.volume);
    return s;
}

} // namespace sc::render
