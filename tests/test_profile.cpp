// stereocast-profile: configs are validated, a tiny sweep writes every output, and the figures'
// math (Fig. 6) is the paper's.
#include "core/error.hpp"
#include "render/profiler.hpp"
#include "support.hpp"
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <set>

namespace {

namespace fs = std::filesystem;

int runProfile(const std::string& args, std::string& output) {
    auto r = sc::test::runCommand(std::string(STEREOCAST_BIN_DIR) + "/stereocast-profile " + args);
    output = r.output;
    return r.code;
}

fs::path temp(const std::string& name) {
    fs::path d = fs::temp_directory_path() / ("stereocast-profile-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d / name;
}

TEST(Profile, PresetsParse) {
    for (const char* name : {"quick", "paper"}) {
        auto c = sc::render::loadBenchConfig(name);
        EXPECT_FALSE(c.datasets.empty()) << name;
        EXPECT_FALSE(c.shading.empty()) << name;
    }
    auto paper = sc::render::loadBenchConfig("paper");
    EXPECT_EQ(paper.frames, 50u);
    EXPECT_EQ(paper.resolutions, std::vector<std::uint32_t>{768});
    EXPECT_EQ(paper.layers, std::vector<std::uint32_t>{32});
}

TEST(Profile, BadConfigsExitWithTwo) {
    auto bad = [](const std::string& text, const std::string& needle) {
        fs::path f = temp("bad.json");
        std::ofstream(f) << text;
        std::string out;
        EXPECT_EQ(runProfile(f.string() + " --out " + temp("bad-out").string(), out), 2) << text << "\n"
                                                                                         << out;
        EXPECT_NE(out.find(needle), std::string::npos) << out;
    };
    bad("{", "not valid JSON");
    bad(R"({"datasets": []})", "datasets");
    bad(R"({"datasets": [{"volume": "phantom"}], "resolutions": [0]})", "resolutions");
    bad(R"({"datasets": [{"volume": "phantom"}], "scales": [0]})", "scales");
    bad(R"({"datasets": [{"volume": "phantom"}], "shading": [{"model": "random", "samples": 6}]})",
        "multiple of 4");
    bad(R"({"datasets": [{"volume": "phantom"}], "shading": [{"model": "toon"}]})", "toon");
    bad(R"({"datasets": [{"volume": "/nonexistent/v.raw"}]})", "v.raw");
    bad(R"({"datasets": [{"volume": "phantom"}], "variants": [{"mode": "two-pass"}]})", "baseline");
    bad(R"({"datasets": [{"volume": "phantom"}], "variants": [{"mode": "warp"}]})", "warp");
    bad(R"({"datasets": [{"volume": "phantom"}], "skip_empty": [1]})", "skip_empty");
    std::string out;
    EXPECT_EQ(runProfile("no-such-sweep", out), 2);
}

TEST(Profile, TinySweepWritesAllOutputs) {
    fs::path cfg = temp("tiny.json"), out = temp("tiny-out");
    std::ofstream(cfg) << R"({"name": "tiny", "frames": 2, "resolutions": [64], "layers": [6],
        "shading": [{"model": "random", "samples": 0}, {"model": "random", "samples": 4}],
        "datasets": [{"name": "phantom", "volume": "phantom", "size": 32}],
        "overhead": {"resolutions": [64], "layers": [4, 8], "frames": 1}})";
    std::string log;
    ASSERT_EQ(runProfile(cfg.string() + " --validation --out " + out.string(), log), 0) << log;
    EXPECT_EQ(log.find("validation:"), std::string::npos) << log;
    for (const char* f : {"summary.json", "summary.csv", "frames.csv", "overhead.csv", "trace.json",
                          "fig10_speedup_vs_samples.svg", "fig11_overhead_vs_layers.svg", "table2_memory.svg",
                          "fig6_pixel_range_vs_h.svg"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    std::ifstream frames(out / "frames.csv");
    int lines = 0;
    for (std::string line; std::getline(frames, line);)
        ++lines;
    EXPECT_EQ(lines, 1 + 2 * 2) << "header + frames x shading runs";
    auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    ASSERT_EQ(summary["runs"].size(), 2u);
    EXPECT_EQ(summary["overhead"].size(), 2u);
    for (const auto& r : summary["runs"]) {
        EXPECT_GT(r["t_left_ms"]["median"].get<double>(), 0.0);
        EXPECT_LE(r["t_stereo_ms"]["min"].get<double>(), r["t_stereo_ms"]["median"].get<double>());
        EXPECT_LT(r["dssim_mean"].get<double>(), 0.01);
    }
    auto trace = nlohmann::json::parse(std::ifstream(out / "trace.json"));
    std::set<std::string> names;
    for (const auto& e : trace["traceEvents"])
        names.insert(e["name"].get<std::string>());
    for (const char* n : {"left", "right", "clear", "cast-layers", "composite", "stereo"})
        EXPECT_TRUE(names.count(n)) << n;
}

// A sweep at a scale of the Vive profile keeps its aspect (1080x1200 -> 54x60), and every run reports
// the holes figure beside DSSIM, in the JSON and both CSVs, from the same right eyes: the phantom's
// right eye has no lit pixel off by 0.25 and few by 0.1.
TEST(Profile, ScalesAndHolesFigure) {
    fs::path cfg = temp("scales.json"), out = temp("scales-out");
    std::ofstream(cfg) << R"({"name": "scales", "hmd": "vive", "frames": 2, "scales": [0.05], "layers": [8],
        "shading": [{"model": "none"}], "variants": [{"name": "layers", "mode": "layers"}],
        "datasets": [{"name": "phantom", "volume": "phantom", "size": 32}]})";
    std::string log;
    ASSERT_EQ(runProfile(cfg.string() + " --out " + out.string(), log), 0) << log;
    auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    ASSERT_EQ(summary["runs"].size(), 1u);
    const auto& r = summary["runs"][0];
    EXPECT_EQ(r["width"], 54);
    EXPECT_EQ(r["height"], 60);
    EXPECT_LE(r["holes_25"].get<double>(), r["holes_10"].get<double>());
    EXPECT_LT(r["holes_25_max"].get<double>(), 0.01);
    EXPECT_LT(r["holes_10_max"].get<double>(), 0.2);
    ASSERT_EQ(r["per_frame"].size(), 2u);
    EXPECT_TRUE(r["per_frame"][0].contains("holes_25"));
    std::ifstream csv(out / "summary.csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_NE(header.find("holes_25,holes_25_max,holes_10,holes_10_max,height"), std::string::npos) << header;
    EXPECT_NE(log.find("54x60"), std::string::npos) << log;
}

// Every variant is measured against the same two-pass frames; sub-pixel runs are left out with
// skipping; the fused rows report no extra device memory and their shared memory instead.
TEST(Profile, VariantsAndSkippingSweep) {
    fs::path cfg = temp("variants.json"), out = temp("variants-out");
    std::ofstream(cfg) << R"({"name": "variants", "frames": 2, "resolutions": [64], "layers": [8],
        "shading": [{"model": "none"}], "skip_empty": [false, true],
        "variants": [{"name": "layers", "mode": "layers"}, {"name": "fused", "mode": "fused"},
                     {"name": "fused-sub", "mode": "fused", "subpixel": true}],
        "datasets": [{"name": "phantom", "volume": "phantom", "size": 32}]})";
    std::string log;
    ASSERT_EQ(runProfile(cfg.string() + " --validation --out " + out.string(), log), 0) << log;
    EXPECT_EQ(log.find("validation:"), std::string::npos) << log;
    auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    ASSERT_EQ(summary["runs"].size(), 5u) << "3 variants without skipping, 2 with";
    for (const auto& r : summary["runs"]) {
        EXPECT_LT(r["dssim_mean"].get<double>(), 0.01) << r["variant"];
        if (r["mode"] == "fused") {
            EXPECT_EQ(r["extra_memory_bytes"].get<std::uint64_t>(), 0u);
            EXPECT_GT(r["shared_memory_bytes"].get<std::uint64_t>(), 0u);
        } else {
            EXPECT_GE(r["extra_memory_bytes"].get<std::uint64_t>(), 64u * 64u * 8u * 8u)
                << "the layer array at least";
        }
        if (r["variant"] == "fused-sub") {
            EXPECT_FALSE(r["skip_empty"].get<bool>());
        }
    }
    auto trace = nlohmann::json::parse(std::ifstream(out / "trace.json"));
    std::set<std::string> names;
    for (const auto& e : trace["traceEvents"])
        names.insert(e["name"].get<std::string>());
    EXPECT_TRUE(names.count("fused"));
}

} // namespace
