// stereocast-profile: GPU-timestamp profiler of the paper's experiments. Thin: options -> runProfile.
#include "core/error.hpp"
#include "render/profiler.hpp"
#include <CLI/CLI.hpp>
#include <iostream>

int main(int argc, char** argv) {
    using namespace sc;
    CLI::App app{"stereocast-profile: sweeps datasets x resolutions x layers x shading over a 360 degree turn, "
                 "interleaving two-pass and layers frame by frame; writes CSV/JSON, a Chrome trace and SVG plots."};
    std::string config = "quick", out = "out/profile";
    std::optional<std::uint32_t> frames;
    render::ProfileOptions o;
    app.add_option("config", config, "Sweep: a preset (quick, paper) or a JSON file (config/bench/*.json)")
        ->capture_default_str();
    app.add_option("--frames", frames, "Override the number of rotation steps");
    app.add_option("--out", out, "Output folder")->capture_default_str();
    app.add_option("--device", o.device, "Vulkan device: substring of its name");
    app.add_flag("--validation", o.validation, "Enable the Khronos validation layer");
    app.add_flag("--quiet", o.quiet, "No progress bar or table");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        o.config = render::loadBenchConfig(config);
        if (frames) {
            if (*frames < 1 || *frames > 10000) inputError("--frames must lie in 1..10000");
            o.config.frames = *frames;
        }
        o.out = out;
        render::runProfile(o, std::cout);
        return 0;
    } catch (const Error& e) {
        std::cerr << "stereocast-profile: error: " << e.what() << "\n";
        return e.exitCode();
    } catch (const std::exception& e) {
        std::cerr << "stereocast-profile: internal error: " << e.what() << "\n";
        return 1;
    }
}
