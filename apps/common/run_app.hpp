// What every stereocast app's main() does around its body: CLI11 parse errors exit with 2 (--help
// with 0), sc::Error with its exit code (2 for bad input and device limits), anything else with 1.
#pragma once
#include "core/error.hpp"
#include "render/renderer.hpp"
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <glm/vec2.hpp>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace sc::app {

template <class Body> int run(const char* name, CLI::App& cli, int argc, char** argv, Body&& body) {
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return cli.exit(e) == 0 ? 0 : 2;
    }
    try {
        return body();
    } catch (const Error& e) {
        std::cerr << name << ": error: " << e.what() << "\n";
        return e.exitCode();
    } catch (const std::exception& e) {
        std::cerr << name << ": internal error: " << e.what() << "\n";
        return 1;
    }
}

// "--layers N|auto": nothing for auto, else N in 2..2048.
inline std::optional<std::uint32_t> parseLayers(const std::string& text) {
    if (text.empty() || text == "auto") return std::nullopt;
    try {
        std::size_t used = 0;
        long v = std::stol(text, &used);
        if (used == text.size() && v >= 2 && v <= 2048) return std::uint32_t(v);
    } catch (const std::logic_error&) {
    }
    inputError("--layers '" + text + "' is not 'auto' or a number in 2..2048");
}

// "--window LEVEL,WIDTH": nothing when empty.
inline std::optional<glm::dvec2> parseWindow(const std::string& text) {
    if (text.empty()) return std::nullopt;
    double level = 0, width = 0;
    char tail;
    if (std::sscanf(text.c_str(), "%lf,%lf%c", &level, &width, &tail) != 2 || !(width > 0) ||
        !std::isfinite(width) || !std::isfinite(level))
        inputError("--window '" + text + "' is not LEVEL,WIDTH with a finite, positive width");
    return glm::dvec2(level, width);
}

// The switches beyond the paper, shared by the render tool and the preview.
inline void addImprovementOptions(CLI::App& cli, render::Improvements& im) {
    cli.add_flag(
        "!--no-stereo-ert", im.stereoErt,
        "fused: stop a ray when its own pixel is opaque (the paper's rule) instead of when its pixel and "
        "the right pixels it feeds are");
    cli.add_flag("--path-correction", im.pathCorrection,
                 "layers, fused: correct segment opacity for the right ray's path length through it");
    cli.add_flag(
        "--subpixel", im.subpixel,
        "fused: each right pixel takes samples interpolated between the two left rays around its centre");
    cli.add_option(
           "--fused-span", im.fusedSpan,
           "fused: right columns per workgroup, rays reaching them from outside cast as halo (0: whole rows)")
        ->capture_default_str();
    cli.add_option("--recast-tolerance", im.recastTolerance,
                   "hybrid: ray cast a right pixel when the estimate of its re-projection error passes this "
                   "(0: every doubtful pixel, 1: none)")
        ->capture_default_str()
        ->check(CLI::Range(0.0f, 1.0f));
}

// The surface and cut options both apps take, held as text until apply() parses them.
struct SurfaceOptions {
    std::string clipBox, meshUnits = "m";
    std::vector<std::string> clipPlanes;

    void add(CLI::App& cli, render::ClipOptions& clip, std::vector<std::filesystem::path>& meshes) {
        cli.add_option("--clip-box", clipBox,
                       "Keep only X0,Y0,Z0,X1,Y1,Z1 of the volume, in its physical frame (the file's own: mm "
                       "for medical files; else index x spacing)");
        cli.add_option("--clip-plane", clipPlanes,
                       "Cut away A x + B y + C z + D < 0, physical frame; repeatable, up to 6");
        cli.add_flag("--clip-meshes", clip.meshes, "Apply the cuts to the meshes too");
        cli.add_option("--mesh", meshes,
                       "A glTF surface (.gltf, .glb) in the volume's physical frame, drawn into both eyes; "
                       "repeatable");
        cli.add_option("--mesh-units", meshUnits, "Units of the meshes' positions: m (glTF's) or mm")
            ->capture_default_str();
    }
    void apply(render::ClipOptions& clip, mesh::Units& units) const {
        if (!clipBox.empty()) clip.box = render::parseClipBox(clipBox);
        for (const auto& p : clipPlanes)
            clip.planes.push_back(render::parseClipPlane(p));
        render::validateClip(clip);
        units = mesh::parseUnits(meshUnits);
    }
};

} // namespace sc::app
