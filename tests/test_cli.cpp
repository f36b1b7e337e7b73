// stereocast-render as a user runs it: the default job's files, and bad input ending with a clear
// message and exit code 2.
#include "io/output_batch.hpp"
#include "support.hpp"
#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

using sc::test::CommandResult;

CommandResult run(const std::string& args) {
    return sc::test::runCommand(std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " + args);
}

fs::path temp(const std::string& name) {
    fs::path d = fs::temp_directory_path() / ("stereocast-cli-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d / name;
}

void expectBadInput(const std::string& args, std::initializer_list<std::string> needles) {
    CommandResult r = run(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
    for (const auto& n : needles)
        EXPECT_NE(r.output.find(n), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
}

TEST(Cli, SmallJobWritesImagesAndSummary) {
    fs::path out = temp("job");
    CommandResult r = run("--width 64 --height 64 --validation --reference --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(r.output.find("validation:"), std::string::npos) << r.output;
    for (const char* f : {"left.png", "right.png", "sbs.png", "dssim.png", "right_reference.png", "left.exr",
                          "right.exr", "right_reference.exr", "summary.json"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    nlohmann::json s = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    for (const char* key : {"device",
                            "mode",
                            "width",
                            "height",
                            "layers",
                            "focal_length_m",
                            "eye_distance_m",
                            "pixel_range",
                            "tangents",
                            "volume_center_m",
                            "volume_radius_m",
                            "t_left_ms",
                            "t_right_ms",
                            "t_stereo_ms",
                            "speedup_v",
                            "dssim",
                            "layer_memory_bytes",
                            "holes_25",
                            "holes_25_max",
                            "holes_10",
                            "holes_10_max",
                            "recast_share",
                            "t_recast_ms"})
        EXPECT_TRUE(s.contains(key)) << key;
    EXPECT_EQ(s["mode"], "hybrid"); // the default
    EXPECT_GT(s["recast_share"].get<double>(), 0.0);
    EXPECT_LT(s["recast_share"].get<double>(), 0.25);
    EXPECT_EQ(s["width"], 64);
    EXPECT_EQ(s["hmd"], "vive");
    EXPECT_LT(s["dssim"].get<double>(), 0.01);
    EXPECT_GE(s["layer_memory_bytes"].get<std::uint64_t>(),
              64ull * 64 * s["layers"].get<std::uint64_t>() * 8);
}

// summary.json's memory figures are the real allocations: the layers mode's array, spans and rows
// at least the formula's bytes; fused mode none (its accumulators live in shared memory).
TEST(Cli, FusedJobReportsNoExtraMemory) {
    fs::path fused = temp("fused"), layers = temp("layers");
    CommandResult r =
        run("--mode fused --subpixel --width 64 --height 64 --validation --out " + fused.string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(r.output.find("validation:"), std::string::npos) << r.output;
    ASSERT_EQ(run("--width 64 --height 64 --out " + layers.string()).code, 0);
    nlohmann::json f = nlohmann::json::parse(std::ifstream(fused / "summary.json"));
    nlohmann::json l = nlohmann::json::parse(std::ifstream(layers / "summary.json"));
    EXPECT_EQ(f["mode"], "fused");
    EXPECT_TRUE(f["subpixel"].get<bool>());
    EXPECT_EQ(f["extra_memory_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(f["layer_memory_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_GT(f["fused_shared_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_LE(f["fused_shared_bytes"].get<std::uint64_t>(), 32768u);
    EXPECT_LT(f["dssim"].get<double>(), 0.01);
    std::uint64_t formula = l["layer_memory_bytes_formula"].get<std::uint64_t>();
    EXPECT_GE(l["layer_memory_bytes"].get<std::uint64_t>(), formula);
    EXPECT_GE(l["extra_memory_bytes"].get<std::uint64_t>(),
              l["layer_memory_bytes"].get<std::uint64_t>() + l["span_memory_bytes"].get<std::uint64_t>());
}

TEST(Cli, ExplainPrintsTheEstimate) {
    CommandResult r = run("--hmd paper --explain --width 64 --height 64 --out " + temp("explain").string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("near plane h"), std::string::npos);
    EXPECT_NE(r.output.find("d^p"), std::string::npos);
}

// The first line names the shading the frames use: the first look's choice, or the one asked for
// (it once said "Phong shading" for every shaded job).
TEST(Cli, FirstLookNamesTheShadingInUse) {
    struct Case {
        std::string args, says;
    };
    for (const Case& c :
         {Case{"", "unshaded"}, Case{"--shading phong", "Phong shading (--shading)"},
          Case{"--shading random --shading-samples 16", "random shading with 16 samples (--shading)"},
          Case{"--shading ao", "ao shading (--shading)"}}) {
        CommandResult r = run("box --width 24 --height 24 --mode two-pass " + c.args + " --out " +
                              temp("first-look").string());
        ASSERT_EQ(r.code, 0) << c.args << "\n" << r.output;
        std::string first = r.output.substr(0, r.output.find('\n'));
        EXPECT_NE(first.find(", " + c.says), std::string::npos) << c.args << "\n" << first;
        if (c.says != "Phong shading (--shading)") {
            EXPECT_EQ(first.find("Phong"), std::string::npos) << first;
        }
    }
}

TEST(Cli, HelpDocumentsTheInterface) {
    CommandResult r = run("--help");
    EXPECT_EQ(r.code, 0);
    for (const char* opt : {"--dims", "--type", "--tf", "--hmd", "--width", "--height", "--mode", "--layers",
                            "--angle", "--reference", "--frames", "--out", "--dump-layers", "--explain",
                            "fused", "--subpixel", "--no-stereo-ert", "--path-correction", "--fused-span"})
        EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
}

TEST(Cli, BadInputExitsWithTwo) {
    fs::path tf = temp("broken_tf.json");
    std::ofstream(tf) << "{ \"points\": [ {\"value\": 0.1 ";
    expectBadInput("--width 32 --height 32 --tf " + tf.string(), {"broken_tf.json", "not valid JSON"});
    fs::path raw = temp("short.raw");
    std::ofstream(raw) << std::string(100, 'x');
    expectBadInput(raw.string() + " --dims 8x8x8 --type u8", {"short.raw", "100 bytes", "512"});
    expectBadInput(raw.string(), {"short.raw", "--dims"});
    expectBadInput(raw.string() + " --dims 8x8x8 --type c64", {"c64"});
    expectBadInput(raw.string() + " --dims 2000000x8x8 --type u8", {"2000000"});
    expectBadInput("/nonexistent/volume.raw", {"volume.raw", "no such file"});
    expectBadInput("--mode sideways", {"sideways"});
    expectBadInput("--layers many", {"many"});
    expectBadInput("--hmd /nonexistent/hmd.json", {"hmd.json"});
    expectBadInput("--width 100000", {"100000"});
    // Issue 15: 16384^2 per eye ran for minutes at gigabytes; it needs 32 GiB of images, refused
    // before loading on any machine with less than twice that.
    if (double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE)) < 64.0 * double(1ull << 30))
        for (const char* mode : {"two-pass", "fused", "hybrid"})
            expectBadInput(std::string("--mode ") + mode + " --width 16384 --height 16384",
                           {"16384x16384 (--width, --height) needs about 32 GiB"});
    expectBadInput("--no-such-option", {"no-such-option"});
    expectBadInput("--near -1", {"near"});
    expectBadInput("--background 1,2", {"background"});
    expectBadInput("--window 40", {"--window"});
    expectBadInput("--window 40,-5", {"--window"});
    // Non-finite and out-of-range values (issue 15): refused, not rendered blank.
    expectBadInput("--width 16 --height 16 --angle nan", {"--angle"});
    expectBadInput("--width 16 --height 16 --angle inf", {"--angle"});
    expectBadInput("--width 16 --height 16 --background nan,0,0", {"--background"});
    expectBadInput("--width 16 --height 16 --background 2,0,0", {"--background"});
    expectBadInput("--width 4 --height 4", {"--width", "8"});
}

// llvmpipe with LLVM 15 crashes inside LLVM compiling a draw at 512-bit vectors (notes §26): a job
// with a surface there ends with exit 2 and the reason (it crashed with SIGSEGV, exit 139). Where
// the driver draws at that width (another LLVM), the job succeeds. Either way no signal.
TEST(Cli, DrawingWhereLlvmpipeCrashesIsRefused) {
    fs::path mesh = temp("triangle.gltf");
    {
        // One triangle, its buffer inline: enough to need the surface pass and its pipeline.
        std::ofstream f(mesh);
        f << R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
             R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
             R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
             R"("min":[10,10,10],"max":[50,50,10]}],"bufferViews":[{"buffer":0,"byteLength":36}],)"
             R"("buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)"
             R"(AAAgQQAAIEEAACBBAABIQgAAIEEAACBBAAAgQQAASEIAACBB"}]})";
    }
    CommandResult r = sc::test::runCommand(
        "LP_NATIVE_VECTOR_WIDTH=512 " + std::string(STEREOCAST_BIN_DIR) + "/stereocast-render --mesh " +
        mesh.string() + " --mesh-units mm --width 32 --height 32 --quiet --out " + temp("wide").string());
    if (r.output.find("llvmpipe (LLVM 15") != std::string::npos || r.code == 2) {
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_NE(r.output.find("LP_NATIVE_VECTOR_WIDTH"), std::string::npos) << r.output;
        EXPECT_NE(r.output.find("pipeline"), std::string::npos) << r.output;
    } else {
        EXPECT_EQ(r.code, 0) << r.output;
    }
}

// Review defect (issue 11): at the Vive size the overlap counter's buffer (4 B per layer texel,
// 165,888,004 B) is above lavapipe's 128 MiB maxStorageBufferRange; it used to be bound anyway.
TEST(Cli, OverlapCounterPastTheBufferRangeIsRefused) {
    expectBadInput("--count-overlap --out " + temp("overlap").string(),
                   {"--count-overlap", "maxStorageBufferRange"});
    CommandResult small = run("--count-overlap --width 64 --height 64 --validation --quiet --out " +
                              temp("overlap-small").string());
    EXPECT_EQ(small.code, 0) << small.output;
}

// Review of notes-2 §36: the span records hold a texel per cast column, in one image. A guard band
// wider than lavapipe's largest image side (16384: h = 1.5 mm at the Vive size casts 18815 columns)
// is refused with the options that narrow it, not left to the image's generic limit message.
TEST(Cli, GuardBandPastTheImageLimitIsRefused) {
    expectBadInput("--near 0.0015 --layers 32 --out " + temp("guard").string(),
                   {"guard band casts 18815 left columns", "maxImageDimension2D", "--near"});
}

} // namespace

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// Issue 15: a write that fails (here the process's file-size limit, as a full disk would) ends with
// exit 2 naming the file, and the previous run's files stay whole: every output is staged and
// renamed into place only when all are written. No temporaries are left behind.
TEST(Cli, FailedWritesKeepThePreviousRun) {
    fs::path out = temp("atomic");
    fs::remove_all(out);
    CommandResult first = run("--width 48 --height 48 --reference --quiet --out " + out.string());
    ASSERT_EQ(first.code, 0) << first.output;
    std::string summary = slurp(out / "summary.json"), left = slurp(out / "left.exr");
    // ulimit -f counts 1 KiB blocks; an ignored SIGXFSZ turns the limit into EFBIG on write.
    CommandResult limited =
        sc::test::runCommand("bash -c \"trap '' XFSZ; ulimit -f 1; exec " + std::string(STEREOCAST_BIN_DIR) +
                             "/stereocast-render --width 48 --height 48 --angle 40 --reference "
                             "--quiet --out " +
                             out.string() + "\"");
    EXPECT_EQ(limited.code, 2) << limited.output;
    EXPECT_NE(limited.output.find("cannot write"), std::string::npos) << limited.output;
    EXPECT_NE(limited.output.find(out.string()), std::string::npos) << limited.output;
    EXPECT_TRUE(slurp(out / "summary.json") == summary) << "summary.json was replaced";
    EXPECT_TRUE(slurp(out / "left.exr") == left) << "left.exr was replaced";
    for (const auto& e : fs::directory_iterator(out))
        EXPECT_EQ(e.path().filename().string().find(".stereocast-"), std::string::npos) << e.path();
}

// Issue 15: a volume whose name is not UTF-8 used to end in "json type_error.316" (exit 1) with an
// invalid summary.json. The bytes are replaced in the JSON; the run succeeds.
TEST(Cli, NonUtf8NamesGiveValidJson) {
    fs::path dir = temp("utf8");
    fs::create_directories(dir);
    std::string name = "vol";
    name.push_back('\xff');
    name.append("_8x8x8_uint8.raw");
    fs::path vol = dir / name;
    std::ofstream(vol, std::ios::binary) << std::string(512, '\x80');
    fs::path out = dir / "out";
    std::string args = "'";
    args.append(vol.string()).append("' --width 32 --height 32 --quiet --out ").append(out.string());
    CommandResult r = run(args);
    ASSERT_EQ(r.code, 0) << r.output;
    auto s = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    EXPECT_NE(s["volume"]["name"].get<std::string>().find("\xEF\xBF\xBD"), std::string::npos);
}

} // namespace

namespace {

// Issue 15: a Vulkan failure anywhere (here an injected lost device at the N-th submission: the
// volume upload, the warm-up, a timed frame) ends with a message and exit 1, never std::terminate
// from a destructor.
TEST(Cli, LostDeviceEndsWithAMessage) {
    for (int n : {1, 4, 7}) {
        CommandResult r = sc::test::runCommand(
            "STEREOCAST_FAIL_SUBMIT=" + std::to_string(n) + " " + std::string(STEREOCAST_BIN_DIR) +
            "/stereocast-render --width 32 --height 32 --frames 2 --quiet --out " + temp("lost").string());
        EXPECT_EQ(r.code, 1) << n << "\n" << r.output;
        EXPECT_NE(r.output.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << r.output;
        EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
    }
}

} // namespace

namespace {

// Issue 15: a shorter --sequence run after a longer one leaves no frames of the earlier run, and two
// runs into one folder leave one run's files whole (their commits take a lock), never a mix.
TEST(Cli, SequencesAndConcurrentRunsNeverMix) {
    fs::path out = temp("mix");
    fs::remove_all(out);
    ASSERT_EQ(run("--width 24 --height 24 --frames 4 --sequence --quiet --out " + out.string()).code, 0);
    ASSERT_TRUE(fs::exists(out / "sbs_0003.png"));
    ASSERT_EQ(run("--width 24 --height 24 --frames 2 --sequence --quiet --out " + out.string()).code, 0);
    EXPECT_TRUE(fs::exists(out / "sbs_0001.png"));
    EXPECT_FALSE(fs::exists(out / "sbs_0002.png"));
    EXPECT_FALSE(fs::exists(out / "sbs_0003.png"));

    std::string bin = std::string(STEREOCAST_BIN_DIR) + "/stereocast-render --width 40 --height 40 --quiet ";
    std::map<double, std::string> leftOf; // angle -> its left.exr, rendered alone
    for (double angle : {0.0, 40.0}) {
        fs::path alone = temp("alone" + std::to_string(int(angle)));
        ASSERT_EQ(run("--width 40 --height 40 --quiet --angle " + std::to_string(angle) + " --out " +
                      alone.string())
                      .code,
                  0);
        leftOf[angle] = slurp(alone / "left.exr");
    }
    fs::path shared = temp("shared");
    for (int round = 0; round < 3; ++round) {
        CommandResult both = sc::test::runCommand("(" + bin + "--angle 0 --out " + shared.string() + " & " +
                                                  bin + "--angle 40 --out " + shared.string() + " & wait)");
        ASSERT_EQ(both.code, 0) << both.output;
        auto s = nlohmann::json::parse(std::ifstream(shared / "summary.json"));
        double angle = s["per_frame"][0]["angle_deg"].get<double>();
        ASSERT_TRUE(leftOf.count(angle)) << angle;
        EXPECT_TRUE(slurp(shared / "left.exr") == leftOf[angle]) << "left.exr is not the run of summary.json";
    }
}

// Issue 15: SIGINT or SIGTERM during a --sequence leaves none of the run's temporaries in --out,
// and the folder keeps the previous run's files (nothing was committed); the process ends as the
// signal would have ended it.
TEST(Cli, InterruptedSequenceLeavesNoTemporaries) {
    for (const char* sig : {"INT", "TERM"}) {
        fs::path out = temp(std::string("interrupted-") + sig);
        fs::remove_all(out);
        ASSERT_EQ(run("--width 24 --height 24 --quiet --out " + out.string()).code, 0);
        std::string before = slurp(out / "summary.json");
        // Start a long sequence, wait until it has staged a frame, interrupt it.
        // A shell's background job starts with SIGINT ignored; env restores the default action.
        std::string script =
            "(env --default-signal=INT " + std::string(STEREOCAST_BIN_DIR) +
            "/stereocast-render --width 48 --height 48 --frames 400 --sequence --quiet --out " +
            out.string() + " & pid=$!; for i in $(seq 1 600); do ls " + out.string() +
            "/.stereocast-*sbs_*.tmp >/dev/null 2>&1 && break; sleep 0.05; done; kill -" + sig +
            " $pid; wait $pid; echo status=$?)";
        CommandResult r = sc::test::runCommand(script);
        std::string expected = std::string("status=") + (std::string(sig) == "INT" ? "130" : "143");
        EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
        std::size_t temporaries = 0;
        for (const auto& e : fs::directory_iterator(out))
            temporaries +=
                e.path().filename().string().rfind(".stereocast-", 0) == 0 && e.path().extension() == ".tmp";
        EXPECT_EQ(temporaries, 0u) << sig;
        EXPECT_EQ(slurp(out / "summary.json"), before) << sig << ": the previous run's summary stays";
        EXPECT_FALSE(fs::exists(out / "sbs_0000.png")) << sig << ": nothing of the interrupted run committed";
    }
    // A run killed outright (SIGKILL) cannot clean up: the next run into the folder removes what a
    // dead process left, and nothing of a live one.
    fs::path out = temp("killed");
    fs::remove_all(out);
    fs::create_directories(out);
    pid_t dead = 4194000; // above any pid in use on a test machine (pid_max allows up to 2^22)
    while (dead > 1000 && ::kill(dead, 0) == 0)
        --dead;
    std::ofstream(out / (".stereocast-" + std::to_string(dead) + "-0-sbs_0000.png.tmp")) << "stale";
    std::ofstream(out / (".stereocast-" + std::to_string(::getpid()) + "-0-left.png.tmp")) << "live";
    ASSERT_EQ(run("--width 24 --height 24 --quiet --out " + out.string()).code, 0);
    EXPECT_FALSE(fs::exists(out / (".stereocast-" + std::to_string(dead) + "-0-sbs_0000.png.tmp")));
    EXPECT_TRUE(fs::exists(out / (".stereocast-" + std::to_string(::getpid()) + "-0-left.png.tmp")));
}

} // namespace

namespace {

std::set<std::string> visibleFiles(const fs::path& folder) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(folder))
        if (e.path().filename().string().front() != '.') names.insert(e.path().filename().string());
    return names;
}

// Issue 15: manifest.json lists exactly the run's files (sizes as on disk) under the run id of its
// summary.json; a later run with fewer outputs removes the earlier run's other files; a folder
// whose commit was cut short, or whose file was changed, fails `--check` with exit 2.
TEST(Cli, ManifestNamesOneRunWhole) {
    fs::path out = temp("manifest");
    fs::remove_all(out);
    auto expectOneRun = [&](std::size_t files) {
        auto manifest = nlohmann::json::parse(std::ifstream(out / "manifest.json"));
        auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
        EXPECT_EQ(manifest["run_id"], summary["run_id"]);
        std::set<std::string> listed{"manifest.json"};
        for (const auto& f : manifest["files"]) {
            listed.insert(f["name"].get<std::string>());
            EXPECT_EQ(f["bytes"].get<std::uintmax_t>(), fs::file_size(out / f["name"].get<std::string>()));
        }
        EXPECT_EQ(listed, visibleFiles(out));
        EXPECT_EQ(listed.size(), files + 1);
        CommandResult check = run("--check " + out.string());
        EXPECT_EQ(check.code, 0) << check.output;
        EXPECT_NE(check.output.find("intact"), std::string::npos) << check.output;
    };
    ASSERT_EQ(
        run("--width 24 --height 24 --reference --quiet --frames 3 --sequence --out " + out.string()).code,
        0);
    expectOneRun(12); // 5 images, 2 reference images, dssim.png, 3 frames, summary.json
    std::string firstRun = nlohmann::json::parse(std::ifstream(out / "summary.json"))["run_id"];
    ASSERT_EQ(run("--width 24 --height 24 --mode two-pass --quiet --out " + out.string()).code, 0);
    expectOneRun(6);
    EXPECT_NE(nlohmann::json::parse(std::ifstream(out / "summary.json"))["run_id"], firstRun);
    EXPECT_FALSE(fs::exists(out / "right_reference.png"));
    EXPECT_FALSE(fs::exists(out / "sbs_0000.png"));

    std::ofstream(out / "left.png", std::ios::app) << "x";
    CommandResult changed = run("--check " + out.string());
    EXPECT_EQ(changed.code, 2) << changed.output;
    EXPECT_NE(changed.output.find("left.png: differs"), std::string::npos) << changed.output;

    // A commit cut short after its renames (as by SIGKILL) leaves no manifest: the folder says so.
    {
        sc::io::OutputBatch batch;
        batch.add(out / "left.png", "new");
        batch.setManifest(out / "manifest.json", sc::io::newRunId());
        EXPECT_ANY_THROW(batch.commit([] { throw std::runtime_error("cut short"); }));
    }
    CommandResult cut = run("--check " + out.string());
    EXPECT_EQ(cut.code, 2) << cut.output;
    EXPECT_NE(cut.output.find("no manifest"), std::string::npos) << cut.output;
}

} // namespace
