// stereocast-profile: GPU-timestamp profiler of the paper's experiments. Thin: options -> runProfile.
#include "common/run_app.hpp"
#include "render/profiler.hpp"

int main(int argc, char** argv) {
    using namespace sc;
    CLI::App cli{
        "stereocast-profile: sweeps datasets x resolutions x layers x shading over a 360 degree turn, "
        "interleaving two-pass and the stereo variants (layers, fused) frame by frame; writes CSV/JSON, a "
        "Chrome "
        "trace and SVG plots."};
    std::string config = "quick", out = "out/profile";
    std::optional<std::uint32_t> frames;
    render::ProfileOptions o;
    cli.add_option(
           "config", config,
           "Sweep: a preset (quick, paper, beyond, beyond-chest) or a JSON file (config/bench/*.json)")
        ->capture_default_str();
    cli.add_option("--frames", frames, "Override the number of rotation steps");
    cli.add_option("--out", out, "Output folder")->capture_default_str();
    cli.add_option("--device", o.device, "Vulkan device: substring of its name");
    cli.add_flag("--validation", o.validation, "Enable the Khronos validation layer");
    cli.add_flag("--quiet", o.quiet, "No progress bar or table");
    return app::run("stereocast-profile", cli, argc, argv, [&] {
        o.config = render::loadBenchConfig(config);
        if (frames) {
            if (*frames < 1 || *frames > 10000) inputError("--frames must lie in 1..10000");
            o.config.frames = *frames;
        }
        o.out = out;
        render::runProfile(o, std::cout);
        return 0;
    });
}
