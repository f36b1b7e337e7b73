// Stereo rig and layer estimation (paper eq. 4-9, Table 2), checked against the paper's numbers and
// against brute-force sampling of the re-projection.
#include "core/error.hpp"
#include "stereo/rig.hpp"
#include <cmath>
#include <gtest/gtest.h>

namespace sc::stereo {
namespace {

const double kTan55 = std::tan(55.0 * M_PI / 180.0);

TEST(Equations, PaperNearPlaneFor768And32Layers) {
    // Paper §4 / Fig. 8: 768^2, 32 layers, e = 0.065 m, 2a = 110 deg, r = 1 m, h = 0.435 m. Eq. 9
    // gives that h for d^p = 33 = L + 1 (for d^p = L = 32 it would give 0.4465 m).
    EXPECT_NEAR(eq::nearPlane(0.065, 768, kTan55, 1.0, 33.0), 0.435, 5e-4);
    EXPECT_NEAR(eq::nearPlane(0.065, 768, kTan55, 1.0, 32.0), 0.4465, 5e-4);
    EXPECT_NEAR(StereoRig::paperNearPlane(loadHmdProfile("paper"), 1.0, 32), 0.435, 5e-4);
}

TEST(Equations, NearPlaneInvertsPixelRange) {
    // Eq. 9 solves eq. 4, 5 and 8 for h: plugging h back must return d^p.
    for (double dp : {8.0, 16.0, 31.0, 64.0}) {
        double h = eq::nearPlane(0.065, 1080, kTan55, 1.0, dp);
        double s = eq::pixelScale(1080, h, kTan55);
        EXPECT_NEAR(eq::pixelRange(eq::dRadius(0.065, h, 1.0), s), dp, 1e-9);
    }
    EXPECT_EQ(eq::dInfinity(0.065), 0.065);
    EXPECT_NEAR(eq::dDepth(0.065, 0.4, 1e12), 0.065, 1e-12);
    EXPECT_NEAR(eq::dDepth(0.065, 0.4, 0.4 + 2.0), eq::dRadius(0.065, 0.4, 1.0), 1e-15);
}

TEST(Equations, Table2Memory) {
    // Table 2 (MiB, truncated to two decimals as printed).
    struct Row {
        std::uint32_t w;
        double mib[3];
    } rows[] = {{512, {64, 128, 192}},
                {768, {144, 288, 432}},
                {1080, {284.76, 569.53, 854.29}},
                {1512, {558.14, 1116.28, 1674.42}}};
    for (const auto& r : rows)
        for (int k = 0; k < 3; ++k) {
            double mib = double(eq::layerBytes(r.w, r.w, 32u * (k + 1))) / (1024.0 * 1024.0);
            EXPECT_DOUBLE_EQ(std::floor(mib * 100.0 + 1e-9) / 100.0, r.mib[k])
                << r.w << "^2, " << 32 * (k + 1);
        }
}

TEST(Rig, DefaultNearPlaneMakesTheEstimateFitTheLayers) {
    HmdProfile paper = loadHmdProfile("paper");
    for (std::uint32_t L : {8u, 16u, 32u, 64u}) {
        RigOptions o;
        o.layers = L;
        StereoRig rig(paper, o);
        EXPECT_LE(rig.estimatedLayers(), L);
        EXPECT_GE(rig.estimatedLayers(), L - 1);
        EXPECT_NEAR(rig.pixelRange(), double(L) - 1.0, 1e-9) << "h is eq. 9 with d^p = L - 1";
        EXPECT_NEAR(rig.distance(), rig.nearPlane() + 1.0, 1e-12) << "sphere touches the near plane";
    }
    RigOptions o;
    StereoRig rig(paper, o);
    EXPECT_EQ(rig.layers(), rig.estimatedLayers());
    EXPECT_NEAR(rig.nearPlane(), 0.4586, 5e-4);
}

// Brute force: sample depths densely and check that every re-projected column stays in the window
// and that the window is tight; that rays L apart never share a column when L >= count().
void checkWindow(const StereoRig& rig, double zNear, double zFar) {
    ReprojectionWindow w = rig.window(zNear, zFar);
    int seenLo = 1 << 30, seenHi = -(1 << 30);
    for (int i : {0, 1, 7, 100, int(rig.width()) - 1}) {
        for (int s = 0; s <= 20000; ++s) {
            double z = w.zNear + (w.zFar - w.zNear) * s / 20000.0;
            int column = int(std::floor(i + 0.5 - rig.shiftPixels(z)));
            ASSERT_GE(column, i + w.lo);
            ASSERT_LE(column, i + w.hi);
            seenLo = std::min(seenLo, column - i);
            seenHi = std::max(seenHi, column - i);
        }
    }
    EXPECT_EQ(seenLo, w.lo);
    EXPECT_EQ(seenHi, w.hi);
    // Right column c is reached by rays [c - hi, c - lo]; all of them must be cast.
    EXPECT_LE(w.castBegin, 0 - w.hi);
    EXPECT_GE(w.castEnd, int(rig.width()) - 1 - w.lo + 1);
}

TEST(Rig, WindowMatchesBruteForce) {
    for (const char* hmd : {"paper", "vive"}) {
        RigOptions o;
        o.width = 256;
        o.height = 256;
        StereoRig rig(loadHmdProfile(hmd), o);
        checkWindow(rig, rig.distance() - 1.0, rig.distance() + 1.0);
        checkWindow(rig, 1.3, 1.9);
        EXPECT_EQ(rig.boundingWindow().count(), int(rig.estimatedLayers()));
    }
}

TEST(Rig, OffAxisViveShift) {
    HmdProfile vive = loadHmdProfile("vive");
    EXPECT_EQ(vive.width, 1080u);
    EXPECT_EQ(vive.height, 1200u);
    EXPECT_DOUBLE_EQ(vive.eyes[0].left, -1.3973);
    EXPECT_DOUBLE_EQ(vive.eyes[0].right, 1.2505);
    EXPECT_DOUBLE_EQ(vive.eyes[0].top, -1.4642); // y down in eye space
    EXPECT_DOUBLE_EQ(vive.eyes[0].bottom, 1.4775);
    EXPECT_DOUBLE_EQ(vive.eyes[1].left, -1.2505); // mirror image
    EXPECT_DOUBLE_EQ(vive.eyes[1].right, 1.3973);
    StereoRig rig(vive, {});
    double k = 1080.0 / (1.2505 + 1.3973);
    EXPECT_NEAR(rig.pixelsPerTangent(), k, 1e-9);
    EXPECT_NEAR(rig.principalShift(), 0.1468, 1e-12);
    EXPECT_NEAR(rig.shiftPixels(1e15), k * 0.1468, 1e-6)
        << "points at infinity shift by the principal-point offset";
    EXPECT_NEAR(rig.shiftPixels(2.0), k * (0.065 / 2.0 + 0.1468), 1e-9);
    // The guard band covers the larger shift on the right.
    auto w = rig.boundingWindow();
    EXPECT_EQ(w.castBegin, 0);
    EXPECT_GE(w.castEnd - 1080, int(std::floor(rig.shiftPixels(w.zNear))));
}

TEST(Rig, LayerMemoryAt1080x1200) {
    RigOptions o;
    o.layers = 32;
    StereoRig rig(loadHmdProfile("vive"), o);
    EXPECT_EQ(rig.layerMemoryBytes(), 1080ull * 1200 * 32 * 8);
}

TEST(Profiles, OpenXrAnglesEqualOpenVrTangents) {
    // The Vive's tangents given as OpenXR XrFovf angles (radians, left and down negative).
    std::string text =
        R"({"width": 1080, "height": 1200, "eye_distance_m": 0.065, "left_eye_angles_rad": {"left": )" +
        std::to_string(std::atan(-1.3973)) + R"(, "right": )" + std::to_string(std::atan(1.2505)) +
        R"(, "up": )" + std::to_string(std::atan(1.4642)) + R"(, "down": )" +
        std::to_string(std::atan(-1.4775)) + "}}";
    HmdProfile xr = hmdProfileFromJson(text, "xr.json"), vr = loadHmdProfile("vive");
    for (int eye = 0; eye < 2; ++eye) {
        EXPECT_NEAR(xr.eyes[eye].left, vr.eyes[eye].left, 1e-5);
        EXPECT_NEAR(xr.eyes[eye].right, vr.eyes[eye].right, 1e-5);
        EXPECT_NEAR(xr.eyes[eye].top, vr.eyes[eye].top, 1e-5);
        EXPECT_NEAR(xr.eyes[eye].bottom, vr.eyes[eye].bottom, 1e-5);
    }
}

TEST(Profiles, BadProfilesAreInputErrors) {
    auto expectInput = [](const std::string& text, const std::string& needle) {
        try {
            hmdProfileFromJson(text, "bad.json");
            ADD_FAILURE() << "accepted: " << text;
        } catch (const Error& e) {
            EXPECT_EQ(e.kind(), ErrorKind::Input);
            EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    expectInput("{", "not valid JSON");
    expectInput(R"({"width": 666e666666665})", "not valid JSON"); // found by fuzz_hmd: number overflow
    expectInput(R"({"name": 5, "width": 10, "height": 10, "eye_distance_m": 0.06, "fov_deg": 90})",
                "bad.json");
    expectInput(R"({"height": 10, "eye_distance_m": 0.06, "fov_deg": 90})", "width");
    expectInput(R"({"width": 0, "height": 10, "eye_distance_m": 0.06, "fov_deg": 90})", "width");
    expectInput(R"({"width": 10, "height": 10, "eye_distance_m": 0.06})", "fov_deg");
    expectInput(R"({"width": 10, "height": 10, "eye_distance_m": 0.06, "fov_deg": 200})", "fov_deg");
    expectInput(R"({"width": 10, "height": 10, "eye_distance_m": 0.06,
                   "left_eye": {"left": -1, "right": 1, "up": 1, "down": -1},
                   "right_eye": {"left": -1, "right": 1, "up": 1.2, "down": -1}})",
                "same vertical");
    EXPECT_THROW(loadHmdProfile("no-such-profile"), Error);
}

TEST(Rig, BadOptionsAreInputErrors) {
    HmdProfile p = loadHmdProfile("paper");
    RigOptions o;
    o.nearPlane = -1.0;
    EXPECT_THROW(StereoRig(p, o), Error);
    o = {};
    o.radius = 0.0;
    EXPECT_THROW(StereoRig(p, o), Error);
    o = {};
    o.layers = 1;
    EXPECT_THROW(StereoRig(p, o), Error);
    o = {};
    o.width = 100000;
    EXPECT_THROW(StereoRig(p, o), Error);
}

} // namespace
} // namespace sc::stereo
