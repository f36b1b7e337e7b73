#include "render/job.hpp"
#include "io/image_io.hpp"
#include "metrics/dssim.hpp"
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <numeric>

namespace sc::render {

std::string defaultTransferFunction(const Volume& v) {
    if (v.name == "phantom" || v.name == "sphere" || v.name == "marschner-lobb") return "phantom";
    return "grayscale";
}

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
        for (const auto& r : runs) v.push_back(r.*m);
        return median(v);
    };
    FrameTimes t;
    t.leftMs = pick(&FrameTimes::leftMs);
    t.rightMs = pick(&FrameTimes::rightMs);
    t.clearMs = pick(&FrameTimes::clearMs);
    t.castMs = pick(&FrameTimes::castMs);
    t.compositeMs = pick(&FrameTimes::compositeMs);
    t.stereoMs = pick(&FrameTimes::stereoMs);
    t.overlappingWrites = runs.empty() ? 0 : runs.back().overlappingWrites;
    return t;
}

nlohmann::json tangentsJson(const stereo::Tangents& t) {
    // Reported the way OpenVR and OpenXR state them (y up).
    return {{"left", t.left}, {"right", t.right}, {"up", -t.top}, {"down", -t.bottom}};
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

JobResult runRenderJob(const JobOptions& o, std::ostream& log) {
    if (o.frames < 1 || o.frames > 100000) inputError("--frames must lie in 1..100000");
    if (o.repeat < 1 || o.repeat > 1000) inputError("--repeat must lie in 1..1000");
    Volume volume = loadJobVolume(o.volume, o.maxDim, o.quiet);
    std::string tfName = o.tf.empty() ? defaultTransferFunction(volume) : o.tf;
    TransferFunction tf = TransferFunction::load(tfName);
    FrameOptions frameOptions = o.frame;
    frameOptions.window = chooseWindow(o.window, tf, volume);
    stereo::StereoRig rig(stereo::loadHmdProfile(o.hmd), o.rig);
    if (o.explain) log << rig.explain();
    if (!rig.layersFromEstimate() && rig.layers() < rig.estimatedLayers())
        log << "stereocast: warning: " << rig.layers() << " layers are below the estimate of " << rig.estimatedLayers()
            << " for h = " << rig.nearPlane() << " m: rays will overwrite each other's segments\n";

    gpu::Context ctx({.validation = o.validation, .device = o.device, .quiet = o.quiet});
    bool layers = o.mode == Mode::Layers, stereo = o.mode != Mode::TwoPass;
    auto bound = rig.boundingWindow();
    Renderer renderer(ctx, volume, tf,
                      {.width = rig.width(), .height = rig.height(), .layers = layers ? rig.layers() : 0,
                       .castColumns = std::uint32_t(bound.castEnd - bound.castBegin),
                       .layerInit = o.layerInit, .countOverlap = o.countOverlap,
                       .maxWindow = o.mode == Mode::Fused ? std::uint32_t(bound.hi - bound.lo + 1) : 0u});
    renderer.setImprovements(o.improvements);
    if (o.writeImages) {
        std::error_code ec;
        std::filesystem::create_directories(o.out, ec);
        if (ec) inputError(o.out.string() + ": cannot create the output folder (" + ec.message() + ")");
    }

    JobResult result;
    ImageRGBA firstLeft, firstRight, firstReference;
    metrics::DssimResult firstDssim;
    for (std::uint32_t f = 0; f < o.frames; ++f) {
        FrameOptions fo = frameOptions;
        fo.angleDeg = o.frame.angleDeg + 360.0 * double(f) / double(o.frames);
        FrameSetup setup = makeFrame(rig, volume, fo);
        if (f == 0) { // warm-up: first dispatches pay for lazy driver work
            renderer.render(Mode::TwoPass, setup);
            if (stereo) renderer.render(o.mode, setup);
        }
        std::vector<FrameTimes> two, lay;
        // Interleave the variants run by run, alternating which goes first from frame to frame, so
        // drift in the machine's speed and the first-dispatch penalty hit both alike.
        for (std::uint32_t r = 0; r < o.repeat; ++r) {
            bool twoFirst = (f + r) % 2 == 0 || !stereo;
            if (twoFirst) two.push_back(renderer.render(Mode::TwoPass, setup));
            if (stereo) lay.push_back(renderer.render(o.mode, setup));
            if (!twoFirst) two.push_back(renderer.render(Mode::TwoPass, setup));
        }
        ImageRGBA left = renderer.readLeft(), reference = renderer.readRight(Mode::TwoPass), right;
        if (stereo) right = renderer.readRight(o.mode);
        FrameRecord rec;
        rec.angleDeg = fo.angleDeg;
        rec.twoPass = medianTimes(two);
        if (stereo) {
            rec.stereo = medianTimes(lay);
            rec.overlappingWrites = rec.stereo.overlappingWrites;
            auto d = metrics::dssim(right, reference);
            rec.dssim = d.dssim;
            if (f == 0) firstDssim = std::move(d);
        } else {
            right = reference;
        }
        if (o.writeImages && o.sequence) {
            char name[64];
            std::snprintf(name, sizeof name, "sbs_%04u.png", f);
            io::writePng(o.out / name, io::sideBySide(left, right));
        }
        if (f == 0) {
            if (layers && o.dumpLayers && o.writeImages) io::writeMultiPartExr(o.out / "layers.exr", renderer.readLayers());
            firstLeft = std::move(left);
            firstRight = std::move(right);
            firstReference = std::move(reference);
        }
        result.frames.push_back(rec);
        if (o.frames > 1 && !o.quiet) {
            std::fprintf(stderr, "\rstereocast: frame %u/%u  angle %6.1f  dssim %.4f", f + 1, o.frames, fo.angleDeg,
                         rec.dssim);
            if (f + 1 == o.frames) std::fprintf(stderr, "\n");
        }
    }
    if (o.writeImages) {
        io::writePng(o.out / "left.png", firstLeft);
        io::writePng(o.out / "right.png", firstRight);
        io::writeExr(o.out / "left.exr", firstLeft);
        io::writeExr(o.out / "right.exr", firstRight);
        io::writePng(o.out / "sbs.png", io::sideBySide(firstLeft, firstRight));
        if (o.reference) {
            io::writePng(o.out / "right_reference.png", firstReference);
            io::writeExr(o.out / "right_reference.exr", firstReference);
        }
        if (stereo) io::writePng(o.out / "dssim.png", metrics::dssimHeatmap(firstDssim));
    }

    // Summary: means over frames of the per-frame medians.
    auto mean = [&](auto get) {
        double s = 0;
        for (const auto& r : result.frames) s += get(r);
        return s / double(result.frames.size());
    };
    double tLeft = mean([](const FrameRecord& r) { return r.twoPass.leftMs; });
    double tRight = mean([](const FrameRecord& r) { return r.twoPass.rightMs; });
    double tStereo = stereo ? mean([](const FrameRecord& r) { return r.stereo.stereoMs; }) : tLeft + tRight;
    double dssimMean = mean([](const FrameRecord& r) { return r.dssim; });
    double dssimMax = 0;
    std::uint32_t overlaps = 0;
    std::vector<double> vs;
    nlohmann::json frames = nlohmann::json::array();
    for (const auto& r : result.frames) {
        dssimMax = std::max(dssimMax, r.dssim);
        overlaps = std::max(overlaps, r.overlappingWrites);
        double st = stereo ? r.stereo.stereoMs : r.twoPass.leftMs + r.twoPass.rightMs;
        double v = speedup(st, r.twoPass.leftMs, r.twoPass.rightMs);
        vs.push_back(v);
        frames.push_back({{"angle_deg", r.angleDeg}, {"t_left_ms", r.twoPass.leftMs}, {"t_right_ms", r.twoPass.rightMs},
                          {"t_stereo_ms", st}, {"t_clear_ms", r.stereo.clearMs}, {"t_cast_layers_ms", r.stereo.castMs},
                          {"t_composite_ms", r.stereo.compositeMs}, {"speedup_v", v}, {"dssim", r.dssim},
                          {"overlapping_writes", r.overlappingWrites}});
    }
    glm::dvec3 centre(0.0, 0.0, rig.distance());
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
        {"hmd", rig.profile().name},
        {"width", rig.width()},
        {"height", rig.height()},
        {"layers", layers ? rig.layers() : 0},
        {"layers_estimate", rig.estimatedLayers()},
        {"focal_length_m", rig.nearPlane()},
        {"near_plane_m", rig.nearPlane()},
        {"eye_distance_m", rig.eyeDistance()},
        {"pixel_range", rig.pixelRange()},
        {"pixels_per_tangent", rig.pixelsPerTangent()},
        {"principal_shift", rig.principalShift()},
        {"window", {{"lo", bound.lo}, {"hi", bound.hi}, {"cast_begin", bound.castBegin}, {"cast_end", bound.castEnd}}},
        {"tangents", {{"left", tangentsJson(rig.tangents(0))}, {"right", tangentsJson(rig.tangents(1))}}},
        {"volume", {{"name", volume.name}, {"dims", {volume.dims.x, volume.dims.y, volume.dims.z}},
                    {"spacing", {volume.spacing.x, volume.spacing.y, volume.spacing.z}},
                    {"type", voxelTypeName(volume.sourceType)}, {"value_range", {volume.valueMin, volume.valueMax}}}},
        {"transfer_function", tf.name()},
        {"shading", shadingModelName(o.frame.shading.model)},
        {"shading_samples", extraSamples(o.frame.shading)},
        {"volume_center_m", {centre.x, centre.y, centre.z}},
        {"volume_radius_m", rig.radius()},
        {"step_m", makeFrame(rig, volume, frameOptions).stepMetres},
        {"display_window", frameOptions.window ? nlohmann::json{(*frameOptions.window)[0], (*frameOptions.window)[1]} : nlohmann::json()},
        {"oriented", volume.oriented},
        {"frames", o.frames},
        {"repeat", o.repeat},
        {"t_left_ms", tLeft},
        {"t_right_ms", tRight},
        {"t_stereo_ms", tStereo},
        {"t_clear_ms", mean([](const FrameRecord& r) { return r.stereo.clearMs; })},
        {"t_cast_layers_ms", mean([](const FrameRecord& r) { return r.stereo.castMs; })},
        {"t_composite_ms", mean([](const FrameRecord& r) { return r.stereo.compositeMs; })},
        {"speedup_v", speedup(tStereo, tLeft, tRight)},
        {"speedup_v_frame_mean", std::accumulate(vs.begin(), vs.end(), 0.0) / double(vs.size())},
        {"speedup_v_frame_median", median(vs)},
        {"dssim", dssimMean},
        {"dssim_max", dssimMax},
        {"overlapping_writes", overlaps},
        {"layer_memory_bytes", renderer.layerMemoryBytes()},
        {"span_memory_bytes", renderer.spanMemoryBytes()},
        {"extra_memory_bytes", renderer.extraMemoryBytes()},
        {"layer_memory_bytes_formula", layers ? rig.layerMemoryBytes() : 0},
        {"validation_messages", ctx.validationMessages()},
        {"per_frame", frames},
    };
    result.summary = std::move(s);
    if (o.writeImages) {
        result.summaryPath = o.out / "summary.json";
        std::ofstream(result.summaryPath) << std::setw(2) << result.summary << "\n";
    }
    if (!o.quiet) {
        log << std::fixed << std::setprecision(2);
        log << "stereocast: " << modeName(o.mode) << ", " << rig.width() << "x" << rig.height() << " per eye, "
            << volume.name << ", " << o.frames << " frame(s)\n";
        log << "  two-pass   left " << tLeft << " ms   right " << tRight << " ms\n";
        if (o.mode == Mode::Fused) {
            log << "  fused      " << tStereo << " ms (one dispatch, " << renderer.fusedSharedBytes()
                << " B shared memory per workgroup, no layer array)\n";
            log << std::setprecision(4) << "  V = " << speedup(tStereo, tLeft, tRight) << "   DSSIM mean " << dssimMean
                << " max " << dssimMax << "\n";
        }
        if (layers) {
            log << "  layers     clear " << result.summary["t_clear_ms"].get<double>() << " ms   cast+reproject "
                << result.summary["t_cast_layers_ms"].get<double>() << " ms   composite "
                << result.summary["t_composite_ms"].get<double>() << " ms   stereo " << tStereo << " ms\n";
            log << std::setprecision(4) << "  V = " << speedup(tStereo, tLeft, tRight) << "   DSSIM mean " << dssimMean
                << " max " << dssimMax << "   L = " << rig.layers() << " (" << std::setprecision(1)
                << double(renderer.layerMemoryBytes()) / 1048576.0 << " MiB)\n";
        }
        if (o.writeImages) log << "  wrote " << o.out.string() << "/{left,right,sbs}.png, EXRs and summary.json\n";
    }
    return result;
}

} // namespace sc::render
