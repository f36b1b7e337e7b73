#include "render/job.hpp"
#include "core/debug.hpp"
#include "io/image_io.hpp"
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "shaders/frame.h"
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <numeric>
#include <unistd.h>

namespace sc::render {
namespace {

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

FrameTimes medianTimes(const std::vector<FrameTimes>& runs) {
    auto pick = [&](double FrameTimes::*m) {
        std::vector<double> v;
        for (const auto& r : runs)
            v.push_back(r.*m);
        return median(v);
    };
    FrameTimes t;
    t.leftMs = pick(&FrameTimes::leftMs);
    t.rightMs = pick(&FrameTimes::rightMs);
    t.clearMs = pick(&FrameTimes::clearMs);
    t.castMs = pick(&FrameTimes::castMs);
    t.compositeMs = pick(&FrameTimes::compositeMs);
    t.stereoMs = pick(&FrameTimes::stereoMs);
    t.recastMs = pick(&FrameTimes::recastMs);
    t.recastPixels = runs.empty() ? 0 : runs.back().recastPixels; // the same every run
    t.overlappingWrites = runs.empty() ? 0 : runs.back().overlappingWrites;
    return t;
}

nlohmann::json tangentsJson(const stereo::Tangents& t) {
    // Reported the way OpenVR and OpenXR state them (y up).
    return {{"left", t.left}, {"right", t.right}, {"up", -t.top}, {"down", -t.bottom}};
}

// Everything one job renders with, set up once.
struct Job {
    const JobOptions& o;
    LoadedScene scene;
    FrameOptions frame; // the job's frame options with the chosen window
    stereo::StereoRig rig;
    bool stereo;
    std::vector<mesh::Mesh> meshes;
};

// The images of the first frame (written at the end) and its DSSIM map.
struct FirstFrame {
    ImageRGBA left, right, reference;
    metrics::DssimResult dssim;
};

FrameRecord renderFrame(const Job& job, Renderer& renderer, std::uint32_t f, FirstFrame& first,
                        io::OutputBatch& outputs) {
    const JobOptions& o = job.o;
    FrameOptions fo = job.frame;
    fo.angleDeg = o.frame.angleDeg + 360.0 * double(f) / double(o.frames);
    FrameSetup setup = makeFrame(job.rig, job.scene.volume, fo);
    if (f == 0) { // warm-up: first dispatches pay for lazy driver work
        renderer.render(Mode::TwoPass, setup);
        if (job.stereo) renderer.render(o.mode, setup);
    }
    std::vector<FrameTimes> two, lay;
    // Interleave the variants run by run, alternating which goes first from frame to frame, so
    // drift in the machine's speed and the first-dispatch penalty hit both alike.
    for (std::uint32_t r = 0; r < o.repeat; ++r) {
        bool twoFirst = (f + r) % 2 == 0 || !job.stereo;
        if (twoFirst) two.push_back(renderer.render(Mode::TwoPass, setup));
        if (job.stereo) lay.push_back(renderer.render(o.mode, setup));
        if (!twoFirst) two.push_back(renderer.render(Mode::TwoPass, setup));
    }
    std::vector<double> meshWall;
    for (std::uint32_t r = 0; r < o.repeat && !job.meshes.empty(); ++r)
        meshWall.push_back(renderer.surfacePassWallMs(setup));
    ImageRGBA left = renderer.readLeft(), reference = renderer.readRight(Mode::TwoPass);
    ImageRGBA right = job.stereo ? renderer.readRight(o.mode) : reference;
    FrameRecord rec{.angleDeg = fo.angleDeg, .twoPass = medianTimes(two)};
    if (!meshWall.empty()) rec.meshWallMs = median(meshWall);
    if (job.stereo) {
        rec.stereo = medianTimes(lay);
        rec.overlappingWrites = rec.stereo.overlappingWrites;
        auto d = metrics::dssim(right, reference);
        rec.dssim = d.dssim;
        auto h = metrics::holes(right, reference);
        rec.holes25 = h.over25, rec.holes10 = h.over10;
        if (f == 0) first.dssim = std::move(d);
    }
    if (o.writeImages && o.sequence) {
        char name[64];
        std::snprintf(name, sizeof name, "sbs_%04u.png", f);
        io::addPng(outputs, o.out / name, io::sideBySide(left, right));
    }
    if (f == 0) {
        if (usesLayers(o.mode) && o.dumpLayers && o.writeImages)
            io::addMultiPartExr(outputs, o.out / "layers.exr", renderer.readLayers());
        first.left = std::move(left);
        first.right = std::move(right);
        first.reference = std::move(reference);
    }
    if (o.frames > 1 && !o.quiet) {
        std::fprintf(stderr, "\rstereocast: frame %u/%u  angle %6.1f  dssim %.4f", f + 1, o.frames,
                     fo.angleDeg, rec.dssim);
        if (f + 1 == o.frames) std::fprintf(stderr, "\n");
    }
    return rec;
}

// sbs_NNNN.png files from N = first on, left by an earlier run with more frames (or with --sequence).
void removeStaleFrames(const std::filesystem::path& out, std::uint32_t first) {
    for (std::uint32_t f = first; f < 100000; ++f) {
        char name[64];
        std::snprintf(name, sizeof name, "sbs_%04u.png", f);
        std::error_code ec;
        if (!std::filesystem::remove(out / name, ec)) break;
    }
}

void writeImages(io::OutputBatch& outputs, const JobOptions& o, const FirstFrame& first, bool stereo) {
    io::addPng(outputs, o.out / "left.png", first.left);
    io::addPng(outputs, o.out / "right.png", first.right);
    io::addExr(outputs, o.out / "left.exr", first.left);
    io::addExr(outputs, o.out / "right.exr", first.right);
    io::addPng(outputs, o.out / "sbs.png", io::sideBySide(first.left, first.right));
    if (o.reference) {
        io::addPng(outputs, o.out / "right_reference.png", first.reference);
        io::addExr(outputs, o.out / "right_reference.exr", first.reference);
    }
    if (stereo) io::addPng(outputs, o.out / "dssim.png", metrics::dssimHeatmap(first.dssim));
}

// Means over frames of the per-frame medians, and the per-frame records.
struct Totals {
    double tLeft = 0, tRight = 0, tStereo = 0, tClear = 0, tCast = 0, tComposite = 0, tRecast = 0, tMesh = 0,
           tMeshWall = 0;
    double recastShare = 0, recastShareMax = 0; // hybrid: re-cast pixels / pixels of the eye
    double dssimMean = 0, dssimMax = 0, vFrameMean = 0, vFrameMedian = 0;
    double holes25Mean = 0, holes25Max = 0, holes10Mean = 0, holes10Max = 0;
    std::uint32_t overlaps = 0;
    nlohmann::json perFrame = nlohmann::json::array();
};

// The surface pass of the frame's stereo render (of the two-pass one without a stereo mode): drawn
// once for both eyes, outside T_left, T_right and T_stereo.
double surfaceMs(const FrameRecord& r, bool stereo) {
    return stereo ? r.stereo.meshMs : r.twoPass.meshMs;
}

Totals totals(const std::vector<FrameRecord>& frames, bool stereo, double pixels) {
    Totals t;
    std::vector<double> vs;
    double n = double(frames.size());
    for (const auto& r : frames) {
        double st = stereo ? r.stereo.stereoMs : r.twoPass.leftMs + r.twoPass.rightMs;
        double v = speedup(st, r.twoPass.leftMs, r.twoPass.rightMs);
        t.tLeft += r.twoPass.leftMs, t.tRight += r.twoPass.rightMs, t.tStereo += st;
        t.tClear += r.stereo.clearMs, t.tCast += r.stereo.castMs, t.tComposite += r.stereo.compositeMs;
        t.tRecast += r.stereo.recastMs;
        t.tMesh += surfaceMs(r, stereo);
        t.tMeshWall += r.meshWallMs;
        double share = double(r.stereo.recastPixels) / pixels;
        t.recastShare += share;
        t.recastShareMax = std::max(t.recastShareMax, share);
        t.dssimMean += r.dssim;
        t.dssimMax = std::max(t.dssimMax, r.dssim);
        t.holes25Mean += r.holes25, t.holes10Mean += r.holes10;
        t.holes25Max = std::max(t.holes25Max, r.holes25), t.holes10Max = std::max(t.holes10Max, r.holes10);
        t.overlaps = std::max(t.overlaps, r.overlappingWrites);
        vs.push_back(v);
        t.perFrame.push_back({{"angle_deg", r.angleDeg},
                              {"t_left_ms", r.twoPass.leftMs},
                              {"t_right_ms", r.twoPass.rightMs},
                              {"t_stereo_ms", st},
                              {"t_clear_ms", r.stereo.clearMs},
                              {"t_cast_layers_ms", r.stereo.castMs},
                              {"t_composite_ms", r.stereo.compositeMs},
                              {"t_recast_ms", r.stereo.recastMs},
                              {"t_mesh_ms", surfaceMs(r, stereo)},
                              {"t_mesh_wall_ms", r.meshWallMs},
                              {"recast_pixels", r.stereo.recastPixels},
                              {"speedup_v", v},
                              {"dssim", r.dssim},
                              {"holes_25", r.holes25},
                              {"holes_10", r.holes10},
                              {"overlapping_writes", r.overlappingWrites}});
    }
    for (double* x : {&t.tLeft, &t.tRight, &t.tStereo, &t.tClear, &t.tCast, &t.tComposite, &t.tRecast,
                      &t.tMesh, &t.tMeshWall, &t.recastShare, &t.dssimMean, &t.holes25Mean, &t.holes10Mean})
        *x /= n;
    if (!stereo) t.tStereo = t.tLeft + t.tRight;
    t.vFrameMean = std::accumulate(vs.begin(), vs.end(), 0.0) / n;
    t.vFrameMedian = median(vs);
    return t;
}

nlohmann::json rigJson(const Job& job, const Renderer& renderer) {
    const auto& rig = job.rig;
    auto bound = rig.boundingWindow();
    bool layers = usesLayers(job.o.mode);
    glm::dvec3 centre(0.0, 0.0, rig.distance());
    return {
        {"hmd", rig.profile().name},
        {"refresh_hz", rig.profile().refreshHz},
        {"width", rig.width()},
        {"height", rig.height()},
        {"layers", layers ? rig.layers() : 0},
        {"layers_estimate", rig.estimatedLayers()},
        // The paper's focal length h: the image plane both eyes share, which is also the near plane.
        {"focal_length_m", rig.nearPlane()},
        {"eye_distance_m", rig.eyeDistance()},
        {"pixel_range", rig.pixelRange()},
        {"pixels_per_tangent", rig.pixelsPerTangent()},
        {"principal_shift", rig.principalShift()},
        {"window",
         {{"lo", bound.lo}, {"hi", bound.hi}, {"cast_begin", bound.castBegin}, {"cast_end", bound.castEnd}}},
        {"tangents", {{"left", tangentsJson(rig.tangents(0))}, {"right", tangentsJson(rig.tangents(1))}}},
        {"volume_center_m", {centre.x, centre.y, centre.z}},
        {"volume_radius_m", rig.radius()},
        {"layer_memory_bytes", renderer.layerMemoryBytes()},
        {"span_memory_bytes", renderer.spanMemoryBytes()},
        {"extra_memory_bytes", renderer.extraMemoryBytes(job.o.mode)},
        {"layer_memory_bytes_formula", layers ? rig.layerMemoryBytes() : 0}};
}

nlohmann::json framingJson(const std::optional<TextureBox>& box) {
    if (!box) return {{"mode", "box"}};
    return {{"mode", "content"},
            {"content_box_lo", {box->lo.x, box->lo.y, box->lo.z}},
            {"content_box_hi", {box->hi.x, box->hi.y, box->hi.z}},
            {"view_share", kContentViewShare}};
}

nlohmann::json clipJson(const ClipOptions& clip) {
    nlohmann::json planes = nlohmann::json::array();
    for (const auto& p : clip.planes)
        planes.push_back({p.x, p.y, p.z, p.w});
    nlohmann::json box;
    if (clip.box)
        box = {clip.box->lo.x, clip.box->lo.y, clip.box->lo.z,
               clip.box->hi.x, clip.box->hi.y, clip.box->hi.z};
    return {{"box", box}, {"planes", planes}};
}

nlohmann::json meshesJson(const std::vector<mesh::Mesh>& meshes) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& m : meshes)
        out.push_back(
            {{"file", m.file},
             {"triangles", m.triangles()},
             {"bounds", {m.boundsLo.x, m.boundsLo.y, m.boundsLo.z, m.boundsHi.x, m.boundsHi.y, m.boundsHi.z}},
             {"warnings", m.warnings}});
    return out;
}

nlohmann::json sceneJson(const Job& job) {
    const Volume& v = job.scene.volume;
    const auto& w = job.frame.window;
    return {{"volume",
             {{"name", v.name},
              {"dims", {v.dims.x, v.dims.y, v.dims.z}},
              {"spacing", {v.spacing.x, v.spacing.y, v.spacing.z}},
              {"type", scalarTypeName(v.sourceType)},
              {"value_range", {v.valueMin, v.valueMax}}}},
            {"transfer_function", job.scene.tf.name()},
            {"shading", shadingModelName(job.frame.shading.model)},
            {"shading_samples", extraSamples(job.frame.shading)},
            {"first_look",
             {{"modality", modalityName(job.scene.look.modality.modality)},
              {"modality_reason", job.scene.look.modality.reason},
              {"transfer_function_chosen", job.scene.look.tfChosen},
              {"window_source", job.scene.look.windowSource},
              {"shading_chosen", !job.o.shadingGiven}}},
            {"framing", framingJson(job.frame.content)},
            {"step_m", makeFrame(job.rig, v, job.frame).stepMetres},
            {"display_window", w ? nlohmann::json{(*w)[0], (*w)[1]} : nlohmann::json()},
            {"oriented", v.oriented},
            {"physical_frame", v.physicalFrame},
            {"clip", clipJson(job.frame.clip)},
            {"clip_meshes", job.frame.clip.meshes},
            {"meshes", meshesJson(job.meshes)}};
}

nlohmann::json summaryJson(const Job& job, const gpu::Context& ctx, const Renderer& renderer,
                           const Totals& t) {
    const JobOptions& o = job.o;
    const char* threads = std::getenv("LP_NUM_THREADS");
    nlohmann::json s = {
        {"device", ctx.deviceName()},
        {"driver", ctx.driverInfo()},
        {"lp_num_threads", threads ? threads : ""},
        {"mode", modeName(o.mode)},
        {"layer_init", layerInitName(o.layerInit)},
        {"stereo_ert", o.improvements.stereoErt},
        {"path_correction", o.improvements.pathCorrection},
        {"subpixel", o.improvements.subpixel},
        {"fused_span", o.mode == Mode::Fused ? renderer.fusedSpanUsed() : 0u},
        {"fused_shared_bytes", renderer.fusedSharedBytes()},
        // llvmpipe: fused.comp's count of its loop passes against the budget (docs/notes.md §20).
        {"fused_loops",
         {{"budget", SC_LOOP_BUDGET},
          {"chunk_passes_max", renderer.fusedLoopStats().chunkPassesMax},
          {"invocation_passes_max", renderer.fusedLoopStats().invocationPassesMax},
          {"frames_cast_again", renderer.fusedLoopStats().retries}}},
        {"fused_workgroup",
         {{"rows", renderer.fusedWorkgroup().rows},
          {"invocations", renderer.fusedWorkgroup().invocations()},
          {"required_subgroup_size", renderer.fusedWorkgroup().subgroups.size},
          {"full_subgroups", renderer.fusedWorkgroup().subgroups.fullSubgroups},
          {"workgroup_sync", renderer.fusedWorkgroup().workgroupSync}}},
        {"frames", o.frames},
        {"repeat", o.repeat},
        {"t_left_ms", t.tLeft},
        {"t_right_ms", t.tRight},
        {"t_stereo_ms", t.tStereo},
        {"t_clear_ms", t.tClear},
        {"t_cast_layers_ms", t.tCast},
        {"t_composite_ms", t.tComposite},
        {"t_recast_ms", t.tRecast},
        {"t_mesh_ms", t.tMesh},
        {"t_mesh_wall_ms", t.tMeshWall},
        {"recast_tolerance", o.mode == Mode::Hybrid ? o.improvements.recastTolerance : 0.0f},
        {"recast_share", t.recastShare},
        {"recast_share_max", t.recastShareMax},
        {"speedup_v", speedup(t.tStereo, t.tLeft, t.tRight)},
        {"speedup_v_frame_mean", t.vFrameMean},
        {"speedup_v_frame_median", t.vFrameMedian},
        {"dssim", t.dssimMean},
        {"dssim_max", t.dssimMax},
        {"holes_25", t.holes25Mean},
        {"holes_25_max", t.holes25Max},
        {"holes_10", t.holes10Mean},
        {"holes_10_max", t.holes10Max},
        {"overlapping_writes", t.overlaps},
        {"validation_messages", ctx.validationMessages()},
        {"per_frame", t.perFrame},
    };
    s.update(rigJson(job, renderer));
    s.update(sceneJson(job));
    return s;
}

void printReport(const Job& job, const Renderer& renderer, const Totals& t, std::ostream& log) {
    const JobOptions& o = job.o;
    double v = speedup(t.tStereo, t.tLeft, t.tRight);
    log << std::fixed << std::setprecision(2);
    log << "stereocast: " << modeName(o.mode) << ", " << job.rig.width() << "x" << job.rig.height()
        << " per eye, " << job.scene.volume.name << ", " << o.frames << " frame(s)\n";
    log << "  two-pass   left " << t.tLeft << " ms   right " << t.tRight << " ms\n";
    if (o.mode == Mode::Fused) {
        log << "  fused      " << t.tStereo << " ms (one dispatch, " << renderer.fusedSharedBytes()
            << " B shared memory per workgroup, no layer array)\n";
        log << std::setprecision(4) << "  V = " << v << "   DSSIM mean " << t.dssimMean << " max "
            << t.dssimMax << "\n";
    }
    if (usesLayers(o.mode)) {
        log << "  layers     clear " << t.tClear << " ms   cast+reproject " << t.tCast << " ms   composite "
            << t.tComposite << " ms";
        if (o.mode == Mode::Hybrid)
            log << "   recast " << t.tRecast << " ms (" << std::setprecision(1) << 100.0 * t.recastShare
                << "% of the pixels)" << std::setprecision(2);
        log << "   stereo " << t.tStereo << " ms\n";
        if (!job.meshes.empty()) {
            std::size_t triangles = 0;
            for (const auto& m : job.meshes)
                triangles += m.triangles();
            log << "  meshes     " << job.meshes.size() << " file(s), " << triangles
                << " triangles, surface pass " << t.tMesh << " ms on the GPU clock, " << t.tMeshWall
                << " ms wall clock submitted alone (both eyes)\n";
        }
        log << std::setprecision(4) << "  V = " << v << "   DSSIM mean " << t.dssimMean << " max "
            << t.dssimMax << "   L = " << job.rig.layers() << " (" << std::setprecision(1)
            << double(renderer.layerMemoryBytes()) / 1048576.0 << " MiB)\n";
    }
    if (o.mode != Mode::TwoPass)
        log << std::setprecision(3) << "  holes      " << 100.0 * t.holes25Mean
            << "% of lit pixels off by > 0.25 (max " << 100.0 * t.holes25Max << "%), "
            << 100.0 * t.holes10Mean << "% by > 0.1\n";
    if (o.writeImages)
        log << "  wrote " << o.out.string() << "/{left,right,sbs}.png, EXRs and summary.json\n";
}

// A job at W x H per eye holds about 4 device images (RGBA16F) and 6 host images (RGBA32F: left,
// right, reference, the DSSIM map and the PNG/EXR encodings' copies) per pixel: refused before
// anything is loaded when that passes half this machine's memory (16384^2 would take 32 GiB).
void checkJobMemory(const JobOptions& o, const stereo::HmdProfile& profile) {
    double pixels =
        double(o.rig.width.value_or(profile.width)) * double(o.rig.height.value_or(profile.height));
    double bytes = pixels * (4.0 * 8.0 + 6.0 * 16.0);
    double memory = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
    if (memory > 0 && bytes > 0.5 * memory)
        deviceLimitError("the per-eye size " + std::to_string(o.rig.width.value_or(profile.width)) + "x" +
                         std::to_string(o.rig.height.value_or(profile.height)) +
                         " (--width, --height) needs about " + std::to_string(int(bytes / double(1 << 30))) +
                         " GiB for its images (device and host copies) but this machine has " +
                         std::to_string(int(memory / double(1 << 30))) +
                         " GiB of memory; render at a smaller size");
}

Job prepareJob(const JobOptions& o, std::ostream& log) {
    if (o.frames < 1 || o.frames > 100000) inputError("--frames must lie in 1..100000");
    if (o.repeat < 1 || o.repeat > 1000) inputError("--repeat must lie in 1..1000");
    if (o.mode != Mode::TwoPass && ((o.rig.width && *o.rig.width < 8) || (o.rig.height && *o.rig.height < 8)))
        inputError("--width and --height must be at least 8 in a stereo mode: DSSIM compares 8x8 windows");
    stereo::HmdProfile profile = stereo::loadHmdProfile(o.hmd);
    checkJobMemory(o, profile);
    LoadedScene scene =
        loadScene({.volume = o.volume, .tf = o.tf, .window = o.window, .maxDim = o.maxDim, .quiet = o.quiet});
    FrameOptions frame = o.frame;
    frame.window = scene.window;
    if (!o.shadingGiven) frame.shading.model = scene.look.shade ? ShadingModel::Phong : ShadingModel::None;
    if (o.frameContent) frame.content = visibleBounds(scene.volume, scene.tf, scene.window);
    if (!o.quiet) log << "stereocast: " << describeFirstLook(scene, frame.shading, o.shadingGiven) << "\n";
    std::vector<mesh::Mesh> meshes;
    for (const auto& file : o.meshes) {
        meshes.push_back(mesh::loadGltf(file, o.meshUnits));
        for (const auto& w : meshes.back().warnings)
            if (!o.quiet) log << "stereocast: " << file.string() << ": " << w << "\n";
    }
    frame.surfaces = !meshes.empty();
    Job job{o,
            std::move(scene),
            frame,
            stereo::StereoRig(std::move(profile), o.rig),
            o.mode != Mode::TwoPass,
            std::move(meshes)};
    if (o.explain) log << job.rig.explain();
    if (!job.rig.layersFromEstimate() && job.rig.layers() < job.rig.estimatedLayers())
        log << "stereocast: warning: " << job.rig.layers() << " layers are below the estimate of "
            << job.rig.estimatedLayers() << " for h = " << job.rig.nearPlane()
            << " m: rays will overwrite each other's segments\n";
    return job;
}

} // namespace

JobResult runRenderJob(const JobOptions& o, std::ostream& log) {
    Job job = prepareJob(o, log);
    gpu::Context ctx({.validation = o.validation, .device = o.device, .quiet = o.quiet});
    PipelineCache pipelines(ctx);
    VolumeScene scene(ctx, job.scene.volume, job.scene.tf);
    auto options = rendererOptionsFor(job.rig, usesLayers(o.mode), o.mode == Mode::Fused, o.layerInit,
                                      o.countOverlap || debug::countOverlapFromEnv());
    options.surfaces = !job.meshes.empty();
    std::optional<SurfaceScene> surfaces;
    if (options.surfaces) surfaces.emplace(ctx, job.meshes);
    Renderer renderer(ctx, pipelines, scene, options);
    renderer.setImprovements(o.improvements);
    if (surfaces) renderer.setSurfaces(&*surfaces);
    if (o.writeImages) {
        std::error_code ec;
        std::filesystem::create_directories(o.out, ec);
        if (ec) inputError(o.out.string() + ": cannot create the output folder (" + ec.message() + ")");
    }
    JobResult result;
    FirstFrame first;
    // Every file of the run is staged and replaces the previous run's files only when all are written.
    io::OutputBatch outputs;
    for (std::uint32_t f = 0; f < o.frames; ++f)
        result.frames.push_back(renderFrame(job, renderer, f, first, outputs));
    if (o.writeImages) writeImages(outputs, o, first, job.stereo);
    Totals t = totals(result.frames, job.stereo, double(job.rig.width()) * double(job.rig.height()));
    result.summary = summaryJson(job, ctx, renderer, t);
    if (o.writeImages) {
        // manifest.json names this run's files; a reader checks them against it (io::checkManifest).
        std::string runId = io::newRunId();
        result.summary["run_id"] = runId;
        outputs.setManifest(o.out / "manifest.json", runId);
        result.summaryPath = o.out / "summary.json";
        // File names need not be UTF-8 (a volume's path, say): invalid bytes become U+FFFD rather
        // than an exception that loses the summary.
        outputs.add(result.summaryPath,
                    result.summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
        // A sequence replaces an earlier one whole: frames past this run's last are the earlier run's.
        outputs.commit([&] { removeStaleFrames(o.out, o.sequence ? o.frames : 0); });
    }
    if (!o.quiet) printReport(job, renderer, t, log);
    return result;
}

} // namespace sc::render
