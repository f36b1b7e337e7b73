// The preview's control panel and frame-time governor.
// - Unit: the governor against a synthetic cost model (it holds the target, does not oscillate on
//   noise, refines a still view to full quality); the panel's placement against the closed form
//   of the Vive profile's disparity; edited transfer functions against parsed ones.
// - Real input (Xvfb and xdotool, as a user at the desktop): the panel toggled with H shows in both
//   halves at its depth's disparity, measured from screenshots; a right drag sets window/level as
//   documented; a TF point dragged in the panel's editor moves where the drag says. Each run checks
//   that nothing else moved (the view's angle, pitch and zoom as the preview reports them).
#include "io/image_io.hpp"
#include "present/governor.hpp"
#include "present/hud.hpp"
#include "stereo/rig.hpp"
#include "support.hpp"
#include "volume/transfer_function.hpp"
#include <cmath>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>

namespace {

namespace fs = std::filesystem;
using sc::present::Governor;
using sc::present::Quality;

// The cost model the governor assumes, with noise: a * (scale / full)^2 / step.
double syntheticMs(const Quality& q, double full, double a, std::mt19937& rng, double noise) {
    std::normal_distribution<double> n(1.0, noise);
    double s = q.scale / full;
    return a * s * s / q.stepFactor * std::max(0.5, n(rng));
}

TEST(Governor, HoldsTheTargetWithoutOscillating) {
    Governor g({.targetMs = 20.0, .fullScale = 1.0, .panelWidth = 1080, .panelHeight = 1200});
    std::mt19937 rng(7);
    Quality q = g.quality();
    std::vector<double> times, scales;
    for (int frame = 0; frame < 200; ++frame) {
        double ms = syntheticMs(q, 1.0, 80.0, rng, 0.05); // full quality: 4x the target
        q = g.update(ms, q, true, frame * 0.02);
        if (frame >= 50) times.push_back(syntheticMs(q, 1.0, 80.0, rng, 0.0)), scales.push_back(q.scale);
    }
    std::sort(times.begin(), times.end());
    double median = times[times.size() / 2];
    EXPECT_NEAR(median, 20.0, 0.2 * 20.0) << "median frame time off the target";
    std::size_t changes = 0;
    for (std::size_t i = 1; i < scales.size(); ++i)
        changes += scales[i] != scales[i - 1];
    EXPECT_LE(changes, 2u) << "the scale kept changing under 5% noise";
    EXPECT_EQ(q.stepFactor, Governor::kMovingStepFactor);
    // 80 ms at full quality, 1.5x cheaper steps: scale^2 <= 0.95 * 20 * 1.5 / 80 -> scale <= 0.597.
    EXPECT_LE(q.scale, 0.597);
    EXPECT_GE(q.scale, 0.597 * std::exp2(-1.0 / 8.0) - 1e-9) << "more than one level below the best fit";
}

// A cost the governor does not model: a fixed 15 ms per frame (blits, presentation, the per-frame
// set-up) beside the part that scales with the pixels and the samples.
TEST(Governor, HoldsTheTargetUnderAFixedOverhead) {
    Governor g({.targetMs = 30.0, .fullScale = 1.0, .panelWidth = 1080, .panelHeight = 1200});
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(1.0, 0.05);
    Quality q = g.quality();
    std::vector<double> times;
    for (int frame = 0; frame < 200; ++frame) {
        double ms = (15.0 + 65.0 * q.scale * q.scale / q.stepFactor) * noise(rng);
        if (frame >= 60) times.push_back(ms);
        q = g.update(ms, q, true, frame * 0.03);
    }
    std::sort(times.begin(), times.end());
    EXPECT_NEAR(times[times.size() / 2], 30.0, 0.2 * 30.0);
}

TEST(Governor, RefinesAStillViewAndResumesWhereItWas) {
    Governor g({.targetMs = 20.0, .fullScale = 0.5, .panelWidth = 1080, .panelHeight = 1200});
    std::mt19937 rng(3);
    Quality q = g.quality();
    double t = 0;
    for (int frame = 0; frame < 60; ++frame, t += 0.03)
        q = g.update(syntheticMs(q, 0.5, 60.0, rng, 0.02), q, true, t);
    Quality moving = q;
    EXPECT_LT(moving.scale, 0.5);
    // Still: within 0.5 s of the last motion nothing changes, after it full quality.
    q = g.update(syntheticMs(q, 0.5, 60.0, rng, 0.02), q, false, t + 0.2);
    EXPECT_EQ(q, moving);
    q = g.update(syntheticMs(q, 0.5, 60.0, rng, 0.02), q, false, t + 0.6);
    EXPECT_EQ(q, (Quality{0.5, 1.0}));
    EXPECT_TRUE(g.still());
    // The slow full-quality frame does not move the moving level.
    q = g.update(60.0, q, true, t + 0.7);
    EXPECT_EQ(q, moving);
}

TEST(Governor, OffMeansFullQuality) {
    Governor g({.targetMs = 0.0, .fullScale = 0.75});
    EXPECT_FALSE(g.enabled());
    EXPECT_EQ(g.update(500.0, {0.75, 1.0}, true, 0.0), (Quality{0.75, 1.0}));
    // Never below a quarter of full scale, nor below 64 pixels a side.
    Governor small({.targetMs = 1.0, .fullScale = 0.1, .panelWidth = 1080, .panelHeight = 1200});
    Quality q = small.quality();
    for (int i = 0; i < 100; ++i)
        q = small.update(1000.0, q, true, i * 0.01);
    EXPECT_GE(q.scale * 1080, 64.0 - 1e-9);
    EXPECT_GE(q.scale, 0.025 - 1e-12);
}

// The Vive's shift of a point at depth z, from its JSON as a reader of the file would compute it:
// pixels per tangent k = width / (right - left), principal shift c = the right eye's left tangent
// (the mirror image: -right of the left eye) minus the left eye's.
double viveShift(double z) {
    std::ifstream f(fs::path(STEREOCAST_SOURCE_DIR) / "config/hmd/vive.json");
    nlohmann::json j = nlohmann::json::parse(f);
    double l = j["left_eye"]["left"], r = j["left_eye"]["right"];
    double k = j["width"].get<double>() / (r - l), c = -r - l;
    return k * (j["eye_distance_m"].get<double>() / z + c);
}

TEST(Panel, PlacementHasTheDepthsDisparity) {
    auto profile = sc::stereo::loadHmdProfile("vive");
    for (std::uint32_t width : {135u, 540u, 1080u}) {
        sc::stereo::RigOptions ro;
        ro.width = width, ro.height = width * 10 / 9;
        sc::stereo::StereoRig rig(profile, ro);
        for (double z : {0.4, 0.6, 2.0}) {
            auto p = sc::present::placePanel(rig, {1080, 1200}, {400, 760}, z);
            EXPECT_NEAR(p.disparity(), viveShift(z), 0.5 + 1e-9) << "width " << width << ", z " << z;
            EXPECT_EQ(p.leftOrigin.y, p.rightOrigin.y);
            EXPECT_GE(std::min(p.leftOrigin.x, p.rightOrigin.x), 0.0) << "a copy leaves its half";
            EXPECT_LE(std::max(p.leftOrigin.x, p.rightOrigin.x) + 400, 1080.0) << "a copy leaves its half";
        }
    }
}

TEST(Panel, DefaultDepthStaysFusable) {
    auto profile = sc::stereo::loadHmdProfile("vive");
    sc::stereo::RigOptions ro;
    ro.width = 540, ro.height = 600;
    sc::stereo::StereoRig base(profile, ro);
    // Unzoomed, the front face of the cube inscribed in the radius-1 sphere at D = h + 1.
    EXPECT_NEAR(sc::present::defaultPanelDepth(base, false),
                0.95 * (base.nearPlane() + 1.0 - 1.0 / std::sqrt(3.0)), 1e-9);
    for (double zoom : {0.53, 0.3}) { // the preview's wheel moves the rig (0.3: its limit)
        ro.nearPlane = base.nearPlane(), ro.distance = base.distance() * zoom;
        sc::stereo::StereoRig near(profile, ro);
        EXPECT_GE(sc::present::defaultPanelDepth(near, false), 0.3) << "zoom " << zoom;
        EXPECT_GE(sc::present::defaultPanelDepth(near, true), 0.3) << "zoom " << zoom;
        auto p = sc::present::placePanel(near, {1080, 1200}, {400, 760},
                                         sc::present::defaultPanelDepth(near, false));
        EXPECT_LE(std::max(p.leftOrigin.x, p.rightOrigin.x) + 400, 1080.0) << "a copy leaves its half";
    }
}

TEST(Panel, EditedTransferFunctionsMatchParsedOnes) {
    auto parsed = sc::TransferFunction::fromJson(
        R"({"points": [{"value": 0, "color": [0, 0, 0], "alpha": 0},
                       {"value": 0.4, "color": [1, 0.5, 0], "alpha": 0.25},
                       {"value": 1, "color": [1, 1, 1], "alpha": 1}]})",
        "test");
    auto edited = sc::TransferFunction::fromPoints("edited", parsed.points(), std::nullopt);
    EXPECT_EQ(edited.halfTable(), parsed.halfTable());
    auto points = parsed.points();
    points[1].alpha = 0.75f;
    auto changed = sc::TransferFunction::fromPoints("edited", points, std::nullopt);
    EXPECT_NEAR(changed.table()[102].a, 0.75f, 0.01f); // texel 102's centre: value 0.4004
    std::swap(points[0], points[1]);
    sc::test::expectError(sc::ErrorKind::Input,
                          [&] { sc::TransferFunction::fromPoints("edited", points, {}); },
                          {"edited", "left of the previous"});
}

// ---- Real input under Xvfb -------------------------------------------------------------------

bool haveX() {
    return std::system("command -v xvfb-run >/dev/null 2>&1 && command -v xdotool >/dev/null 2>&1") == 0;
}

struct Session {
    int code = -1;
    std::string output, log;
    fs::path dir;
    sc::ImageRGBA shot(int n) const { return sc::io::readPng(dir / ("shot-" + std::to_string(n) + ".png")); }
};

// Starts the preview under a private X server, waits for its window, runs `actions` (bash, with
// $wid, $X, $Y the window and its corner, `shot N` to press F12 and wait for shot-N.png, and `panel`
// setting $PX $PY (the left copy's corner on screen) and $EX $EY $EW $EH (the TF editor's canvas in
// the panel) from the preview's report), then presses Q.
Session runSession(const std::string& tag, const std::string& args, const std::string& actions) {
    Session s;
    s.dir = sc::test::tempDir("hud-" + tag);
    fs::remove_all(s.dir);
    fs::create_directories(s.dir);
    std::ofstream script(s.dir / "session.sh");
    script
        << "out=" << s.dir.string() << "\n"
        << STEREOCAST_BIN_DIR << "/stereocast-preview --no-rotate --scale 0.125 --validation --screenshot "
        << "$out/shot.png " << args << " > $out/log 2>&1 &\n"
        << "pid=$!\n"
           "for i in $(seq 150); do wid=$(xdotool search --name '^stereocast-preview' 2>/dev/null | head -1);"
           " [ -n \"$wid\" ] && break; sleep 0.2; done\n"
           "[ -n \"$wid\" ] || { echo 'no window'; kill $pid; exit 3; }\n"
           "eval $(xdotool getwindowgeometry --shell $wid)\n"
           "sleep 1\n"
           "shot() { xdotool key --window $wid F12; for i in $(seq 150); do [ -f $out/shot-$1.png ] && "
           "break; sleep 0.2; done; sleep 0.3; }\n"
           "panel() { line=$(grep -m1 'panel at depth' $out/log);\n"
           "  PX=$(echo \"$line\" | sed -E 's/.*left half \\(([-0-9.]+), ([-0-9.]+)\\).*/\\1/'); PX=$((X + "
           "PX))\n"
           "  PY=$(echo \"$line\" | sed -E 's/.*left half \\(([-0-9.]+), ([-0-9.]+)\\).*/\\2/'); PY=$((Y + "
           "PY))\n"
           "  read EX EY EW EH <<< $(echo \"$line\" | sed -E "
           "'s/.*TF editor at \\(([-0-9.]+), ([-0-9.]+)\\) ([0-9.]+)x([0-9.]+).*/\\1 \\2 \\3 \\4/'); }\n"
        << actions << "\n"
        << "xdotool key --window $wid q\nwait $pid; echo stereocast-exit=$?\n";
    script.close();
    auto run = [&] {
        return sc::test::runCommand("xvfb-run -a -s '-screen 0 2400x1400x24' bash " +
                                    (s.dir / "session.sh").string());
    };
    auto r = run();
    std::ifstream firstLog(s.dir / "log");
    std::string first(std::istreambuf_iterator<char>(firstLog), {});
    if (sc::test::xServerFailed(first)) r = run();
    s.output = r.output;
    std::size_t at = r.output.rfind("stereocast-exit=");
    s.code = at == std::string::npos ? -1 : std::atoi(r.output.c_str() + at + 16);
    std::ifstream log(s.dir / "log");
    s.log.assign(std::istreambuf_iterator<char>(log), {});
    return s;
}

struct FinalView {
    double angle = -1, pitch = -1, zoom = -1, level = 0, width = 0;
    std::vector<std::pair<double, double>> points; // value, alpha
};

FinalView finalView(const std::string& log) {
    FinalView v;
    std::smatch m;
    std::regex line(
        R"(final view: angle ([-0-9.]+), pitch ([-0-9.]+), zoom ([-0-9.]+), window (none|([-0-9.]+),([-0-9.]+)), tf [^:]*:(.*))");
    if (!std::regex_search(log, m, line)) return v;
    v.angle = std::stod(m[1]), v.pitch = std::stod(m[2]), v.zoom = std::stod(m[3]);
    if (m[4] != "none") v.level = std::stod(m[5]), v.width = std::stod(m[6]);
    std::string rest = m[7];
    std::regex point(R"(([0-9.]+):([0-9.]+))");
    for (auto it = std::sregex_iterator(rest.begin(), rest.end(), point); it != std::sregex_iterator(); ++it)
        v.points.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
    return v;
}

// The phantom's TF points as the preview reports them: point `moved` at (value, alpha) within one
// editor pixel (1/384 in value, 1/120 in opacity: the pointer lands on whole pixels), the others
// where the preset has them.
void expectPoints(const FinalView& v, std::size_t moved, double value, double alpha) {
    auto original = sc::TransferFunction::load("phantom").points();
    ASSERT_EQ(v.points.size(), original.size());
    for (std::size_t i = 0; i < original.size(); ++i) {
        bool m = i == moved;
        EXPECT_NEAR(v.points[i].first, m ? value : original[i].value, m ? 1.0 / 384 + 1e-4 : 1e-4)
            << "point " << i;
        EXPECT_NEAR(v.points[i].second, m ? alpha : original[i].alpha, m ? 1.0 / 120 + 1e-4 : 1e-4)
            << "point " << i;
    }
}

// Session actions: the left button pressed on the TF editor at x = `x` (a shell expression in the
// canvas's pixels, $EW its width) and opacity `alpha`; $px $py keep the position.
std::string pressOnEditor(const std::string& x, double alpha) {
    return "panel\npx=$(awk \"BEGIN { printf \\\"%d\\\", $PX + $EX + " + x +
           " }\"); py=$(awk \"BEGIN { printf \\\"%d\\\", $PY + $EY + " + std::to_string(1.0 - alpha) +
           " * $EH }\")\nxdotool mousemove $px $py mousedown 1; sleep 0.5\n";
}

// The session ended well (exit 0, not a validation message); the view it reports.
FinalView endedWell(const Session& s) {
    [&] { ASSERT_EQ(s.code, 0) << s.output << s.log; }();
    EXPECT_EQ(s.log.find("validation:"), std::string::npos) << s.log;
    return finalView(s.log);
}

void expectUnmoved(const FinalView& v) {
    EXPECT_EQ(v.angle, 0.0);
    EXPECT_EQ(v.pitch, 0.0);
    EXPECT_EQ(v.zoom, 1.0);
}

double meanLuminance(const sc::ImageRGBA& img, std::uint32_t x0, std::uint32_t x1) {
    double sum = 0;
    for (std::uint32_t y = 0; y < img.height; ++y)
        for (std::uint32_t x = x0; x < x1; ++x)
            sum += img.at(x, y).r + img.at(x, y).g + img.at(x, y).b;
    return sum / (3.0 * img.height * (x1 - x0));
}

// The 99.9th percentile of luminance in columns [x0, x1): the brightest structures, not one pixel.
double brightest(const sc::ImageRGBA& img, std::uint32_t x0, std::uint32_t x1) {
    std::vector<double> l;
    for (std::uint32_t y = 0; y < img.height; ++y)
        for (std::uint32_t x = x0; x < x1; ++x)
            l.push_back((img.at(x, y).r + img.at(x, y).g + img.at(x, y).b) / 3.0);
    std::nth_element(l.begin(), l.begin() + std::ptrdiff_t(l.size() * 999 / 1000), l.end());
    return l[l.size() * 999 / 1000];
}

// Bounding box of the pixels that differ between a and b within columns [x0, x1).
struct Box {
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
};
Box differing(const sc::ImageRGBA& a, const sc::ImageRGBA& b, std::uint32_t x0, std::uint32_t x1) {
    Box box;
    for (std::uint32_t y = 0; y < a.height; ++y)
        for (std::uint32_t x = x0; x < x1; ++x)
            if (a.at(x, y) != b.at(x, y)) {
                int lx = int(x - x0);
                box.x0 = std::min(box.x0, lx), box.x1 = std::max(box.x1, lx);
                box.y0 = std::min(box.y0, int(y)), box.y1 = std::max(box.y1, int(y));
            }
    return box;
}

TEST(HudInput, PanelShowsInBothEyesAtItsDisparity) {
    if (!haveX()) GTEST_SKIP() << "xvfb-run or xdotool is not installed (./test.sh installs them)";
    Session s = runSession("panel", "--hud-depth 0.6",
                           "shot 1\nxdotool key --window $wid h\nsleep 1\nshot 2\n"
                           "xdotool key --window $wid h\nsleep 1\nshot 3");
    ASSERT_EQ(s.code, 0) << s.output << s.log;
    EXPECT_EQ(s.log.find("validation:"), std::string::npos) << s.log;
    sc::ImageRGBA hidden = s.shot(1), shown = s.shot(2), hiddenAgain = s.shot(3);
    ASSERT_EQ(shown.width, 2160u);
    Box left = differing(hidden, shown, 0, 1080), right = differing(hidden, shown, 1080, 2160);
    // Both copies whole: 400 x 760 pixels.
    EXPECT_EQ(left.x1 - left.x0 + 1, 400) << "left copy " << left.x0 << ".." << left.x1;
    EXPECT_EQ(right.x1 - right.x0 + 1, 400) << "right copy " << right.x0 << ".." << right.x1;
    EXPECT_EQ(left.y1 - left.y0 + 1, 760);
    EXPECT_EQ(left.y0, right.y0) << "the copies are not level";
    EXPECT_NEAR(double(left.x0 - right.x0), viveShift(0.6), 1.0) << "measured disparity";
    // Where it is drawn is where the preview hit-tests the pointer (the corners it reports).
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        s.log, m, std::regex(R"(left half \(([-0-9.]+), ([-0-9.]+)\), right half \(([-0-9.]+), )")))
        << s.log;
    EXPECT_EQ(left.x0, std::stoi(m[1]));
    EXPECT_EQ(left.y0, std::stoi(m[2]));
    EXPECT_EQ(right.x0, std::stoi(m[3]));
    // The same panel image in both: its opaque title bar matches row for row.
    for (int y = left.y0; y < left.y0 + 12; ++y)
        for (int x = 0; x < 400; ++x)
            ASSERT_EQ(shown.at(std::uint32_t(left.x0 + x), std::uint32_t(y)),
                      shown.at(std::uint32_t(1080 + right.x0 + x), std::uint32_t(y)))
                << "panel pixel (" << x << ", " << y - left.y0 << ")";
    // Hidden again: the frame is the first one, pixel for pixel (nothing else moved).
    EXPECT_EQ(sc::test::compareImages(hidden, hiddenAgain, 0.0).maxAbs, 0.0);
    expectUnmoved(finalView(s.log));
}

TEST(HudInput, RightDragSetsWindowAndLevel) {
    if (!haveX()) GTEST_SKIP() << "xvfb-run or xdotool is not installed (./test.sh installs them)";
    // Up 80 pixels, then right 100, in steps, starting on the volume (the panel is hidden).
    std::string drag =
        "xdotool mousemove $((X + 700)) $((Y + 700)) mousedown 3; sleep 0.5\n"
        "for d in 20 40 60 80; do xdotool mousemove $((X + 700)) $((Y + 700 - d)); sleep 0.15; done\n"
        "sleep 0.5; xdotool mouseup 3; sleep 0.6\nshot 2\n"
        "xdotool mousemove $((X + 700)) $((Y + 700)) mousedown 3; sleep 0.5\n"
        "for d in 25 50 75 100; do xdotool mousemove $((X + 700 + d)) $((Y + 700)); sleep 0.15; done\n"
        "sleep 0.5; xdotool mouseup 3; sleep 0.6\nshot 3\n"
        // Down 40 in one burst, faster than a frame: the press's own position counts.
        "xdotool mousemove $((X + 700)) $((Y + 700)) mousedown 3 mousemove $((X + 700)) "
        "$((Y + 720)) mousemove $((X + 700)) $((Y + 740)) mouseup 3; sleep 0.8";
    Session s = runSession("window", "", "shot 1\n" + drag);
    FinalView v = endedWell(s);
    ASSERT_FALSE(HasFatalFailure());
    // The phantom has no window: the drag starts from its whole range, level 0.5, width 1. Up 80:
    // level + 80 x 0.25% of the width; right 100: width x e^(100/200); down 40: level - 40 x 0.25%
    // of that width.
    EXPECT_NEAR(v.level, 0.5 + 80 * 0.0025 - 40 * 0.0025 * std::exp(0.5), 1e-4);
    EXPECT_NEAR(v.width, std::exp(0.5), 1e-4);
    expectUnmoved(v);
    sc::ImageRGBA before = s.shot(1), raised = s.shot(2), widened = s.shot(3);
    // A higher level maps every value lower in the TF: the phantom's opacity rises with value, so
    // the image darkens.
    EXPECT_LT(meanLuminance(raised, 0, 1080), 0.9 * meanLuminance(before, 0, 1080));
    EXPECT_GT(sc::test::compareImages(raised, widened, 0.0).maxAbs, 0.05) << "the width drag changed nothing";
}

TEST(HudInput, DraggedTfPointMovesWhereTheDragSays) {
    if (!haveX()) GTEST_SKIP() << "xvfb-run or xdotool is not installed (./test.sh installs them)";
    // The phantom's last point (value 1, opacity 0.5) taken one pixel inside the editor's right edge
    // and dragged down by 60 editor pixels: opacity 0.
    std::string drag = pressOnEditor("$EW - 1", 0.5) +
                       "for d in 15 30 45 60; do xdotool mousemove $px $((py + d)); sleep 0.15; done\n"
                       "sleep 0.5; xdotool mouseup 1; sleep 0.6\nshot 2";
    Session s = runSession("tf", "--hud --hud-depth 0.6", "shot 1\n" + drag);
    FinalView v = endedWell(s);
    ASSERT_FALSE(HasFatalFailure());
    auto original = sc::TransferFunction::load("phantom").points();
    expectPoints(v, original.size() - 1, 1.0 - 1.0 / 384, original.back().alpha - 60.0 / 120.0);
    expectUnmoved(v);
    // The densest, whitest values fade: the brightest pixels of the right eye (the panel covers
    // none of its middle) are the dense spheres' cores, and they darken.
    sc::ImageRGBA before = s.shot(1), after = s.shot(2);
    double top0 = brightest(before, 1080 + 500, 2160), top1 = brightest(after, 1080 + 500, 2160);
    EXPECT_LT(top1, 0.95 * top0) << "brightest pixel before " << top0 << ", after " << top1;
}

// A right click while a point is held used to remove the held point and hand its index to the next
// point, which then jumped to the pointer (or, on the last point, wrote past the end).
TEST(HudInput, RightClickWhileDraggingKeepsTheHeldPoint) {
    if (!haveX()) GTEST_SKIP() << "xvfb-run or xdotool is not installed (./test.sh installs them)";
    // The phantom's point 5 (value 0.6, opacity 0.05): held, right-clicked, dragged up 36 pixels.
    std::string drag = pressOnEditor("0.6 * $EW", 0.05) +
                       "xdotool mousedown 3; sleep 0.4; xdotool mouseup 3; sleep 0.4\n"
                       "for d in 12 24 36; do xdotool mousemove $px $((py - d)); sleep 0.15; done\n"
                       "sleep 0.5; xdotool mouseup 1; sleep 0.6";
    Session s = runSession("tf-right", "--hud --hud-depth 0.6", drag);
    ASSERT_EQ(s.code, 0) << s.output << s.log;
    FinalView v = finalView(s.log);
    expectPoints(v, 5, 0.6, 0.05 + 36.0 / 120.0); // all eight: none was removed while held
    expectUnmoved(v);
}

} // namespace
