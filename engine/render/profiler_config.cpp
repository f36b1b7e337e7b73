#include "core/limits.hpp"
#include "io/config.hpp"
#include "render/profiler.hpp"
#include <cmath>

namespace sc::render {
namespace {

std::uint32_t uintField(const nlohmann::json& j, const char* key, std::uint32_t def, std::uint32_t lo,
                        std::uint32_t hi, const std::string& src) {
    if (!j.contains(key)) return def;
    if (!j[key].is_number_unsigned() || j[key].get<std::uint64_t>() < lo || j[key].get<std::uint64_t>() > hi)
        inputError(src + ": \"" + key + "\" must be an integer in " + std::to_string(lo) + ".." +
                   std::to_string(hi));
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
    if (isBuiltinVolume(spec) || std::filesystem::path(spec).is_absolute() || std::filesystem::exists(spec))
        return spec;
    auto p = std::filesystem::path(STEREOCAST_SOURCE_DIR) / spec;
    return std::filesystem::exists(p) ? p.string() : spec;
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
    if (j.contains("scales")) {
        if (!j["scales"].is_array() || j["scales"].empty())
            inputError(src + ": \"scales\" must be a non-empty array");
        for (const auto& v : j["scales"]) {
            if (!v.is_number() || !(v.get<double>() > 0.0 && v.get<double>() <= 4.0))
                inputError(src + ": \"scales\" entries must be numbers in (0, 4]");
            c.scales.push_back(v.get<double>());
        }
    }
    if (j.contains("shading")) {
        if (!j["shading"].is_array() || j["shading"].empty())
            inputError(src + ": \"shading\" must be a non-empty array");
        c.shading.clear();
        for (const auto& s : j["shading"]) {
            if (!s.is_object())
                inputError(src + ": \"shading\" entries must be {\"model\": ..., \"samples\": ...}");
            ShadingOptions o;
            o.model = parseShadingModel(s.value("model", "none"));
            o.samples = uintField(s, "samples", 0, 0, 64, src);
            o.seed = uintField(s, "seed", 1, 0, 0xFFFFFFFFu, src);
            extraSamples(o); // validates
            c.shading.push_back(o);
        }
    }
    if (j.contains("variants")) {
        if (!j["variants"].is_array() || j["variants"].empty())
            inputError(src + ": \"variants\" must be a non-empty array");
        c.variants.clear();
        for (const auto& v : j["variants"]) {
            if (!v.is_object() || !v.contains("mode") || !v["mode"].is_string())
                inputError(src + ": each variant needs a \"mode\" (hybrid, layers or fused)");
            BenchVariant b;
            b.mode = parseMode(v["mode"].get<std::string>());
            if (b.mode == Mode::TwoPass)
                inputError(src + ": two-pass is the baseline of every variant, not a variant");
            b.name = v.value("name", v["mode"].get<std::string>());
            b.improvements.stereoErt = v.value("stereo_ert", true);
            b.improvements.pathCorrection = v.value("path_correction", false);
            b.improvements.subpixel = v.value("subpixel", false);
            b.improvements.fusedSpan = uintField(v, "fused_span", 0, 0, kMaxImageSide, src);
            if (v.contains("recast_tolerance")) {
                const auto& t = v["recast_tolerance"];
                if (!t.is_number() || !std::isfinite(t.get<double>()) || t.get<double>() < 0.0)
                    inputError(src + ": \"recast_tolerance\" must be a number >= 0");
                b.improvements.recastTolerance = t.get<float>();
            }
            c.variants.push_back(b);
        }
    }
    if (j.contains("skip_empty")) {
        if (!j["skip_empty"].is_array() || j["skip_empty"].empty())
            inputError(src + ": \"skip_empty\" must be a non-empty array");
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

} // namespace sc::render
