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
        "[ ] move the cut plane, middle drag tilts it, G surfaces (--mesh) on/off, Esc/Q quit.\n"
        "The title shows per-pass GPU times, V, L, h and the device."};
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
    cli.add_option("--screenshot", o.screenshot, "With --frames: save the last presented image as PNG");
    cli.add_flag("--resize-test", o.resizeTest, "Resize the window during the run (tests)");
    cli.add_option("--keys", o.keys, "Tests: press these keys, one per frame from frame 1 (e.g. =-L)");
    cli.add_flag("!--no-rotate", o.autoRotate, "Start with auto-rotation off");
    std::string clipBox;
    std::vector<std::string> clipPlanes;
    cli.add_option("--clip-box", clipBox, "Keep only X0,Y0,Z0,X1,Y1,Z1 of the volume (physical frame)");
    cli.add_option("--clip-plane", clipPlanes, "Cut away A x + B y + C z + D < 0 (physical frame; up to 6)");
    cli.add_option("--mesh", o.meshes,
                   "A glTF surface (.gltf, .glb) in the volume's physical frame; repeatable");
    std::string meshUnits = "m";
    cli.add_option("--mesh-units", meshUnits, "Units of the meshes' positions: m or mm")
        ->capture_default_str();
    cli.add_flag("--clip-meshes", o.clip.meshes, "Apply the cuts to the meshes too");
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
        if (!clipBox.empty()) o.clip.box = render::parseClipBox(clipBox);
        for (const auto& p : clipPlanes)
            o.clip.planes.push_back(render::parseClipPlane(p));
        render::validateClip(o.clip);
        o.meshUnits = mesh::parseUnits(meshUnits);
        if (!o.screenshot.empty() && o.frames == 0) inputError("--screenshot needs --frames N");
        std::uint32_t messages = present::runPreview(o);
        if (o.validation && messages > 0) {
            std::cerr << "stereocast-preview: " << messages << " validation messages\n";
            return 1;
        }
        return 0;
    });
}
