#include "render/profiler.hpp"
#include "io/config.hpp"
#include "io/svg_plot.hpp"
#include "metrics/dssim.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

namespace sc::render {
namespace {

std::uint32_t uintField(const nlohmann::json& j, const char* key, std::uint32_t def, std::uint32_t lo,
                        std::uint32_t hi, const std::string& src) {
    if (!j.contains(key)) return def;
    if (!j[key].is_number_unsigned() || j[key].get<std::uint64_t>() < lo || j[key].get<std::uint64_t>() > hi)
        inputError(src + ": \"" + key + "\" must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
    return j[key].get<std::uint32_t>();
}

std::vector<std::uint32_t> uintList(const nlohmann::json& j, const char* key, std::vector<std::uint32_t> def,
                                    std::uint32_t lo, std::uint32_t hi, const std::string& src) {
    if (!j.contains(key)) return def;
    if (!j[key].is_array() || j[key].empty()) inputError(src + ": \"" + key + "\" must be a non-empty array");
    std::vector<std::uint32_t> out;
    for (const auto& v : j[key]) {
        if (!v.is_number_unsigned() || v.get<std::uint64_t>() < lo || v.get<std::uint64_t>() > hi)
            inputError(src + ": \"" + key + "\" entries must be integers in " + std::to_string(lo) + ".." +
                       std::to_string(hi));
        out.push_back(v.get<std::uint32_t>());
    }
    return out;
}

// Relative volume paths resolve against the working directory, then the source tree.
std::string resolveVolume(const std::string& spec) {
    if (isBuiltinVolume(spec) || std::filesystem::path(spec).is_absolute() || std::filesystem::exists(spec)) return spec;
    auto p = std::filesystem::path(STEREOCAST_SOURCE_DIR) / spec;
    return std::filesystem::exists(p) ? p.string() : spec;
}

struct Stat {
    double median = 0, min = 0, max = 0;
};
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

std::string shadingLabel(const ShadingOptions& s) {
    return std::string(shadingModelName(s.model)) + (s.model == ShadingModel::Random ? "-" + std::to_string(s.samples) : "");
}

void progress(bool quiet, std::size_t done, std::size_t total, const std::string& what) {
    if (quiet) return;
    int width = 30, filled = total ? int(double(done) / double(total) * width) : width;
    std::fprintf(stderr, "\r[%s%s] %3zu/%zu %-48s", std::string(std::size_t(filled), '#').c_str(),
                 std::string(std::size_t(width - filled), '.').c_str(), done, total, what.c_str());
    std::fflush(stderr);
}

// A rig for res^2 and L layers (h from eq. 9) and a renderer sized for it.
struct Bench {
    stereo::StereoRig rig;
    std::unique_ptr<Renderer> renderer;
};
Bench makeBench(const gpu::Context& ctx, const stereo::HmdProfile& profile, const Volume& volume,
                const TransferFunction& tf, std::uint32_t res, std::uint32_t L, LayerInit init, bool fused) {
    stereo::RigOptions ro;
    ro.width = ro.height = res;
    ro.layers = L;
    stereo::StereoRig rig(profile, ro);
    auto bound = rig.boundingWindow();
    auto renderer = std::make_unique<Renderer>(
        ctx, volume, tf,
        RendererOptions{.width = res, .height = res, .layers = L,
                        .castColumns = std::uint32_t(bound.castEnd - bound.castBegin), .layerInit = init,
                        .maxWindow = fused ? std::uint32_t(bound.hi - bound.lo + 1) : 0u});
    return {std::move(rig), std::move(renderer)};
}

} // namespace

BenchConfig benchConfigFromParsed(const nlohmann::json& j, const std::string& src);

BenchConfig loadBenchConfig(const std::string& nameOrPath) {
    const std::string& src = nameOrPath;
    nlohmann::json j = config::parseObject(config::loadText("bench", nameOrPath, "benchmark config"), src,
                                           "benchmark config");
    return config::interpret(src, [&] { return benchConfigFromParsed(j, src); });
}

BenchConfig benchConfigFromParsed(const nlohmann::json& j, const std::string& src) {
    BenchConfig c;
    c.name = j.value("name", src);
    c.hmd = j.value("hmd", "paper");
    c.frames = uintField(j, "frames", 50, 1, 10000, src);
    c.warmup = uintField(j, "warmup", 1, 0, 100, src);
    c.repeat = uintField(j, "repeat", 2, 1, 100, src);
    c.layerInit = parseLayerInit(j.value("layer_init", "spans"));
    c.resolutions = uintList(j, "resolutions", {512}, 16, 8192, src);
    c.layers = uintList(j, "layers", {32}, 2, 2048, src);
    if (j.contains("shading")) {
        if (!j["shading"].is_array() || j["shading"].empty()) inputError(src + ": \"shading\" must be a non-empty array");
        c.shading.clear();
        for (const auto& s : j["shading"]) {
            if (!s.is_object()) inputError(src + ": \"shading\" entries must be {\"model\": ..., \"samples\": ...}");
            ShadingOptions o;
            o.model = parseShadingModel(s.value("model", "none"));
            o.samples = uintField(s, "samples", 0, 0, 64, src);
            o.seed = uintField(s, "seed", 1, 0, 0xFFFFFFFFu, src);
            extraSamples(o); // validates
            c.shading.push_back(o);
        }
    }
    if (j.contains("variants")) {
        if (!j["variants"].is_array() || j["variants"].empty()) inputError(src + ": \"variants\" must be a non-empty array");
        c.variants.clear();
        for (const auto& v : j["variants"]) {
            if (!v.is_object() || !v.contains("mode") || !v["mode"].is_string())
                inputError(src + ": each variant needs a \"mode\" (layers or fused)");
            BenchVariant b;
            b.mode = parseMode(v["mode"].get<std::string>());
            if (b.mode == Mode::TwoPass) inputError(src + ": two-pass is the baseline of every variant, not a variant");
            b.name = v.value("name", v["mode"].get<std::string>());
            b.improvements.stereoErt = v.value("stereo_ert", true);
            b.improvements.pathCorrection = v.value("path_correction", false);
            b.improvements.subpixel = v.value("subpixel", false);
            b.improvements.fusedSpan = uintField(v, "fused_span", 0, 0, 16384, src);
            c.variants.push_back(b);
        }
    }
    if (j.contains("skip_empty")) {
        if (!j["skip_empty"].is_array() || j["skip_empty"].empty()) inputError(src + ": \"skip_empty\" must be a non-empty array");
        c.skipEmpty.clear();
        for (const auto& v : j["skip_empty"]) {
            if (!v.is_boolean()) inputError(src + ": \"skip_empty\" entries must be true or false");
            c.skipEmpty.push_back(v.get<bool>());
        }
    }
    if (!j.contains("datasets") || !j["datasets"].is_array() || j["datasets"].empty())
        inputError(src + ": needs a non-empty \"datasets\" array");
    for (const auto& d : j["datasets"]) {
        if (!d.is_object() || !d.contains("volume") || !d["volume"].is_string())
            inputError(src + ": each dataset needs a \"volume\" (built-in name or file)");
        BenchDataset b;
        b.source.spec = resolveVolume(d["volume"].get<std::string>());
        b.name = d.value("name", d["volume"].get<std::string>());
        b.tf = d.value("tf", "");
        b.optional = d.value("optional", false);
        if (d.contains("size")) b.source.builtinSize = uintField(d, "size", 0, 2, 1024, src);
        c.datasets.push_back(b);
    }
    if (j.contains("overhead")) {
        const auto& o = j["overhead"];
        c.overheadResolutions = uintList(o, "resolutions", {}, 16, 8192, src);
        c.overheadLayers = uintList(o, "layers", {}, 2, 2048, src);
        c.overheadFrames = uintField(o, "frames", 3, 1, 1000, src);
    }
    return c;
}

nlohmann::json runProfile(const ProfileOptions& po, std::ostream& log) {
    const BenchConfig& c = po.config;
    std::error_code ec;
    std::filesystem::create_directories(po.out, ec);
    if (ec) inputError(po.out.string() + ": cannot create the output folder (" + ec.message() + ")");
    gpu::Context ctx({.validation = po.validation, .device = po.device, .quiet = po.quiet});
    stereo::HmdProfile profile = stereo::loadHmdProfile(c.hmd);

    std::vector<BenchDataset> datasets;
    for (const auto& d : c.datasets) {
        if (d.optional && !isBuiltinVolume(d.source.spec) && !std::filesystem::exists(d.source.spec)) {
            log << "stereocast-profile: skipping " << d.name << " (" << d.source.spec << " not found)\n";
            continue;
        }
        datasets.push_back(d);
    }
    if (datasets.empty()) inputError(c.name + ": no dataset is available");

    bool anyFused = std::any_of(c.variants.begin(), c.variants.end(), [](const BenchVariant& v) { return v.mode == Mode::Fused; });
    std::size_t total = datasets.size() * c.resolutions.size() * c.layers.size() * c.shading.size() *
                            c.skipEmpty.size() * c.frames +
                        c.overheadResolutions.size() * c.overheadLayers.size() * c.overheadFrames;
    std::size_t done = 0;
    std::ofstream frames(po.out / "frames.csv");
    frames << "dataset,width,layers,shading,samples,skip_empty,variant,mode,frame,angle_deg,t_left_ms,t_right_ms,"
              "t_clear_ms,t_cast_layers_ms,t_composite_ms,t_stereo_ms,dssim\n";
    nlohmann::json runs = nlohmann::json::array();
    nlohmann::json trace = nlohmann::json::array();
    const char* threads = std::getenv("LP_NUM_THREADS");

    for (const auto& d : datasets) {
        Volume volume = loadVolume(d.source);
        TransferFunction tf = TransferFunction::load(d.tf.empty() ? defaultTransferFunction(volume) : d.tf);
        for (std::uint32_t res : c.resolutions)
            for (std::uint32_t L : c.layers) {
                auto [rig, rendererPtr] = makeBench(ctx, profile, volume, tf, res, L, c.layerInit, anyFused);
                Renderer& renderer = *rendererPtr;
                for (const auto& sh : c.shading)
                    for (bool skip : c.skipEmpty) {
                        // Variants that cannot run with this setting (sub-pixel with skipping) are left out.
                        std::vector<const BenchVariant*> variants;
                        for (const auto& v : c.variants)
                            if (!(skip && v.mode == Mode::Fused && v.improvements.subpixel)) variants.push_back(&v);
                        auto run = [&](const BenchVariant* v, const FrameSetup& setup) {
                            if (v) renderer.setImprovements(v->improvements);
                            return renderer.render(v ? v->mode : Mode::TwoPass, setup);
                        };
                        std::map<std::string, std::vector<double>> twoT;
                        std::vector<std::map<std::string, std::vector<double>>> t(variants.size());
                        std::vector<std::vector<double>> dssims(variants.size());
                        std::vector<nlohmann::json> perFrame(variants.size(), nlohmann::json::array());
                        for (std::uint32_t f = 0; f < c.frames; ++f) {
                            FrameOptions fo;
                            fo.angleDeg = 360.0 * f / c.frames;
                            fo.shading = sh;
                            fo.skipEmpty = skip;
                            fo.window = chooseWindow(std::nullopt, tf, volume);
                            FrameSetup setup = makeFrame(rig, volume, fo);
                            if (f == 0)
                                for (std::uint32_t w = 0; w < c.warmup; ++w) {
                                    run(nullptr, setup);
                                    for (const auto* v : variants) run(v, setup);
                                }
                            // Each variant runs `repeat` times, interleaved with the baseline, the order
                            // rotating from frame to frame; a frame keeps each variant's fastest run
                            // (interference only adds time).
                            std::size_t n = variants.size() + 1;
                            FrameTimes two;
                            std::vector<FrameTimes> best(variants.size());
                            std::vector<ImageRGBA> rights(variants.size());
                            for (std::uint32_t r = 0; r < c.repeat; ++r)
                                for (std::size_t q = 0; q < n; ++q) {
                                    std::size_t idx = (q + f + r) % n; // 0: two-pass
                                    if (idx == 0) {
                                        FrameTimes t2 = run(nullptr, setup);
                                        if (r == 0 || t2.leftMs + t2.rightMs < two.leftMs + two.rightMs) two = t2;
                                    } else {
                                        FrameTimes tl = run(variants[idx - 1], setup);
                                        if (r == 0 || tl.stereoMs < best[idx - 1].stereoMs) best[idx - 1] = tl;
                                        if (r + 1 == c.repeat) rights[idx - 1] = renderer.readRight(variants[idx - 1]->mode);
                                    }
                                }
                            ImageRGBA reference = renderer.readRight(Mode::TwoPass);
                            twoT["left"].push_back(two.leftMs);
                            twoT["right"].push_back(two.rightMs);
                            for (std::size_t vi = 0; vi < variants.size(); ++vi) {
                                const FrameTimes& lay = best[vi];
                                double ds = metrics::dssim(rights[vi], reference).dssim;
                                auto& tv = t[vi];
                                tv["clear"].push_back(lay.clearMs);
                                tv["cast"].push_back(lay.castMs);
                                tv["composite"].push_back(lay.compositeMs);
                                tv["stereo"].push_back(lay.stereoMs);
                                tv["v"].push_back(speedup(lay.stereoMs, two.leftMs, two.rightMs));
                                dssims[vi].push_back(ds);
                                perFrame[vi].push_back(
                                    {{"frame", f}, {"angle_deg", fo.angleDeg}, {"t_left_ms", two.leftMs},
                                     {"t_right_ms", two.rightMs}, {"t_clear_ms", lay.clearMs},
                                     {"t_cast_layers_ms", lay.castMs}, {"t_composite_ms", lay.compositeMs},
                                     {"t_stereo_ms", lay.stereoMs},
                                     {"speedup_v", speedup(lay.stereoMs, two.leftMs, two.rightMs)}, {"dssim", ds}});
                                frames << d.name << "," << res << "," << L << "," << shadingModelName(sh.model) << ","
                                       << extraSamples(sh) << "," << (skip ? 1 : 0) << "," << variants[vi]->name << ","
                                       << modeName(variants[vi]->mode) << "," << f << "," << fo.angleDeg << ","
                                       << two.leftMs << "," << two.rightMs << "," << lay.clearMs << "," << lay.castMs
                                       << "," << lay.compositeMs << "," << lay.stereoMs << "," << ds << "\n";
                            }
                            if (trace.empty()) { // one frame of each variant, one after the other
                                double offset = 0;
                                int tid = 1;
                                std::vector<const FrameTimes*> all{&two};
                                for (const auto& b : best) all.push_back(&b);
                                for (const auto* ft : all) {
                                    double end = 0;
                                    for (const auto& sec : ft->sections) {
                                        trace.push_back({{"name", sec.name}, {"ph", "X"}, {"pid", 1}, {"tid", tid},
                                                         {"ts", (offset + sec.beginMs) * 1000.0},
                                                         {"dur", (sec.endMs - sec.beginMs) * 1000.0},
                                                         {"args", {{"dataset", d.name}, {"width", res}, {"layers", L},
                                                                   {"variant", tid == 1 ? "two-pass" : variants[tid - 2]->name}}}});
                                        end = std::max(end, sec.endMs);
                                    }
                                    offset += end + 1.0;
                                    ++tid;
                                }
                            }
                            progress(po.quiet, ++done, total,
                                     d.name + " " + std::to_string(res) + " L" + std::to_string(L) + " " +
                                         shadingLabel(sh) + (skip ? " skip" : "") + " frame " + std::to_string(f + 1));
                        }
                        Stat left = stat(twoT["left"]), right = stat(twoT["right"]);
                        auto js = [](const Stat& x) { return nlohmann::json{{"median", x.median}, {"min", x.min}, {"max", x.max}}; };
                        for (std::size_t vi = 0; vi < variants.size(); ++vi) {
                            const BenchVariant& var = *variants[vi];
                            Stat stereo = stat(t[vi]["stereo"]);
                            double v = speedup(stereo.median, left.median, right.median);
                            double dmean = 0, dmax = 0;
                            for (double x : dssims[vi]) dmean += x / double(dssims[vi].size()), dmax = std::max(dmax, x);
                            bool layersMode = var.mode == Mode::Layers;
                            runs.push_back({{"dataset", d.name}, {"width", res}, {"height", res}, {"layers", L},
                                            {"variant", var.name}, {"mode", modeName(var.mode)},
                                            {"stereo_ert", var.improvements.stereoErt},
                                            {"path_correction", var.improvements.pathCorrection},
                                            {"subpixel", var.improvements.subpixel},
                                            {"fused_span", var.improvements.fusedSpan}, {"skip_empty", skip},
                                            {"near_plane_m", rig.nearPlane()}, {"shading", shadingModelName(sh.model)},
                                            {"shading_samples", extraSamples(sh)}, {"frames", c.frames},
                                            {"t_left_ms", js(left)}, {"t_right_ms", js(right)}, {"t_stereo_ms", js(stereo)},
                                            {"t_clear_ms", js(stat(t[vi]["clear"]))},
                                            {"t_cast_layers_ms", js(stat(t[vi]["cast"]))},
                                            {"t_composite_ms", js(stat(t[vi]["composite"]))}, {"speedup_v", v},
                                            {"speedup_v_frames", js(stat(t[vi]["v"]))},
                                            {"dssim_mean", dmean}, {"dssim_max", dmax},
                                            {"layer_memory_bytes", layersMode ? renderer.layerMemoryBytes() : 0},
                                            {"span_memory_bytes", layersMode ? renderer.spanMemoryBytes() : 0},
                                            {"extra_memory_bytes", layersMode ? renderer.extraMemoryBytes() : 0},
                                            {"shared_memory_bytes", layersMode ? 0u : renderer.fusedSharedBytes()},
                                            {"per_frame", perFrame[vi]}});
                        }
                    }
            }
    }

    // Fig. 11: overhead of clear and composite against L (clear init so the clear is measured).
    nlohmann::json overhead = nlohmann::json::array();
    if (!c.overheadLayers.empty()) {
        Volume volume = loadVolume(datasets.front().source);
        TransferFunction tf = TransferFunction::load(datasets.front().tf.empty() ? defaultTransferFunction(volume)
                                                                                  : datasets.front().tf);
        for (std::uint32_t res : c.overheadResolutions)
            for (std::uint32_t L : c.overheadLayers) {
                auto [rig, rendererPtr] = makeBench(ctx, profile, volume, tf, res, L, LayerInit::Clear, false);
                Renderer& renderer = *rendererPtr;
                std::vector<double> clear, composite;
                for (std::uint32_t f = 0; f < c.overheadFrames; ++f) {
                    FrameOptions fo;
                    fo.angleDeg = 360.0 * f / c.overheadFrames;
                    FrameSetup setup = makeFrame(rig, volume, fo);
                    if (f == 0) renderer.render(Mode::Layers, setup);
                    auto lay = renderer.render(Mode::Layers, setup);
                    clear.push_back(lay.clearMs);
                    composite.push_back(lay.compositeMs);
                    progress(po.quiet, ++done, total, "overhead " + std::to_string(res) + " L" + std::to_string(L));
                }
                overhead.push_back({{"width", res}, {"layers", L}, {"t_clear_ms", stat(clear).median},
                                    {"t_composite_ms", stat(composite).median},
                                    {"layer_memory_bytes", renderer.layerMemoryBytes()}});
            }
    }
    if (!po.quiet) std::fprintf(stderr, "\n");

    nlohmann::json config = {{"name", c.name}, {"hmd", c.hmd}, {"frames", c.frames}, {"warmup", c.warmup},
                             {"repeat", c.repeat}, {"layer_init", layerInitName(c.layerInit)},
                             {"resolutions", c.resolutions}, {"layers", c.layers}};
    for (const auto& d : datasets) config["datasets"].push_back({{"name", d.name}, {"volume", d.source.spec}, {"tf", d.tf}});
    for (const auto& sh : c.shading)
        config["shading"].push_back({{"model", shadingModelName(sh.model)}, {"samples", sh.samples}, {"seed", sh.seed}});
    for (const auto& v : c.variants)
        config["variants"].push_back({{"name", v.name}, {"mode", modeName(v.mode)}, {"stereo_ert", v.improvements.stereoErt},
                                      {"path_correction", v.improvements.pathCorrection},
                                      {"subpixel", v.improvements.subpixel}, {"fused_span", v.improvements.fusedSpan}});
    config["skip_empty"] = c.skipEmpty;
    nlohmann::json summary = {{"config", c.name}, {"configuration", config},       {"device", ctx.deviceName()}, {"driver", ctx.driverInfo()},
                              {"lp_num_threads", threads ? threads : ""}, {"hmd", c.hmd},
                              {"layer_init", layerInitName(c.layerInit)}, {"runs", runs}, {"overhead", overhead}};
    std::ofstream(po.out / "summary.json") << std::setw(2) << summary << "\n";
    std::ofstream(po.out / "trace.json") << nlohmann::json{{"traceEvents", trace}, {"displayTimeUnit", "ms"}} << "\n";
    {
        std::ofstream s(po.out / "summary.csv");
        s << "dataset,width,layers,shading,samples,skip_empty,variant,mode,t_left_ms,t_right_ms,t_stereo_ms,t_stereo_min_ms,t_stereo_max_ms,"
             "t_clear_ms,t_cast_layers_ms,t_composite_ms,speedup_v,speedup_v_frames_median,dssim_mean,dssim_max,"
             "extra_memory_bytes,shared_memory_bytes\n";
        for (const auto& r : runs)
            s << r["dataset"].get<std::string>() << "," << r["width"] << "," << r["layers"] << ","
              << r["shading"].get<std::string>() << "," << r["shading_samples"] << "," << (r["skip_empty"].get<bool>() ? 1 : 0)
              << "," << r["variant"].get<std::string>() << "," << r["mode"].get<std::string>() << ","
              << r["t_left_ms"]["median"] << ","
              << r["t_right_ms"]["median"] << "," << r["t_stereo_ms"]["median"] << "," << r["t_stereo_ms"]["min"] << ","
              << r["t_stereo_ms"]["max"] << "," << r["t_clear_ms"]["median"] << "," << r["t_cast_layers_ms"]["median"]
              << "," << r["t_composite_ms"]["median"] << "," << r["speedup_v"] << "," << r["speedup_v_frames"]["median"]
              << "," << r["dssim_mean"] << "," << r["dssim_max"] << "," << r["extra_memory_bytes"] << ","
              << r["shared_memory_bytes"] << "\n";
        std::ofstream o(po.out / "overhead.csv");
        o << "width,layers,t_clear_ms,t_composite_ms,layer_memory_bytes\n";
        for (const auto& r : overhead)
            o << r["width"] << "," << r["layers"] << "," << r["t_clear_ms"] << "," << r["t_composite_ms"] << ","
              << r["layer_memory_bytes"] << "\n";
    }

    // Plots.
    io::Plot fig10{"V against shading samples (Fig. 10)", "additional samples per sample", "speed-up V", {}};
    std::map<std::string, io::PlotSeries> bySeries;
    for (const auto& r : runs) {
        std::string key = r["dataset"].get<std::string>() + " " + std::to_string(r["width"].get<int>()) + " L" +
                          std::to_string(r["layers"].get<int>()) + " " + r["variant"].get<std::string>() +
                          (r["skip_empty"].get<bool>() ? " skip" : "") +
                          (r["shading"].get<std::string>() == "random" ? "" : " " + r["shading"].get<std::string>());
        bySeries[key].label = key;
        bySeries[key].points.push_back({r["shading_samples"].get<double>(), r["speedup_v"].get<double>()});
    }
    for (auto& [k, s] : bySeries) fig10.series.push_back(s);
    io::writeSvgPlot(po.out / "fig10_speedup_vs_samples.svg", fig10);
    if (!overhead.empty()) {
        io::Plot fig11{"Overhead against layers (Fig. 11)", "layers L", "GPU time (ms)", {}};
        for (std::uint32_t res : c.overheadResolutions) {
            io::PlotSeries clear{"clear " + std::to_string(res) + "^2", {}}, comp{"composite " + std::to_string(res) + "^2", {}};
            for (const auto& r : overhead)
                if (r["width"] == res) {
                    clear.points.push_back({r["layers"].get<double>(), r["t_clear_ms"].get<double>()});
                    comp.points.push_back({r["layers"].get<double>(), r["t_composite_ms"].get<double>()});
                }
            fig11.series.push_back(clear);
            fig11.series.push_back(comp);
        }
        io::writeSvgPlot(po.out / "fig11_overhead_vs_layers.svg", fig11);
    }
    io::Plot table2{"Layer memory (Table 2)", "layers L", "MiB (RGBA16F)", {}};
    for (std::uint32_t w : {512u, 768u, 1080u, 1512u}) {
        io::PlotSeries s{std::to_string(w) + "^2", {}};
        for (std::uint32_t L : {32u, 64u, 96u}) s.points.push_back({double(L), double(stereo::eq::layerBytes(w, w, L)) / 1048576.0});
        table2.series.push_back(s);
    }
    io::writeSvgPlot(po.out / "table2_memory.svg", table2);
    io::Plot fig6{"Pixel range against focal length (Fig. 6)", "focal length h (m)", "d^p (px)", {}};
    double tanA = std::tan(55.0 * M_PI / 180.0);
    for (double size : {0.5, 1.0, 2.0, 4.0, 0.0}) {
        io::PlotSeries s{size > 0 ? "2r = " + std::to_string(size).substr(0, 3) + " m" : "infinite", {}};
        for (double h = 0.1; h <= 2.0001; h += 0.1) {
            double d = size > 0 ? stereo::eq::dRadius(0.065, h, size / 2) : stereo::eq::dInfinity(0.065);
            s.points.push_back({h, stereo::eq::pixelRange(d, stereo::eq::pixelScale(768, h, tanA))});
        }
        fig6.series.push_back(s);
    }
    io::writeSvgPlot(po.out / "fig6_pixel_range_vs_h.svg", fig6);

    if (!po.quiet) {
        log << std::fixed << std::setprecision(2) << "\nstereocast-profile: " << c.name << " on " << ctx.deviceName()
            << (threads ? std::string(", LP_NUM_THREADS=") + threads : "") << " (medians of " << c.frames
            << " frames; [min-max] for the stereo frame)\n";
        log << "dataset          size    L  shading      samples variant            skip  T_left   T_right  T_stereo "
               "[min-max]        clear   cast    comp     V   V(frames)  DSSIM    max\n";
        for (const auto& r : runs) {
            char line[400];
            std::snprintf(line, sizeof line,
                          "%-16s %4d %4d  %-12s %4d    %-18s %4s %8.1f %8.1f %8.1f [%7.1f-%7.1f] %6.1f %7.1f %6.1f %7.3f "
                          "%7.3f %7.4f%% %6.3f%%\n",
                          r["dataset"].get<std::string>().c_str(), r["width"].get<int>(), r["layers"].get<int>(),
                          r["shading"].get<std::string>().c_str(), r["shading_samples"].get<int>(),
                          r["variant"].get<std::string>().c_str(), r["skip_empty"].get<bool>() ? "yes" : "no",
                          r["t_left_ms"]["median"].get<double>(), r["t_right_ms"]["median"].get<double>(),
                          r["t_stereo_ms"]["median"].get<double>(), r["t_stereo_ms"]["min"].get<double>(),
                          r["t_stereo_ms"]["max"].get<double>(), r["t_clear_ms"]["median"].get<double>(),
                          r["t_cast_layers_ms"]["median"].get<double>(), r["t_composite_ms"]["median"].get<double>(),
                          r["speedup_v"].get<double>(), r["speedup_v_frames"]["median"].get<double>(),
                          100.0 * r["dssim_mean"].get<double>(), 100.0 * r["dssim_max"].get<double>());
            log << line;
        }
        log << "wrote " << po.out.string()
            << "/{summary.json,summary.csv,frames.csv,overhead.csv,trace.json,fig10_*.svg,fig11_*.svg,table2_memory.svg,"
               "fig6_*.svg}\n";
    }
    return summary;
}

} // namespace sc::render
