#include "render/profile_report.hpp"
#include "io/output_batch.hpp"
#include "io/svg_plot.hpp"
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

namespace sc::render {
namespace {

nlohmann::json statJson(const Stat& x) {
    return {{"median", x.median}, {"min", x.min}, {"max", x.max}};
}

nlohmann::json frameJson(const FrameSample& f) {
    return {{"frame", f.frame},
            {"angle_deg", f.angleDeg},
            {"t_left_ms", f.twoPass.leftMs},
            {"t_right_ms", f.twoPass.rightMs},
            {"t_clear_ms", f.stereo.clearMs},
            {"t_cast_layers_ms", f.stereo.castMs},
            {"t_composite_ms", f.stereo.compositeMs},
            {"t_stereo_ms", f.stereo.stereoMs},
            {"t_recast_ms", f.stereo.recastMs},
            {"recast_pixels", f.stereo.recastPixels},
            {"speedup_v", f.speedup()},
            {"dssim", f.dssim},
            {"holes_25", f.holes25},
            {"holes_10", f.holes10}};
}

nlohmann::json runJson(const ProfileRun& r, std::uint32_t frames) {
    nlohmann::json perFrame = nlohmann::json::array();
    for (const auto& f : r.frames)
        perFrame.push_back(frameJson(f));
    const Improvements& im = r.variant.improvements;
    return {{"dataset", r.dataset},
            {"width", r.width},
            {"height", r.height},
            {"layers", r.layers},
            {"variant", r.variant.name},
            {"mode", modeName(r.variant.mode)},
            {"stereo_ert", im.stereoErt},
            {"path_correction", im.pathCorrection},
            {"subpixel", im.subpixel},
            {"fused_span", im.fusedSpan},
            {"recast_tolerance", r.variant.mode == Mode::Hybrid ? im.recastTolerance : 0.0f},
            {"skip_empty", r.skipEmpty},
            {"focal_length_m", r.nearPlane},
            {"shading", shadingModelName(r.shading.model)},
            {"shading_samples", extraSamples(r.shading)},
            {"frames", frames},
            {"t_left_ms", statJson(r.left)},
            {"t_right_ms", statJson(r.right)},
            {"t_stereo_ms", statJson(r.stereo)},
            {"t_clear_ms", statJson(r.clear)},
            {"t_cast_layers_ms", statJson(r.cast)},
            {"t_composite_ms", statJson(r.composite)},
            {"t_recast_ms", statJson(r.recast)},
            {"recast_share", r.recastShare},
            {"speedup_v", r.speedupV},
            {"speedup_v_frames", statJson(r.vFrames)},
            {"dssim_mean", r.dssimMean},
            {"dssim_max", r.dssimMax},
            {"holes_25", r.holes25Mean},
            {"holes_25_max", r.holes25Max},
            {"holes_10", r.holes10Mean},
            {"holes_10_max", r.holes10Max},
            {"layer_memory_bytes", r.layerBytes},
            {"span_memory_bytes", r.spanBytes},
            {"extra_memory_bytes", r.extraBytes},
            {"shared_memory_bytes", r.sharedBytes},
            {"per_frame", perFrame}};
}

nlohmann::json configJson(const ProfileReport& p) {
    const BenchConfig& c = p.config;
    nlohmann::json config = {{"name", c.name},
                             {"hmd", c.hmd},
                             {"frames", c.frames},
                             {"warmup", c.warmup},
                             {"repeat", c.repeat},
                             {"layer_init", layerInitName(c.layerInit)},
                             {"resolutions", c.resolutions},
                             {"layers", c.layers},
                             {"skip_empty", c.skipEmpty}};
    for (const auto& d : p.datasets)
        config["datasets"].push_back({{"name", d.name}, {"volume", d.source.spec}, {"tf", d.tf}});
    for (const auto& sh : c.shading)
        config["shading"].push_back(
            {{"model", shadingModelName(sh.model)}, {"samples", sh.samples}, {"seed", sh.seed}});
    for (const auto& v : c.variants)
        config["variants"].push_back({{"name", v.name},
                                      {"mode", modeName(v.mode)},
                                      {"stereo_ert", v.improvements.stereoErt},
                                      {"path_correction", v.improvements.pathCorrection},
                                      {"subpixel", v.improvements.subpixel},
                                      {"fused_span", v.improvements.fusedSpan},
                                      {"recast_tolerance", v.improvements.recastTolerance}});
    return config;
}

std::string runKey(const ProfileRun& r) {
    std::ostringstream key;
    key << r.dataset << "," << r.width << "," << r.layers << "," << shadingModelName(r.shading.model) << ","
        << extraSamples(r.shading) << "," << (r.skipEmpty ? 1 : 0) << "," << r.variant.name << ","
        << modeName(r.variant.mode);
    return key.str();
}

bool sameSetting(const ProfileRun& a, const ProfileRun& b) {
    return a.dataset == b.dataset && a.width == b.width && a.height == b.height && a.layers == b.layers &&
           a.skipEmpty == b.skipEmpty && a.shading.model == b.shading.model &&
           a.shading.samples == b.shading.samples && a.shading.seed == b.shading.seed;
}

// Numbers as the JSON summary writes them (shortest round trip).
std::string num(double x) {
    return nlohmann::json(x).dump();
}

// Frame-major within each setting, as measured: frame 0 of every variant, then frame 1, ...
void writeFramesCsv(const ProfileReport& p, const std::filesystem::path& out) {
    std::ostringstream frames;
    frames << "dataset,width,layers,shading,samples,skip_empty,variant,mode,frame,angle_deg,t_left_ms,"
              "t_right_ms,t_clear_ms,t_cast_layers_ms,t_composite_ms,t_stereo_ms,dssim,holes_25,holes_10,"
              "height\n";
    for (std::size_t first = 0; first < p.runs.size();) {
        std::size_t last = first + 1;
        while (last < p.runs.size() && sameSetting(p.runs[first], p.runs[last]))
            ++last;
        for (std::size_t f = 0; f < p.runs[first].frames.size(); ++f)
            for (std::size_t i = first; i < last; ++i) {
                const FrameSample& x = p.runs[i].frames[f];
                frames << runKey(p.runs[i]) << "," << x.frame << "," << x.angleDeg << "," << x.twoPass.leftMs
                       << "," << x.twoPass.rightMs << "," << x.stereo.clearMs << "," << x.stereo.castMs << ","
                       << x.stereo.compositeMs << "," << x.stereo.stereoMs << "," << x.dssim << ","
                       << x.holes25 << "," << x.holes10 << "," << p.runs[i].height << "\n";
            }
        first = last;
    }
    io::writeFileAtomically(out / "frames.csv", frames.str());
}

void writeCsvs(const ProfileReport& p, const std::filesystem::path& out) {
    writeFramesCsv(p, out);
    std::ostringstream s;
    s << "dataset,width,layers,shading,samples,skip_empty,variant,mode,t_left_ms,t_right_ms,t_stereo_ms,"
         "t_stereo_min_ms,t_stereo_max_ms,t_clear_ms,t_cast_layers_ms,t_composite_ms,speedup_v,"
         "speedup_v_frames_median,dssim_mean,dssim_max,extra_memory_bytes,shared_memory_bytes,holes_25,"
         "holes_25_max,holes_10,holes_10_max,height,t_recast_ms,recast_share\n";
    for (const auto& r : p.runs)
        s << runKey(r) << "," << num(r.left.median) << "," << num(r.right.median) << ","
          << num(r.stereo.median) << "," << num(r.stereo.min) << "," << num(r.stereo.max) << ","
          << num(r.clear.median) << "," << num(r.cast.median) << "," << num(r.composite.median) << ","
          << num(r.speedupV) << "," << num(r.vFrames.median) << "," << num(r.dssimMean) << ","
          << num(r.dssimMax) << "," << r.extraBytes << "," << r.sharedBytes << "," << num(r.holes25Mean)
          << "," << num(r.holes25Max) << "," << num(r.holes10Mean) << "," << num(r.holes10Max) << ","
          << r.height << "," << num(r.recast.median) << "," << num(r.recastShare) << "\n";
    io::writeFileAtomically(out / "summary.csv", s.str());
    std::ostringstream o;
    o << "width,layers,t_clear_ms,t_composite_ms,layer_memory_bytes\n";
    for (const auto& r : p.overhead)
        o << r.width << "," << r.layers << "," << num(r.clearMs) << "," << num(r.compositeMs) << ","
          << r.layerBytes << "\n";
    io::writeFileAtomically(out / "overhead.csv", o.str());
}

void writeFigures(const ProfileReport& p, const std::filesystem::path& out) {
    io::Plot fig10{"V against shading samples (Fig. 10)", "additional samples per sample", "speed-up V", {}};
    std::map<std::string, io::PlotSeries> bySeries;
    for (const auto& r : p.runs) {
        std::string model = shadingModelName(r.shading.model);
        std::string key = r.dataset + " " + std::to_string(r.width) + " L" + std::to_string(r.layers) + " " +
                          r.variant.name + (r.skipEmpty ? " skip" : "") +
                          (model == "random" ? "" : " " + model);
        bySeries[key].label = key;
        bySeries[key].points.push_back({double(extraSamples(r.shading)), r.speedupV});
    }
    for (auto& [k, s] : bySeries)
        fig10.series.push_back(s);
    io::writeSvgPlot(out / "fig10_speedup_vs_samples.svg", fig10);
    if (!p.overhead.empty()) {
        io::Plot fig11{"Overhead against layers (Fig. 11)", "layers L", "GPU time (ms)", {}};
        for (std::uint32_t res : p.config.overheadResolutions) {
            io::PlotSeries clear{"clear " + std::to_string(res) + "^2", {}},
                comp{"composite " + std::to_string(res) + "^2", {}};
            for (const auto& r : p.overhead)
                if (r.width == res) {
                    clear.points.push_back({double(r.layers), r.clearMs});
                    comp.points.push_back({double(r.layers), r.compositeMs});
                }
            fig11.series.push_back(clear);
            fig11.series.push_back(comp);
        }
        io::writeSvgPlot(out / "fig11_overhead_vs_layers.svg", fig11);
    }
}

void writePaperFigures(const std::filesystem::path& out) {
    io::Plot table2{"Layer memory (Table 2)", "layers L", "MiB (RGBA16F)", {}};
    for (std::uint32_t w : {512u, 768u, 1080u, 1512u}) {
        io::PlotSeries s{std::to_string(w) + "^2", {}};
        for (std::uint32_t L : {32u, 64u, 96u})
            s.points.push_back({double(L), double(stereo::eq::layerBytes(w, w, L)) / 1048576.0});
        table2.series.push_back(s);
    }
    io::writeSvgPlot(out / "table2_memory.svg", table2);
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
    io::writeSvgPlot(out / "fig6_pixel_range_vs_h.svg", fig6);
}

} // namespace

nlohmann::json traceEvents(const std::vector<ProfileRun>& runs, std::size_t first,
                           const std::string& dataset) {
    nlohmann::json trace = nlohmann::json::array();
    if (first >= runs.size() || runs[first].frames.empty()) return trace;
    std::vector<std::pair<std::string, const FrameTimes*>> all{{"two-pass", &runs[first].frames[0].twoPass}};
    for (std::size_t i = first; i < runs.size(); ++i)
        all.push_back({runs[i].variant.name, &runs[i].frames[0].stereo});
    double offset = 0;
    int tid = 1;
    for (const auto& [variant, ft] : all) {
        double end = 0;
        for (const auto& sec : ft->sections) {
            trace.push_back({{"name", std::string(sec.name)},
                             {"ph", "X"},
                             {"pid", 1},
                             {"tid", tid},
                             {"ts", (offset + sec.beginMs) * 1000.0},
                             {"dur", (sec.endMs - sec.beginMs) * 1000.0},
                             {"args",
                              {{"dataset", dataset},
                               {"width", runs[first].width},
                               {"layers", runs[first].layers},
                               {"variant", variant}}}});
            end = std::max(end, sec.endMs);
        }
        offset += end + 1.0;
        ++tid;
    }
    return trace;
}

nlohmann::json profileSummaryJson(const ProfileReport& p) {
    const char* threads = std::getenv("LP_NUM_THREADS");
    nlohmann::json runs = nlohmann::json::array(), overhead = nlohmann::json::array();
    for (const auto& r : p.runs)
        runs.push_back(runJson(r, p.config.frames));
    for (const auto& r : p.overhead)
        overhead.push_back({{"width", r.width},
                            {"layers", r.layers},
                            {"t_clear_ms", r.clearMs},
                            {"t_composite_ms", r.compositeMs},
                            {"layer_memory_bytes", r.layerBytes}});
    return {{"config", p.config.name},
            {"configuration", configJson(p)},
            {"device", p.device},
            {"driver", p.driver},
            {"lp_num_threads", threads ? threads : ""},
            {"hmd", p.config.hmd},
            {"layer_init", layerInitName(p.config.layerInit)},
            {"runs", runs},
            {"overhead", overhead}};
}

void writeProfileFiles(const ProfileReport& p, const std::filesystem::path& out) {
    auto replace = nlohmann::json::error_handler_t::replace; // names need not be UTF-8
    io::writeFileAtomically(out / "summary.json", profileSummaryJson(p).dump(2, ' ', false, replace) + "\n");
    nlohmann::json trace{{"traceEvents", p.trace}, {"displayTimeUnit", "ms"}};
    io::writeFileAtomically(out / "trace.json", trace.dump(-1, ' ', false, replace) + "\n");
    writeCsvs(p, out);
    writeFigures(p, out);
    writePaperFigures(out);
}

void printProfileTable(const ProfileReport& p, const std::filesystem::path& out, std::ostream& log) {
    const char* threads = std::getenv("LP_NUM_THREADS");
    log << std::fixed << std::setprecision(2) << "\nstereocast-profile: " << p.config.name << " on "
        << p.device << (threads ? std::string(", LP_NUM_THREADS=") + threads : "") << " (medians of "
        << p.config.frames << " frames; [min-max] for the stereo frame)\n";
    log << "dataset          size        L  shading      samples variant            skip  T_left   T_right  "
           "T_stereo [min-max]        clear   cast    comp     V   V(frames)  DSSIM    max     holes>.25  "
           "max\n";
    for (const auto& r : p.runs) {
        char line[400];
        std::snprintf(line, sizeof line,
                      "%-16s %4ux%-4u %4u  %-12s %4u    %-18s %4s %8.1f %8.1f %8.1f [%7.1f-%7.1f] %6.1f "
                      "%7.1f %6.1f %7.3f "
                      "%7.3f %7.4f%% %6.3f%% %8.3f%% %6.3f%%\n",
                      r.dataset.c_str(), r.width, r.height, r.layers, shadingModelName(r.shading.model),
                      extraSamples(r.shading), r.variant.name.c_str(), r.skipEmpty ? "yes" : "no",
                      r.left.median, r.right.median, r.stereo.median, r.stereo.min, r.stereo.max,
                      r.clear.median, r.cast.median, r.composite.median, r.speedupV, r.vFrames.median,
                      100.0 * r.dssimMean, 100.0 * r.dssimMax, 100.0 * r.holes25Mean, 100.0 * r.holes25Max);
        log << line;
    }
    log << "wrote " << out.string()
        << "/{summary.json,summary.csv,frames.csv,overhead.csv,trace.json,fig10_*.svg,fig11_*.svg,table2_"
           "memory.svg,"
           "fig6_*.svg}\n";
}

} // namespace sc::render
