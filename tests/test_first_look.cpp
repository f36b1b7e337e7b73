// The first look (issue 16): the modality read from the shared CT, MRI and DICOM files and from
// synthetic volumes, the preset, window and shading it opens with, explicit options winning, and
// framing by the transfer function's visible content.
#include "io/image_io.hpp"
#include "render/framing.hpp"
#include "render/scene_source.hpp"
#include "support.hpp"
#include "volume/formats.hpp"
#include "volume/modality.hpp"
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace sc::test {
namespace {

namespace fs = std::filesystem;

Volume int16Volume(const std::string& name, std::int16_t lo, std::int16_t hi) {
    std::vector<std::int16_t> values(16 * 16 * 16, lo);
    values[100] = hi;
    std::vector<std::uint8_t> bytes(values.size() * 2);
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return volumeFromScalars(name, glm::uvec3(16), glm::vec3(1.0f), ScalarType::I16, false, bytes.data(),
                             bytes.size());
}

Volume bytesVolume(const std::string& name) {
    std::vector<std::uint8_t> bytes(16 * 16 * 16, 0);
    bytes[7] = 200;
    return volumeFromScalars(name, glm::uvec3(16), glm::vec3(1.0f), ScalarType::U8, false, bytes.data(),
                             bytes.size());
}

TEST(FirstLook, ModalityFromTagsValuesAndNames) {
    Volume ct = int16Volume("scan.raw", -1024, 2000);
    EXPECT_EQ(detectModality(ct).modality, Modality::CT);
    EXPECT_NE(detectModality(ct).reason.find("Hounsfield"), std::string::npos);
    // Unsigned CT exports (no air at -1000) say nothing about themselves.
    EXPECT_EQ(detectModality(int16Volume("scan.raw", 0, 3000)).modality, Modality::Unknown);
    Volume nifti = bytesVolume("brain.nii.gz");
    nifti.modalityHint = "nifti";
    EXPECT_EQ(detectModality(nifti).modality, Modality::MR);
    Volume niftiCt = int16Volume("head.nii.gz", -1024, 1500);
    niftiCt.modalityHint = "nifti";
    EXPECT_EQ(detectModality(niftiCt).modality, Modality::CT) << "CT values beat the NIfTI format";
    Volume tagged = bytesVolume("x");
    tagged.modalityHint = "dicom-tag:MR";
    EXPECT_EQ(detectModality(tagged).modality, Modality::MR);
    tagged.modalityHint = "dicom-tag:PT";
    EXPECT_EQ(detectModality(tagged).modality, Modality::Unknown);
    // Another modality's tag (a secondary capture of a CT, say) leaves the decision to the values.
    Volume capture = int16Volume("capture.dcm", -1024, 1800);
    capture.modalityHint = "dicom-tag:OT";
    EXPECT_EQ(detectModality(capture).modality, Modality::CT);
    EXPECT_EQ(detectModality(bytesVolume("sub-01_T1w.raw")).modality, Modality::MR);
    EXPECT_EQ(detectModality(bytesVolume("HeadMRVolume.mhd")).modality, Modality::MR);
    EXPECT_EQ(detectModality(bytesVolume("engine_256x256x128_uint8.raw")).modality, Modality::Unknown);
    EXPECT_EQ(detectModality(bytesVolume("smriti.raw")).modality, Modality::Unknown) << "whole words only";
}

TEST(FirstLook, SharedFilesOpenAsTheirModality) {
    std::string root = sharedDataDir();
    if (root.empty()) GTEST_SKIP() << "../shared/data is not present";
    const std::pair<const char*, Modality> files[] = {
        {"ct_chest_pancreas_dicom/series", Modality::CT},
        {"ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr", Modality::CT},
        {"dicom_single/CT_small.dcm", Modality::CT},
        {"dicom_single/MR_small.dcm", Modality::MR},
        {"dicom_single/emri_small.dcm", Modality::MR},
        {"mri_brain/ch2.nii.gz", Modality::MR},
        {"mri_brain/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz", Modality::MR},
        {"mri_brain/FLAIR.nrrd", Modality::MR},
        {"mri_head_vtk_small/HeadMRVolume.mhd", Modality::MR},
        {"engine/engine_256x256x128_uint8.nhdr", Modality::Unknown},
    };
    for (const auto& [file, modality] : files) {
        render::LoadedScene s = render::loadScene({.volume = {.spec = root + "/" + file}, .quiet = true});
        EXPECT_EQ(s.look.modality.modality, modality) << file << ": " << s.look.modality.reason;
        EXPECT_EQ(s.look.shade, modality != Modality::Unknown) << file;
        EXPECT_TRUE(s.look.tfChosen);
        if (modality == Modality::CT) {
            EXPECT_EQ(s.tf.name(), "ct-bone-hu") << file;
            ASSERT_TRUE(s.window) << file;
            EXPECT_EQ((*s.window)[0], 500.0) << file << ": the preset's window in HU";
        }
        if (modality == Modality::MR) {
            EXPECT_EQ(s.tf.name(), "mri") << file;
            ASSERT_TRUE(s.window) << file << ": the tissue's range or the file's window";
            EXPECT_GT((*s.window)[1], 0.0);
        }
    }
}

// The MR window spans the tissue: built from a histogram, checked here against a sort.
TEST(FirstLook, MrWindowSpansTheTissue) {
    std::vector<std::uint8_t> bytes(32 * 32 * 32, 0);
    for (std::size_t i = 0; i < bytes.size() / 2; ++i)
        bytes[i] = std::uint8_t(50 + i % 101); // tissue 50..150, the rest background 0
    bytes[5] = 255;                            // one bright voxel must not stretch the window
    Volume v = volumeFromScalars("t1.raw", glm::uvec3(32), glm::vec3(1.0f), ScalarType::U8, false,
                                 bytes.data(), bytes.size());
    auto w = quantileWindow(v, 0.01, 0.995);
    ASSERT_TRUE(w);
    double lo = (*w)[0] - 0.5 * (*w)[1], hi = (*w)[0] + 0.5 * (*w)[1];
    EXPECT_NEAR(lo, 51.0, 1.5);
    EXPECT_NEAR(hi, 150.0, 1.5);
}

TEST(FirstLook, ExplicitOptionsWin) {
    fs::path file = tempDir("first-look") / "ct_16x16x16_int16.raw";
    {
        std::vector<std::int16_t> values(16 * 16 * 16, -1024);
        values[100] = 2000;
        std::ofstream(file, std::ios::binary)
            .write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * 2));
    }
    render::LoadedScene chosen = render::loadScene({.volume = {.spec = file.string()}, .quiet = true});
    EXPECT_EQ(chosen.look.modality.modality, Modality::CT);
    EXPECT_EQ(chosen.tf.name(), "ct-bone-hu");
    render::LoadedScene given = render::loadScene(
        {.volume = {.spec = file.string()}, .tf = "grayscale", .window = glm::dvec2(40, 400), .quiet = true});
    EXPECT_EQ(given.tf.name(), "grayscale");
    EXPECT_FALSE(given.look.tfChosen);
    ASSERT_TRUE(given.window);
    EXPECT_EQ(*given.window, glm::dvec2(40, 400));
    EXPECT_EQ(given.look.windowSource, "--window");
}

// The render tool: a CT opens lit with its preset, framed by content; --tf, --shading and
// --framing box win.
TEST(FirstLook, RenderToolOpensCtLitAndFramed) {
    fs::path dir = tempDir("first-look-cli");
    fs::path file = dir / "head_64x64x64_int16.raw";
    {
        // Air with a bone ball of radius 10 voxels off centre: the box framing shows it small.
        std::vector<std::int16_t> values(64 * 64 * 64, -1000);
        for (int z = 0; z < 64; ++z)
            for (int y = 0; y < 64; ++y)
                for (int x = 0; x < 64; ++x)
                    if ((x - 40) * (x - 40) + (y - 28) * (y - 28) + (z - 30) * (z - 30) < 100)
                        values[std::size_t((z * 64 + y) * 64 + x)] = 1200;
        std::ofstream(file, std::ios::binary)
            .write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * 2));
    }
    std::string bin = std::string(STEREOCAST_BIN_DIR) + "/stereocast-render ";
    auto render = [&](const std::string& args, const std::string& out) {
        CommandResult r =
            runCommand(bin + file.string() + " --width 64 --height 64 --quiet --validation --out " +
                       (dir / out).string() + " " + args);
        EXPECT_EQ(r.code, 0) << r.output;
        return nlohmann::json::parse(std::ifstream(dir / out / "summary.json"));
    };
    auto first = render("", "first");
    // The ball spans voxels 31..49 in x, 19..37 in y, 21..39 in z; the box keeps two more.
    auto lo = first["framing"]["content_box_lo"], hi = first["framing"]["content_box_hi"];
    const double ballLo[3] = {31, 19, 21}, ballHi[3] = {50, 38, 40};
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(lo[a].get<double>() * 64.0, ballLo[a] - 2.0, 1.01) << "axis " << a;
        EXPECT_NEAR(hi[a].get<double>() * 64.0, ballHi[a] + 2.0, 1.01) << "axis " << a;
    }
    EXPECT_EQ(first["transfer_function"], "ct-bone-hu");
    EXPECT_EQ(first["shading"], "phong");
    EXPECT_EQ(first["first_look"]["modality"], "CT");
    EXPECT_EQ(first["framing"]["mode"], "content");
    // Framed by content the ball fills more of the view than framed by the box.
    auto litPixels = [&](const std::string& out) {
        ImageRGBA left = io::readPng(dir / out / "left.png");
        std::size_t n = 0;
        for (const auto& p : left.pixels)
            n += p.r + p.g + p.b > 0.05f;
        return n;
    };
    render("--framing box", "box");
    EXPECT_GT(litPixels("first"), 2 * litPixels("box"));
    auto explicitOptions = render("--tf grayscale --shading none --framing box", "explicit");
    EXPECT_EQ(explicitOptions["transfer_function"], "grayscale");
    EXPECT_EQ(explicitOptions["shading"], "none");
    EXPECT_EQ(explicitOptions["framing"]["mode"], "box");
    EXPECT_EQ(render("--radius 1", "placed")["framing"]["mode"], "box") << "--radius places it exactly";
}

// Issue 16's "done when": the shared chest CT and MRI open lit, with their preset, filling the view
// in the render tool (the preview's counterpart is in test_preview).
TEST(FirstLook, RenderToolOpensTheSharedCtAndMri) {
    std::string root = sharedDataDir();
    if (root.empty()) GTEST_SKIP() << "../shared/data is not present";
    fs::path dir = tempDir("first-look-shared");
    const std::pair<const char*, const char*> cases[] = {{"ct_chest_pancreas_dicom/series", "ct-bone-hu"},
                                                         {"mri_brain/ch2.nii.gz", "mri"}};
    for (const auto& [file, preset] : cases) {
        fs::path out = dir / fs::path(file).filename();
        CommandResult r = runCommand(std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " + root + "/" +
                                     file + " --width 90 --height 100 --quiet --out " + out.string());
        ASSERT_EQ(r.code, 0) << r.output;
        auto s = nlohmann::json::parse(std::ifstream(out / "summary.json"));
        EXPECT_EQ(s["transfer_function"], preset) << file;
        EXPECT_EQ(s["shading"], "phong") << file;
        EXPECT_GT(litRowShare(io::readPng(out / "left.png")), 0.4) << file << ": the content fills the view";
    }
}

// The box of the visible voxels: a cube in an empty volume, and stray voxels left out.
TEST(FirstLook, VisibleBoundsFindTheContent) {
    std::vector<std::uint8_t> bytes(64 * 64 * 64, 0);
    auto at = [](int x, int y, int z) { return std::size_t((z * 64 + y) * 64 + x); };
    for (int z = 30; z < 50; ++z)
        for (int y = 10; y < 20; ++y)
            for (int x = 5; x < 45; ++x)
                bytes[at(x, y, z)] = 255;
    bytes[at(63, 63, 63)] = 255; // one stray voxel: under 0.1% of the visible ones
    Volume v = volumeFromScalars("cube", glm::uvec3(64), glm::vec3(1.0f), ScalarType::U8, false, bytes.data(),
                                 bytes.size());
    auto box = render::visibleBounds(v, TransferFunction::load("grayscale"), std::nullopt);
    ASSERT_TRUE(box);
    // Trimmed to the cube, with the two-voxel margin.
    EXPECT_FLOAT_EQ(box->lo.x, 3.0f / 64.0f);
    EXPECT_FLOAT_EQ(box->hi.x, 47.0f / 64.0f);
    EXPECT_FLOAT_EQ(box->lo.y, 8.0f / 64.0f);
    EXPECT_FLOAT_EQ(box->hi.y, 22.0f / 64.0f);
    EXPECT_FLOAT_EQ(box->lo.z, 28.0f / 64.0f);
    EXPECT_FLOAT_EQ(box->hi.z, 52.0f / 64.0f);
    // A window that makes nothing visible: no box.
    EXPECT_FALSE(render::visibleBounds(v, TransferFunction::load("grayscale"), glm::dvec2(1000, 10)));
}

} // namespace
} // namespace sc::test
