// stereocast-render: offscreen stereo rendering of a volume to PNG/EXR and summary.json.
// Thin: parses options into sc::render::JobOptions and runs the engine's job.
#include "common/run_app.hpp"
#include "render/job.hpp"

namespace {

glm::vec3 parseTriple(const std::string& text, const char* what) {
    float a, b, c;
    char tail;
    if (std::sscanf(text.c_str(), "%f,%f,%f%c", &a, &b, &c, &tail) != 3)
        sc::inputError(std::string(what) + " '" + text + "' is not of the form A,B,C");
    return {a, b, c};
}

} // namespace

int main(int argc, char** argv) {
    using namespace sc;
    render::JobOptions o;
    CLI::App cli{
        "stereocast-render: single-pass stereoscopic volume ray casting with re-projection layers "
        "(Buchacher & Erdt 2017).\nWith no arguments: a Vive-profile stereo pair of the built-in phantom "
        "in layers mode, written to out/."};
    std::string volume = "phantom", mode = "layers", layersText, spacingText, background = "0,0,0",
                layerInit = "spans";
    std::optional<std::string> dims, type;
    std::optional<std::uint32_t> width, height;
    std::optional<double> nearPlane, distance, eyeDistance;
    double radius = 1.0;
    std::string out = "out";
    cli.add_option(
           "volume", volume,
           "Built-in volume (phantom, box, marschner-lobb, sphere) or a file: NRRD (.nrrd/.nhdr), NIfTI "
           "(.nii/.nii.gz), DICOM (a series folder or a file), MetaImage (.mhd/.mha), VTK legacy (.vtk), "
           "SLC, "
           "raw (.raw/.raw.gz with --dims --type, or both from the name)")
        ->capture_default_str();
    cli.add_option("--dims", dims,
                   "Raw volume dimensions XxYxZ (default: from a name like x_256x256x128_uint8.raw)");
    cli.add_option("--type", type, "Raw voxel type: u8, u16, i16, f32, i8, u32, i32, f64");
    cli.add_option("--spacing", spacingText, "Raw voxel spacing SX,SY,SZ (default 1,1,1)");
    cli.add_option("--size", o.volume.builtinSize, "Grid size of a built-in volume (default: its own)");
    cli.add_option(
        "--tf", o.tf,
        "Transfer function: preset (grayscale, phantom, ct-bone, ct-soft-tissue, mri) or JSON file");
    std::string windowText;
    cli.add_option("--window", windowText,
                   "Display window LEVEL,WIDTH in data units (CT: HU), e.g. 400,1800");
    cli.add_option("--max-dim", o.maxDim, "Downsample volumes larger than this per axis (box filter)");
    cli.add_option("--hmd", o.hmd, "HMD profile: vive, paper, or a JSON file")->capture_default_str();
    cli.add_option("--width", width, "Per-eye width in pixels (default: the profile's)");
    cli.add_option("--height", height, "Per-eye height in pixels (default: the profile's)");
    cli.add_option(
           "--mode", mode,
           "two-pass (both eyes ray cast), layers (left cast + re-projection layers + composite) or fused "
           "(one dispatch, right-eye accumulators in shared memory)")
        ->capture_default_str();
    app::addImprovementOptions(cli, o.improvements);
    cli.add_option("--layers", layersText,
                   "Layer count L, or 'auto' for the estimate (eq. 4-9); default: auto with h for 32");
    cli.add_option("--layer-init", layerInit,
                   "clear (clear the array each frame), full-write (rays write every window texel) or spans "
                   "(rays record the columns they wrote; no clear)")
        ->capture_default_str();
    cli.add_option("--near", nearPlane, "Near plane / focal length h in metres (default: eq. 9 for L)");
    cli.add_option("--distance", distance, "Depth of the volume centre in metres (default: h + r)");
    cli.add_option("--radius", radius, "Bounding radius r the volume is scaled to, metres")
        ->capture_default_str();
    cli.add_option("--eye-distance", eyeDistance, "Eye distance e in metres (default: the profile's)");
    cli.add_option("--angle", o.frame.angleDeg, "Rotation of the volume about y, degrees")
        ->capture_default_str();
    cli.add_option("--background", background, "Background colour R,G,B in [0,1]")->capture_default_str();
    cli.add_option("--step-factor", o.frame.stepFactor,
                   "Step as a multiple of half the smallest voxel extent")
        ->capture_default_str();
    std::string shading = "none";
    cli.add_option("--shading", shading, "Sample shading: none, phong, shadow (24 samples), ao (14), random")
        ->capture_default_str();
    cli.add_option(
           "--shading-samples", o.frame.shading.samples,
           "random: extra samples per sample (0, 4, 16, 64 as in the paper's Fig. 10; multiples of 4)")
        ->capture_default_str();
    cli.add_option("--seed", o.frame.shading.seed, "Seed of the random shading directions")
        ->capture_default_str();
    cli.add_flag(
        "--skip-empty", o.frame.skipEmpty,
        "Empty-space skipping: leap over macro cells the transfer function makes transparent (same image)");
    cli.add_option("--termination", o.frame.terminationOpacity, "Early ray termination opacity (1 = off)")
        ->capture_default_str();
    cli.add_option("--frames", o.frames, "Frames of a 360 degree turn about y (e.g. 50 as in the paper)")
        ->capture_default_str();
    cli.add_option("--repeat", o.repeat, "Timed repetitions per frame and mode; medians are reported")
        ->capture_default_str();
    cli.add_flag("--reference", o.reference, "Also write right_reference.png/.exr (the two-pass right eye)");
    cli.add_flag("--sequence", o.sequence, "Write every frame's side-by-side image sbs_NNNN.png");
    cli.add_flag("--dump-layers", o.dumpLayers, "Write the layer array as layers.exr (one part per layer)");
    cli.add_flag("--count-overlap", o.countOverlap,
                 "Debug: count layer texels written by two rays (L too small)");
    cli.add_flag("--explain", o.explain, "Print the stereo parameters (eq. 4-9) and why");
    cli.add_option("--out", out, "Output folder")->capture_default_str();
    cli.add_option("--device", o.device,
                   "Vulkan device: substring of its name (default: prefer a discrete GPU)");
    cli.add_flag("--validation", o.validation,
                 "Enable the Khronos validation layer (also STEREOCAST_VALIDATION=1)");
    cli.add_flag("--quiet", o.quiet, "Print nothing but errors");
    return app::run("stereocast-render", cli, argc, argv, [&] {
        o.volume.spec = volume;
        o.volume.dims = dims;
        o.volume.type = type;
        if (!spacingText.empty()) o.volume.spacing = parseTriple(spacingText, "--spacing");
        o.mode = render::parseMode(mode);
        o.layerInit = render::parseLayerInit(layerInit);
        o.frame.shading.model = render::parseShadingModel(shading);
        o.rig.layers = app::parseLayers(layersText);
        o.window = app::parseWindow(windowText);
        o.rig.width = width;
        o.rig.height = height;
        o.rig.nearPlane = nearPlane;
        o.rig.distance = distance;
        o.rig.eyeDistance = eyeDistance;
        o.rig.radius = radius;
        glm::vec3 bg = parseTriple(background, "--background");
        o.frame.background = bg;
        o.out = out;
        render::runRenderJob(o, std::cerr);
        return 0;
    });
}
