// stereocast-preview: the stereo pair live in a window, side by side as an HMD shows it.
// Thin: options -> sc::present::runPreview.
#include "common/run_app.hpp"
#include "present/preview.hpp"

int main(int argc, char** argv) {
    using namespace sc;
    present::PreviewOptions o;
    CLI::App cli{
        "stereocast-preview: live side-by-side stereo (window = 2 x per-eye width, 2160x1200 for the Vive).\n"
        "Mouse: drag to orbit, wheel to zoom. Keys: Space auto-rotate, M mode "
        "(hybrid/layers/fused/two-pass), S "
        "shading,\n"
        "T transfer function, L layers auto/manual, +/- layer count, E swap eyes, R stereo-aware ERT,\n"
        "X sub-pixel re-projection, P path-length correction (fused), C cuts on/off (adds a plane if none),\n"
        "[ ] move the cut plane, middle drag tilts it, G surfaces (--mesh) on/off, H control panel,\n"
        "right drag window/level, F12 screenshot, Esc/Q quit.\n"
        "The panel (and the title) show per-pass GPU times, V, the holes figure, L, h and the device."};
    std::string volume = "phantom", mode = "hybrid", shading = "none", layers = "auto";
    std::optional<std::string> dims, type;
    cli.add_option("--volume", volume,
                   "Built-in volume or a file: NRRD, NIfTI, DICOM folder or file, MetaImage, VTK, SLC, raw "
                   "(as stereocast-render)")
        ->capture_default_str();
    cli.add_option("--dims", dims, "Raw volume dimensions XxYxZ");
    cli.add_option("--type", type, "Raw voxel type: u8, u16, i16, f32, i8, u32, i32, f64");
    cli.add_option("--tf", o.tf, "Transfer function preset or JSON file");
    std::string windowText;
    cli.add_option("--window", windowText, "Display window LEVEL,WIDTH in data units (CT: HU)");
    cli.add_option("--max-dim", o.maxDim, "Downsample volumes larger than this per axis");
    cli.add_option("--hmd", o.hmd, "HMD profile: vive, paper, or a JSON file")->capture_default_str();
    cli.add_option("--mode", mode, "hybrid, layers, fused or two-pass")->capture_default_str();
    app::addImprovementOptions(cli, o.improvements);
    cli.add_option("--layers", layers, "Layer count L, or auto (the estimate)")->capture_default_str();
    cli.add_option("--shading", shading, "none, phong, shadow, ao, random (default: phong for a CT or MR)");
    cli.add_option("--shading-samples", o.shading.samples, "random: extra samples per sample")
        ->capture_default_str();
    cli.add_option("--scale", o.scale,
                   "Render the eyes at this fraction of the panel size and upscale (lavapipe: 0.25)")
        ->capture_default_str();
    cli.add_option("--present", o.present, "Present mode: fifo, mailbox, immediate")->capture_default_str();
    cli.add_option("--frames", o.frames, "Render this many frames, then exit (0: until closed)")
        ->capture_default_str();
    cli.add_option(
        "--screenshot", o.screenshot,
        "With --frames: save the last presented image as PNG; F12 saves NAME-1.png, NAME-2.png, ...");
    cli.add_flag("--resize-test", o.resizeTest, "Resize the window during the run (tests)");
    cli.add_option("--keys", o.keys,
                   "Tests: press these keys, one per frame from frame 1 (e.g. =-L; ! is F12, . none)");
    cli.add_flag("!--no-rotate", o.autoRotate, "Start with auto-rotation off");
    cli.add_flag("--hud", o.hud, "Start with the control panel shown (key H toggles it)");
    cli.add_option("--hud-depth", o.hudDepth,
                   "The panel's depth in metres (default: just in front of the volume)");
    cli.add_option(
        "--target-ms", o.targetMs,
        "Frame-time governor target in ms, 0 off (default: one refresh of the HMD on a GPU, off on a "
        "CPU device)");
    cli.add_option("--frame-log", o.frameLog,
                   "Write one CSV line per frame: GPU and wall ms, scale, step factor");
    app::SurfaceOptions surfaces;
    surfaces.add(cli, o.clip, o.meshes);
    cli.add_option("--device", o.device, "Vulkan device: substring of its name");
    cli.add_flag("--validation", o.validation, "Enable the Khronos validation layer");
    return app::run("stereocast-preview", cli, argc, argv, [&] {
        o.volume.spec = volume;
        o.volume.dims = dims;
        o.volume.type = type;
        o.mode = render::parseMode(mode);
        o.shading.model = render::parseShadingModel(shading);
        o.shadingGiven = cli.count("--shading") > 0;
        o.layers = app::parseLayers(layers);
        o.window = app::parseWindow(windowText);
        surfaces.apply(o.clip, o.meshUnits);
        std::uint32_t messages = present::runPreview(o);
        if (o.validation && messages > 0) {
            std::cerr << "stereocast-preview: " << messages << " validation messages\n";
            return 1;
        }
        return 0;
    });
}
