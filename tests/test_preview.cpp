// stereocast-preview under Xvfb: a few frames, a resize during the run, and the screenshot checked:
// 2160x1200, both halves rendered, not identical, and the right eye's view shifted left (disparity).
#include "io/image_io.hpp"
#include "support.hpp"
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

using Shot = sc::test::CommandResult;

Shot runPreviewOnce(const std::string& args, const std::string& env) {
    // xvfb-run starts a private X server (-a: a free display number) for the command. Its own exit
    // status can mask the preview's: it exits 5 when it cannot clean up its temporary folder, which
    // happened once in a while under ctest -j2. The preview's status is echoed and taken from there.
    Shot s = sc::test::runCommand(env +
                                  " xvfb-run -a -s '-screen 0 2400x1400x24' bash -c '\"$@\"; echo "
                                  "stereocast-exit=$?' _ " +
                                  std::string(STEREOCAST_BIN_DIR) + "/stereocast-preview " + args);
    std::size_t at = s.output.rfind("stereocast-exit=");
    if (at != std::string::npos) {
        s.code = std::atoi(s.output.c_str() + at + 16);
        s.output.erase(at, s.output.find('\n', at) - at);
    }
    return s;
}

// A run whose X server failed (sc::test::xServerFailed) is repeated once.
Shot runPreview(const std::string& args, const std::string& env = "") {
    Shot s = runPreviewOnce(args, env);
    if (sc::test::xServerFailed(s.output)) s = runPreviewOnce(args, env);
    return s;
}

bool haveXvfb() {
    return std::system("command -v xvfb-run >/dev/null 2>&1") == 0;
}

// Brightness-weighted centroid column of one half of the screenshot, in that half's coordinates.
double centroid(const sc::ImageRGBA& img, std::uint32_t x0, std::uint32_t x1, double& mass) {
    double sx = 0;
    mass = 0;
    for (std::uint32_t y = 0; y < img.height; ++y)
        for (std::uint32_t x = x0; x < x1; ++x) {
            const auto& p = img.at(x, y);
            double w = p.r + p.g + p.b;
            mass += w;
            sx += w * (x - x0 + 0.5);
        }
    return mass > 0 ? sx / mass : -1;
}

// A 2160x1200 screenshot with both halves rendered, different, and the right eye's content further
// left (disparity).
void checkScreenshot(const std::string& args, const std::string& tag) {
    fs::path shot =
        fs::temp_directory_path() / ("stereocast-preview-" + tag + std::to_string(::getpid()) + ".png");
    Shot s = runPreview("--frames 6 --scale 0.125 --no-rotate --validation --screenshot " + shot.string() +
                        " " + args);
    ASSERT_EQ(s.code, 0) << s.output;
    EXPECT_EQ(s.output.find("validation:"), std::string::npos) << s.output;
    ASSERT_TRUE(fs::exists(shot)) << s.output;
    sc::ImageRGBA img = sc::io::readPng(shot);
    ASSERT_EQ(img.width, 2160u);
    ASSERT_EQ(img.height, 1200u);
    double massL = 0, massR = 0;
    double xl = centroid(img, 0, 1080, massL), xr = centroid(img, 1080, 2160, massR);
    EXPECT_GT(massL, 1000.0) << "left half empty";
    EXPECT_GT(massR, 1000.0) << "right half empty";
    double diff = 0;
    for (std::uint32_t y = 0; y < img.height; ++y)
        for (std::uint32_t x = 0; x < 1080; ++x)
            diff += std::abs(img.at(x, y).g - img.at(x + 1080, y).g);
    EXPECT_GT(diff, 100.0) << "the halves are identical";
    // The Vive's right eye sees the volume further left: principal-point shift plus e / z.
    EXPECT_GT(xl - xr, 20.0) << "left centroid " << xl << ", right centroid " << xr;
}

TEST(Preview, ScreenshotUnderXvfb) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed (./test.sh installs it)";
    checkScreenshot("--resize-test", "layers");
}

TEST(Preview, FusedModeScreenshot) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed (./test.sh installs it)";
    checkScreenshot("--mode fused --subpixel", "fused");
}

// Fused mode past llvmpipe's loop limit (heavy shading, a faint TF): the first frame's span is a guess
// without probe counts and runs past the budget; the renderer casts it again before it is shown, so
// even a one-frame session shows the left eye that two-pass shows (docs/notes.md §20).
TEST(Preview, FusedFramePastTheLoopBudgetIsCastAgainBeforeItIsShown) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed (./test.sh installs it)";
    fs::path dir = sc::test::tempDir("preview-fused-loops");
    std::ofstream(dir / "faint.json")
        << R"({"name": "faint", "points": [{"value": 0, "color": [1, 1, 1], "alpha": 0.01},
                                  {"value": 1, "color": [1, 1, 1], "alpha": 0.01}]})";
    auto shot = [&](const std::string& mode) {
        fs::path png = dir / (mode + ".png");
        Shot s = runPreview("--frames 1 --scale 0.6 --no-rotate --volume box --tf " +
                            (dir / "faint.json").string() +
                            " --shading random --shading-samples 64 --validation --mode " + mode +
                            " --screenshot " + png.string());
        EXPECT_EQ(s.code, 0) << s.output;
        EXPECT_EQ(s.output.find("validation:"), std::string::npos) << s.output;
        return sc::io::readPng(png);
    };
    sc::ImageRGBA fused = shot("fused"), twoPass = shot("two-pass");
    ASSERT_EQ(fused.width, 2160u);
    ASSERT_EQ(twoPass.width, 2160u);
    double maxDiff = 0, mass = 0;
    for (std::uint32_t y = 0; y < fused.height; ++y)
        for (std::uint32_t x = 0; x < 1080; ++x) {
            const auto &a = fused.at(x, y), &b = twoPass.at(x, y);
            maxDiff = std::max({maxDiff, double(std::abs(a.r - b.r)), double(std::abs(a.g - b.g)),
                                double(std::abs(a.b - b.b))});
            mass += b.r + b.g + b.b;
        }
    EXPECT_GT(mass, 1000.0) << "the left eye is empty";
    EXPECT_LE(maxDiff, 1.0 / 255.0) << "the fused left eye differs from the two-pass one: rays cut short?";
}

// +, -, + change L three times: new stereo targets each time, the volume uploaded once.
TEST(Preview, LayerKeysRebuildOnlyTheTargets) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    Shot s = runPreview("--frames 5 --scale 0.1 --no-rotate --validation --keys =-=");
    ASSERT_EQ(s.code, 0) << s.output;
    EXPECT_NE(s.output.find("volume uploaded 1 time(s), stereo targets built 4 time(s)"), std::string::npos)
        << s.output;
    Shot bad = runPreview("--frames 2 --keys '=?'");
    EXPECT_EQ(bad.code, 2) << bad.output;
    EXPECT_NE(bad.output.find("--keys"), std::string::npos) << bad.output;
}

// Every 16 frames (at frame 8) the preview measures the right eye against the two-pass one.
TEST(Preview, ReportsTheHolesFigure) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    Shot s = runPreview("--frames 10 --scale 0.1 --validation");
    ASSERT_EQ(s.code, 0) << s.output;
    EXPECT_NE(s.output.find("right eye against two-pass: DSSIM"), std::string::npos) << s.output;
    EXPECT_NE(s.output.find("% of lit pixels"), std::string::npos) << s.output;
}

// A lost device mid-run (injected at the 12th submission) ends the preview with a message, exit 1.
TEST(Preview, LostDeviceEndsWithAMessage) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    Shot s = runPreview("--frames 20 --scale 0.1", "STEREOCAST_FAIL_SUBMIT=12");
    EXPECT_EQ(s.code, 1) << s.output;
    EXPECT_NE(s.output.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << s.output;
    EXPECT_EQ(s.output.find("terminate"), std::string::npos) << s.output;
}

// --frame-log: a header and one line per frame, the last included; a log that cannot be written is
// an input error naming it, also when the disk fills only at the end (/dev/full).
TEST(Preview, FrameLogHasEveryFrame) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    fs::path log = fs::temp_directory_path() / ("stereocast-frames-" + std::to_string(::getpid()) + ".csv");
    Shot s = runPreview("--frames 3 --scale 0.1 --frame-log " + log.string());
    ASSERT_EQ(s.code, 0) << s.output;
    std::ifstream f(log);
    std::vector<std::string> lines;
    for (std::string line; std::getline(f, line);)
        lines.push_back(line);
    ASSERT_EQ(lines.size(), 4u) << s.output;
    EXPECT_EQ(lines[0], "frame,gpu_ms,wall_ms,scale,step_factor,moving,still");
    for (int n = 0; n < 3; ++n)
        EXPECT_EQ(lines[std::size_t(n) + 1].rfind(std::to_string(n) + ",", 0), 0u)
            << lines[std::size_t(n) + 1];
    fs::remove(log);
    for (const char* bad : {"/nonexistent-dir/frames.csv", "/dev/full"}) {
        Shot refused = runPreview(std::string("--frames 3 --scale 0.1 --frame-log ") + bad);
        EXPECT_EQ(refused.code, 2) << bad << ": " << refused.output;
        EXPECT_NE(refused.output.find("--frame-log"), std::string::npos) << refused.output;
    }
}

TEST(Preview, TwoPassModeAndBadOptions) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    Shot s = runPreview("--frames 2 --scale 0.1 --mode two-pass --shading phong --validation");
    EXPECT_EQ(s.code, 0) << s.output;
    EXPECT_EQ(s.output.find("validation:"), std::string::npos) << s.output;
    Shot bad = runPreview("--frames 1 --present sometimes");
    EXPECT_EQ(bad.code, 2) << bad.output;
    EXPECT_NE(bad.output.find("sometimes"), std::string::npos) << bad.output;
    for (const char* option : {"--hud-depth -1", "--hud-depth nan", "--hud-depth 0.1", "--hud-depth 1e-320",
                               "--target-ms nan", "--target-ms -5", "--keys ?"}) {
        Shot refused = runPreview(std::string("--frames 1 ") + option);
        EXPECT_EQ(refused.code, 2) << option << ": " << refused.output;
        EXPECT_NE(refused.output.find(std::string(option).substr(0, std::string(option).find(' '))),
                  std::string::npos)
            << refused.output;
    }
}

// Issue 16: the chest CT and the MRI open lit, with their preset, filling the view.
TEST(Preview, FirstLookOfTheSharedCtAndMri) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    std::string root = sc::test::sharedDataDir();
    if (root.empty()) GTEST_SKIP() << "../shared/data is not present";
    const std::pair<std::string, std::string> cases[] = {
        {root + "/ct_chest_pancreas_dicom/series",
         "CT (DICOM Modality (0008,0060) is CT): transfer function ct-bone-hu"},
        {root + "/mri_brain/ch2.nii.gz", "MR (a NIfTI file"}};
    for (const auto& [volume, says] : cases) {
        fs::path shot =
            fs::temp_directory_path() / ("stereocast-preview-look" + std::to_string(::getpid()) + ".png");
        Shot s = runPreview("--volume " + volume + " --frames 3 --scale 0.125 --no-rotate --screenshot " +
                            shot.string());
        ASSERT_EQ(s.code, 0) << s.output;
        EXPECT_NE(s.output.find(says), std::string::npos) << s.output;
        EXPECT_NE(s.output.find("Phong shading"), std::string::npos) << s.output;
        sc::ImageRGBA img = sc::io::readPng(shot);
        EXPECT_GT(sc::test::litRowShare(img, 0, img.width / 2), 0.4)
            << volume << ": the content fills the view";
    }
}

} // namespace

namespace {

// Issue 13, cuts in the preview: C adds a plane through the phantom's centre (less of it remains in
// view), ] moves it further (less still), and C with a plane given turns the cut off (the image of
// no cut, exactly).
TEST(Preview, CutKeysOpenAndMoveThePlane) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    auto shot = [](const std::string& args, const std::string& tag, std::string* output = nullptr) {
        fs::path file = fs::temp_directory_path() /
                        ("stereocast-preview-cut" + tag + std::to_string(::getpid()) + ".png");
        Shot s =
            runPreview("--frames 8 --scale 0.125 --no-rotate --screenshot " + file.string() + " " + args);
        EXPECT_EQ(s.code, 0) << s.output;
        if (output) *output = s.output;
        return sc::io::readPng(file);
    };
    auto mass = [](const sc::ImageRGBA& img) {
        double m = 0;
        centroid(img, 0, img.width / 2, m);
        return m;
    };
    std::string said;
    sc::ImageRGBA whole = shot("", "whole"), cut = shot("--keys C", "cut", &said);
    EXPECT_NE(said.find("cuts on"), std::string::npos) << said;
    sc::ImageRGBA moved = shot("--keys 'C]]]]'", "moved", &said);
    EXPECT_NE(said.find("cut plane moved to"), std::string::npos) << said;
    EXPECT_LT(mass(cut), 0.95 * mass(whole));
    EXPECT_GT(mass(cut), 0.05 * mass(whole)) << "half the phantom remains";
    EXPECT_LT(mass(moved), 0.95 * mass(cut));
    sc::ImageRGBA off = shot("--clip-plane 0,0,1,-32 --keys C", "off", &said);
    EXPECT_NE(said.find("cuts off"), std::string::npos) << said;
    EXPECT_TRUE(off.pixels == whole.pixels) << "with the cut off, the image of no cut";
}

} // namespace

namespace {

// Issue 13, surfaces in the preview: the skull of the shared head CT over an invisible volume fills
// the view in both halves; G hides it.
TEST(Preview, MeshesShowAndHide) {
    if (!haveXvfb()) GTEST_SKIP() << "xvfb-run is not installed";
    std::string root = sc::test::sharedDataDir();
    if (root.empty()) GTEST_SKIP() << "../shared/data is not present";
    auto shot = [&](const std::string& keys, const std::string& tag, std::string* said) {
        fs::path file = fs::temp_directory_path() /
                        ("stereocast-preview-mesh" + tag + std::to_string(::getpid()) + ".png");
        Shot s = runPreview(
            "--volume " + root +
            "/ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr --window 9000,10 --mesh " + root +
            "/meshes/ct0051_skull.glb --frames 3 --scale 0.125 --no-rotate --screenshot " + file.string() +
            keys);
        EXPECT_EQ(s.code, 0) << s.output;
        *said = s.output;
        return sc::io::readPng(file);
    };
    std::string said;
    sc::ImageRGBA shown = shot("", "shown", &said);
    EXPECT_GT(sc::test::litRowShare(shown, 0, shown.width / 2), 0.3) << "the skull, left half";
    EXPECT_GT(sc::test::litRowShare(shown, shown.width / 2, shown.width), 0.3) << "the skull, right half";
    sc::ImageRGBA hidden = shot(" --keys G", "hidden", &said);
    EXPECT_NE(said.find("surfaces hidden"), std::string::npos) << said;
    EXPECT_LT(sc::test::litRowShare(hidden), 0.05) << "nothing but the invisible volume";
}

} // namespace
