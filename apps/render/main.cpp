// stereocast-render: offscreen stereo rendering of a volume to PNG/EXR and summary.json.
// Thin: parses options into sc::render::JobOptions and runs the engine's job.
#include "common/run_app.hpp"
#include "io/output_batch.hpp"
#include "render/job.hpp"

namespace {

glm::vec3 parseTriple(const std::string& text, const char* what) {
    float a, b, c;
    char tail;
    if (std::sscanf(text.c_str(), "%f,%f,%f%c", &a, &b, &c, &tail) != 3)
        sc::inputError(std::string(what) + " '" + text + "' is not of the form A,B,C");
    return {a, b, c};
}

// Options given as text, turned into JobOptions after parsing.
struct TextOptions {
    std::string volume = "phantom", mode = "hybrid", layers, spacing, background = "0,0,0",
                layerInit = "spans";
    std::string window, shading = "none", out = "out";
    bool shadingGiven = false, placed = false;
    std::string framing = "content", check;
    sc::app::SurfaceOptions surfaces;
    std::optional<std::string> dims, type;
    std::optional<std::uint32_t> width, height;
    std::optional<double> nearPlane, distance, eyeDistance;
    double radius = 1.0;
};

void addVolumeOptions(CLI::App& cli, sc::render::JobOptions& o, TextOptions& t) {
    cli.add_option(
           "volume", t.volume,
           "Built-in volume (phantom, box, marschner-lobb, sphere) or a file: NRRD (.nrrd/.nhdr), NIfTI "
           "(.nii/.nii.gz), DICOM (a series folder or a file), MetaImage (.mhd/.mha), VTK legacy (.vtk), "
           "SLC, "
           "raw (.raw/.raw.gz with --dims --type, or both from the name)")
        ->capture_default_str();
    cli.add_option("--dims", t.dims,
                   "Raw volume dimensions XxYxZ (default: from a name like x_256x256x128_uint8.raw)");
    cli.add_option("--type", t.type, "Raw voxel type: u8, u16, i16, f32, i8, u32, i32, f64");
    cli.add_option("--spacing", t.spacing, "Raw voxel spacing SX,SY,SZ (default 1,1,1)");
    cli.add_option("--size", o.volume.builtinSize, "Grid size of a built-in volume (default: its own)");
    cli.add_option(
        "--tf", o.tf,
        "Transfer function: a preset of config/tf (the preview's T key cycles them) or a JSON file (default: "
        "ct-bone-hu for a CT, mri for an MR, else grayscale)");
    cli.add_option("--window", t.window, "Display window LEVEL,WIDTH in data units (CT: HU), e.g. 400,1800");
    cli.add_option("--max-dim", o.maxDim, "Downsample volumes larger than this per axis (box filter)");
}

void addRigOptions(CLI::App& cli, sc::render::JobOptions& o, TextOptions& t) {
    cli.add_option("--hmd", o.hmd, "HMD profile: vive, paper, or a JSON file")->capture_default_str();
    cli.add_option("--width", t.width, "Per-eye width in pixels (default: the profile's)");
    cli.add_option("--height", t.height, "Per-eye height in pixels (default: the profile's)");
    cli.add_option(
           "--mode", t.mode,
           "hybrid (layers, and the right pixels the layers cannot vouch for ray cast: the default), "
           "two-pass (both eyes ray cast), layers (the paper: left cast + re-projection layers + composite) "
           "or fused (one dispatch, right-eye accumulators in shared memory)")
        ->capture_default_str();
    sc::app::addImprovementOptions(cli, o.improvements);
    cli.add_option("--layers", t.layers,
                   "Layer count L, or 'auto' for the estimate (eq. 4-9); default: auto with h for 32");
    cli.add_option("--layer-init", t.layerInit,
                   "clear (clear the array each frame), full-write (rays write every window texel) or spans "
                   "(rays record the columns they wrote; no clear)")
        ->capture_default_str();
    cli.add_option("--near", t.nearPlane, "Near plane / focal length h in metres (default: eq. 9 for L)");
    cli.add_option("--distance", t.distance, "Depth of the volume centre in metres (default: h + r)");
    cli.add_option("--radius", t.radius, "Bounding radius r the volume is scaled to, metres")
        ->capture_default_str();
    cli.add_option("--eye-distance", t.eyeDistance, "Eye distance e in metres (default: the profile's)");
    cli.add_option("--framing", t.framing,
                   "content (the voxels the transfer function shows fill the view) or box (the whole volume "
                   "fills the sphere of radius r); --distance and --radius imply box")
        ->capture_default_str()
        ->check(CLI::IsMember({"content", "box"}));
}

void addFrameOptions(CLI::App& cli, sc::render::JobOptions& o, TextOptions& t) {
    cli.add_option("--angle", o.frame.angleDeg, "Rotation of the volume about y, degrees")
        ->capture_default_str();
    cli.add_option("--background", t.background, "Background colour R,G,B in [0,1]")->capture_default_str();
    cli.add_option("--step-factor", o.frame.stepFactor,
                   "Step as a multiple of half the smallest voxel extent")
        ->capture_default_str();
    cli.add_option(
        "--shading", t.shading,
        "Sample shading: none, phong, shadow (24 samples), ao (14), random (default: phong for a CT "
        "or MR, else none)");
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
    t.surfaces.add(cli, o.frame.clip, o.meshes);
}

void addOutputOptions(CLI::App& cli, sc::render::JobOptions& o, TextOptions& t) {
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
    cli.add_option("--out", t.out, "Output folder")->capture_default_str();
    cli.add_option("--device", o.device,
                   "Vulkan device: substring of its name (default: prefer a discrete GPU)");
    cli.add_flag("--validation", o.validation,
                 "Enable the Khronos validation layer (also STEREOCAST_VALIDATION=1)");
    cli.add_flag("--quiet", o.quiet, "Print nothing but errors");
    cli.add_option("--check", t.check,
                   "Check an output folder against its manifest.json (one run's files, whole) and exit: 0 "
                   "if intact, 2 with each problem");
}

void apply(const TextOptions& t, sc::render::JobOptions& o) {
    using namespace sc;
    o.volume.spec = t.volume;
    o.volume.dims = t.dims;
    o.volume.type = t.type;
    if (!t.spacing.empty()) o.volume.spacing = parseTriple(t.spacing, "--spacing");
    o.mode = render::parseMode(t.mode);
    o.layerInit = render::parseLayerInit(t.layerInit);
    o.frame.shading.model = render::parseShadingModel(t.shading);
    o.shadingGiven = t.shadingGiven;
    o.frameContent = t.framing == "content" && !t.placed;
    o.rig.layers = app::parseLayers(t.layers);
    o.window = app::parseWindow(t.window);
    o.rig.width = t.width;
    o.rig.height = t.height;
    o.rig.nearPlane = t.nearPlane;
    o.rig.distance = t.distance;
    o.rig.eyeDistance = t.eyeDistance;
    o.rig.radius = t.radius;
    o.frame.background = parseTriple(t.background, "--background");
    t.surfaces.apply(o.frame.clip, o.meshUnits);
    o.out = t.out;
}

int checkOutput(const std::filesystem::path& folder) {
    auto check = sc::io::checkManifest(folder / "manifest.json");
    for (const auto& p : check.problems)
        std::fprintf(stderr, "stereocast-render: %s: %s\n", folder.c_str(), p.c_str());
    if (!check.problems.empty()) return 2;
    std::printf("%s: run %s, %zu files, intact\n", folder.c_str(), check.runId.c_str(), check.files.size());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    using namespace sc;
    render::JobOptions o;
    TextOptions t;
    CLI::App cli{
        "stereocast-render: single-pass stereoscopic volume ray casting with re-projection layers "
        "(Buchacher & Erdt 2017).\nWith no arguments: a Vive-profile stereo pair of the built-in phantom "
        "in hybrid mode, written to out/."};
    addVolumeOptions(cli, o, t);
    addRigOptions(cli, o, t);
    addFrameOptions(cli, o, t);
    addOutputOptions(cli, o, t);
    return app::run("stereocast-render", cli, argc, argv, [&] {
        t.shadingGiven = cli.count("--shading") > 0;
        t.placed = cli.count("--distance") > 0 || cli.count("--radius") > 0;
        if (!t.check.empty()) return checkOutput(t.check);
        apply(t, o);
        render::runRenderJob(o, std::cerr);
        return 0;
    });
}
