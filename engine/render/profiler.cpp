#include "render/profiler.hpp"
#include "metrics/dssim.hpp"
#include "metrics/holes.hpp"
#include "render/profile_report.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sc::render {
namespace {

std::string shadingLabel(const ShadingOptions& s) {
    std::string label = shadingModelName(s.model);
    if (s.model == ShadingModel::Random) label.append("-").append(std::to_string(s.samples));
    return label;
}

// What the whole sweep shares: the device, its pipelines, the profile, the progress bar and the trace.
struct Sweep {
    const ProfileOptions& po;
    const gpu::Context& ctx;
    PipelineCache& pipelines;
    stereo::HmdProfile profile;
    std::size_t done = 0, total = 0;
    nlohmann::json trace = nlohmann::json::array();

    void progress(const std::string& what) {
        ++done;
        if (po.quiet) return;
        int width = 30, filled = total ? int(double(done) / double(total) * width) : width;
        std::fprintf(stderr, "\r[%s%s] %3zu/%zu %-48s", std::string(std::size_t(filled), '#').c_str(),
                     std::string(std::size_t(width - filled), '.').c_str(), done, total, what.c_str());
        std::fflush(stderr);
    }
};

// One dataset at one size and L: the rig and the renderer (resized, never rebuilt with its scene).
struct Setting {
    const BenchDataset& dataset;
    const LoadedScene& scene; // volume, TF and display window, as render and preview load them
    const stereo::StereoRig& rig;
    Renderer& renderer;
};

// One frame: every variant `repeat` times, interleaved with the baseline, the order rotating from
// frame to frame; each keeps its fastest run (interference only adds time).
std::vector<FrameSample> measureFrame(Sweep& s, const Setting& st,
                                      const std::vector<const BenchVariant*>& variants,
                                      const FrameSetup& setup, std::uint32_t f, double angle) {
    const BenchConfig& c = s.po.config;
    auto run = [&](const BenchVariant* v) {
        if (v) st.renderer.setImprovements(v->improvements);
        return st.renderer.render(v ? v->mode : Mode::TwoPass, setup);
    };
    if (f == 0)
        for (std::uint32_t w = 0; w < c.warmup; ++w) {
            run(nullptr);
            for (const auto* v : variants)
                run(v);
        }
    std::size_t n = variants.size() + 1;
    FrameTimes two;
    std::vector<FrameTimes> best(variants.size());
    std::vector<ImageRGBA> rights(variants.size());
    for (std::uint32_t r = 0; r < c.repeat; ++r)
        for (std::size_t q = 0; q < n; ++q) {
            std::size_t idx = (q + f + r) % n; // 0: two-pass
            if (idx == 0) {
                FrameTimes t2 = run(nullptr);
                if (r == 0 || t2.leftMs + t2.rightMs < two.leftMs + two.rightMs) two = t2;
            } else {
                FrameTimes tl = run(variants[idx - 1]);
                if (r == 0 || tl.stereoMs < best[idx - 1].stereoMs) best[idx - 1] = tl;
                if (r + 1 == c.repeat) rights[idx - 1] = st.renderer.readRight(variants[idx - 1]->mode);
            }
        }
    ImageRGBA reference = st.renderer.readRight(Mode::TwoPass);
    std::vector<FrameSample> out;
    for (std::size_t vi = 0; vi < variants.size(); ++vi) {
        auto h = metrics::holes(rights[vi], reference);
        out.push_back({.frame = f,
                       .angleDeg = angle,
                       .twoPass = two,
                       .stereo = best[vi],
                       .dssim = metrics::dssim(rights[vi], reference).dssim,
                       .holes25 = h.over25,
                       .holes10 = h.over10});
    }
    return out;
}

// All frames of one shading and skipping setting: one run per variant that can take it.
void measureShading(Sweep& s, const Setting& st, const ShadingOptions& sh, bool skip,
                    std::vector<ProfileRun>& runs) {
    const BenchConfig& c = s.po.config;
    std::vector<const BenchVariant*> variants; // sub-pixel cannot run with skipping: left out there
    for (const auto& v : c.variants)
        if (!(skip && v.mode == Mode::Fused && v.improvements.subpixel)) variants.push_back(&v);
    std::size_t first = runs.size();
    for (const auto* v : variants)
        runs.push_back({.dataset = st.dataset.name,
                        .width = st.rig.width(),
                        .height = st.rig.height(),
                        .layers = st.rig.layers(),
                        .variant = *v,
                        .shading = sh,
                        .skipEmpty = skip,
                        .nearPlane = st.rig.nearPlane()});
    for (std::uint32_t f = 0; f < c.frames; ++f) {
        FrameOptions fo{
            .angleDeg = 360.0 * f / c.frames, .window = st.scene.window, .skipEmpty = skip, .shading = sh};
        auto samples = measureFrame(s, st, variants, makeFrame(st.rig, st.scene.volume, fo), f, fo.angleDeg);
        for (std::size_t vi = 0; vi < samples.size(); ++vi)
            runs[first + vi].frames.push_back(samples[vi]);
        if (s.trace.empty()) s.trace = traceEvents(runs, first, st.dataset.name);
        s.progress(st.dataset.name + " " + std::to_string(st.rig.width()) + " L" +
                   std::to_string(st.rig.layers()) + " " + shadingLabel(sh) + (skip ? " skip" : "") +
                   " frame " + std::to_string(f + 1));
    }
    for (std::size_t i = first; i < runs.size(); ++i) {
        ProfileRun& r = runs[i];
        bool layersMode = usesLayers(r.variant.mode);
        r.layerBytes = layersMode ? st.renderer.layerMemoryBytes() : 0;
        r.spanBytes = layersMode ? st.renderer.spanMemoryBytes() : 0;
        r.extraBytes = st.renderer.extraMemoryBytes(r.variant.mode);
        r.sharedBytes = layersMode ? 0u : st.renderer.fusedSharedBytes();
        r.finish();
    }
}

stereo::StereoRig benchRig(const stereo::HmdProfile& profile, glm::uvec2 size, std::uint32_t L) {
    stereo::RigOptions ro;
    ro.width = size.x;
    ro.height = size.y;
    ro.layers = L; // h from eq. 9 for L
    return stereo::StereoRig(profile, ro);
}

// The per-eye sizes of the sweep: square resolutions, or scales of the profile's own size.
std::vector<glm::uvec2> sweepSizes(const BenchConfig& c, const stereo::HmdProfile& profile) {
    std::vector<glm::uvec2> sizes;
    if (c.scales.empty())
        for (std::uint32_t res : c.resolutions)
            sizes.push_back(glm::uvec2(res));
    for (double s : c.scales)
        sizes.push_back(glm::uvec2(std::max(16u, std::uint32_t(std::lround(s * profile.width))),
                                   std::max(16u, std::uint32_t(std::lround(s * profile.height)))));
    return sizes;
}

// A dataset's one renderer, at the options of the next setting: created once, resized after, so
// the scene and the pipelines outlive the size and L loop.
void sized(std::unique_ptr<Renderer>& renderer, Sweep& s, VolumeScene& scene,
           const RendererOptions& options) {
    if (renderer)
        renderer->resize(options);
    else
        renderer = std::make_unique<Renderer>(s.ctx, s.pipelines, scene, options);
}

void measureDataset(Sweep& s, const BenchDataset& d, std::vector<ProfileRun>& runs) {
    const BenchConfig& c = s.po.config;
    bool anyFused = std::any_of(c.variants.begin(), c.variants.end(),
                                [](const BenchVariant& v) { return v.mode == Mode::Fused; });
    LoadedScene loaded =
        loadScene({.volume = d.source, .tf = d.tf, .quiet = true}); // the sweep has its own bar
    VolumeScene scene(s.ctx, loaded.volume, loaded.tf);
    std::unique_ptr<Renderer> renderer;
    for (glm::uvec2 size : sweepSizes(c, s.profile))
        for (std::uint32_t L : c.layers) {
            stereo::StereoRig rig = benchRig(s.profile, size, L);
            RendererOptions ro = rendererOptionsFor(rig, true, anyFused, c.layerInit);
            sized(renderer, s, scene, ro);
            Setting setting{d, loaded, rig, *renderer};
            for (const auto& sh : c.shading)
                for (bool skip : c.skipEmpty)
                    measureShading(s, setting, sh, skip, runs);
        }
}

// Fig. 11: overhead of clear and composite against L (clear init so the clear is measured).
std::vector<OverheadRow> measureOverhead(Sweep& s, const BenchDataset& d) {
    const BenchConfig& c = s.po.config;
    std::vector<OverheadRow> rows;
    if (c.overheadLayers.empty()) return rows;
    LoadedScene loaded = loadScene({.volume = d.source, .tf = d.tf, .quiet = true});
    const Volume& volume = loaded.volume;
    VolumeScene scene(s.ctx, volume, loaded.tf);
    std::unique_ptr<Renderer> renderer;
    for (std::uint32_t res : c.overheadResolutions)
        for (std::uint32_t L : c.overheadLayers) {
            stereo::StereoRig rig = benchRig(s.profile, glm::uvec2(res), L);
            RendererOptions ro = rendererOptionsFor(rig, true, false, LayerInit::Clear);
            sized(renderer, s, scene, ro);
            std::vector<double> clear, composite;
            for (std::uint32_t f = 0; f < c.overheadFrames; ++f) {
                FrameSetup setup = makeFrame(rig, volume, {.angleDeg = 360.0 * f / c.overheadFrames});
                if (f == 0) renderer->render(Mode::Layers, setup);
                auto lay = renderer->render(Mode::Layers, setup);
                clear.push_back(lay.clearMs);
                composite.push_back(lay.compositeMs);
                s.progress("overhead " + std::to_string(res) + " L" + std::to_string(L));
            }
            rows.push_back(
                {res, L, stat(clear).median, stat(composite).median, renderer->layerMemoryBytes()});
        }
    return rows;
}

} // namespace

Stat stat(std::vector<double> v) {
    Stat s;
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    std::size_t n = v.size();
    s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    s.min = v.front();
    s.max = v.back();
    return s;
}

void ProfileRun::finish() {
    std::vector<double> l, r, st, cl, ca, co, rc, v;
    dssimMean = dssimMax = holes25Mean = holes25Max = holes10Mean = holes10Max = recastShare = 0;
    for (const auto& f : frames) {
        l.push_back(f.twoPass.leftMs), r.push_back(f.twoPass.rightMs), st.push_back(f.stereo.stereoMs);
        cl.push_back(f.stereo.clearMs), ca.push_back(f.stereo.castMs), co.push_back(f.stereo.compositeMs);
        rc.push_back(f.stereo.recastMs);
        recastShare +=
            double(f.stereo.recastPixels) / (double(width) * double(height) * double(frames.size()));
        v.push_back(f.speedup());
        dssimMean += f.dssim / double(frames.size());
        dssimMax = std::max(dssimMax, f.dssim);
        holes25Mean += f.holes25 / double(frames.size()), holes10Mean += f.holes10 / double(frames.size());
        holes25Max = std::max(holes25Max, f.holes25), holes10Max = std::max(holes10Max, f.holes10);
    }
    left = stat(l), right = stat(r), stereo = stat(st), clear = stat(cl), cast = stat(ca),
    composite = stat(co), recast = stat(rc);
    vFrames = stat(v);
    speedupV = speedup(stereo.median, left.median, right.median);
}

nlohmann::json runProfile(const ProfileOptions& po, std::ostream& log) {
    const BenchConfig& c = po.config;
    std::error_code ec;
    std::filesystem::create_directories(po.out, ec);
    if (ec) inputError(po.out.string() + ": cannot create the output folder (" + ec.message() + ")");
    gpu::Context ctx({.validation = po.validation, .device = po.device, .quiet = po.quiet});
    PipelineCache pipelines(ctx);
    Sweep sweep{po, ctx, pipelines, stereo::loadHmdProfile(c.hmd)};

    std::vector<BenchDataset> datasets;
    for (const auto& d : c.datasets) {
        if (d.optional && !isBuiltinVolume(d.source.spec) && !std::filesystem::exists(d.source.spec)) {
            log << "stereocast-profile: skipping " << d.name << " (" << d.source.spec << " not found)\n";
            continue;
        }
        datasets.push_back(d);
    }
    if (datasets.empty()) inputError(c.name + ": no dataset is available");
    sweep.total = datasets.size() * sweepSizes(c, sweep.profile).size() * c.layers.size() * c.shading.size() *
                      c.skipEmpty.size() * c.frames +
                  c.overheadResolutions.size() * c.overheadLayers.size() * c.overheadFrames;
    std::vector<ProfileRun> runs;
    for (const auto& d : datasets)
        measureDataset(sweep, d, runs);
    std::vector<OverheadRow> overhead = measureOverhead(sweep, datasets.front());
    if (!po.quiet) std::fprintf(stderr, "\n");

    ProfileReport report{c, datasets, ctx.deviceName(), ctx.driverInfo(), runs, overhead, sweep.trace};
    writeProfileFiles(report, po.out);
    if (!po.quiet) printProfileTable(report, po.out, log);
    return profileSummaryJson(report);
}

} // namespace sc::render
