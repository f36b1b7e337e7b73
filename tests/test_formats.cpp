// Volume formats: every dataset in ../shared/data (when present) loads with the dimensions, spacing
// and value range its README gives; malformed files are input errors naming the file; one volume
// written in four formats by this test loads identically from each.
#include "core/error.hpp"
#include "io/image_io.hpp"
#include "mesh/mesh.hpp"
#include "stereo/rig.hpp"
#include "support.hpp"
#include "volume/formats.hpp"
#include "volume/load.hpp"
#include "volume/transfer_function.hpp"
#include <cmath>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <zlib.h>

namespace sc {
namespace {

namespace fs = std::filesystem;

fs::path tempDir() {
    return test::tempDir("formats");
}

void writeBytes(const fs::path& p, const std::string& header, const void* data, std::size_t n) {
    std::ofstream f(p, std::ios::binary);
    f << header;
    f.write(static_cast<const char*>(data), std::streamsize(n));
}

using test::expectInputError;

// Peak memory allowed for a job refused at loading: a whole 32x32 render costs about 100 MB.
constexpr long kSmallJobKiB = 256 * 1024;
// Under AddressSanitizer (scripts/sanitize.sh) the DICOM reader's child runs without its
// address-space cap, which ASan's reserved shadow memory rules out (volume/isolated.cpp): GDCM's
// declared allocations are bounded only in the product's build.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;
#else
constexpr bool kAsan = false;
#endif

struct Expect {
    const char* path;
    glm::uvec3 dims;
    glm::vec3 spacing;
    double lo, hi; // value range (NaN: not checked)
};

TEST(SharedData, EveryDatasetLoadsAsItsReadmeSays) {
    std::string root = test::sharedDataDir();
    if (root.empty()) GTEST_SKIP() << "../shared/data is not present";
    const double any = std::nan("");
    const Expect cases[] = {
        {"engine/engine_256x256x128_uint8.nhdr", {256, 256, 128}, {1, 1, 1}, any, any},
        {"engine/engine_256x256x128_uint8.raw.gz", {256, 256, 128}, {1, 1, 1}, any, any},
        {"ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr",
         {256, 256, 108},
         {0.9570312f, 0.9570312f, 1.5f},
         -1024,
         2986},
        {"ct_chest_pancreas_dicom/series", {512, 512, 134}, {1.07421875f, 1.07421875f, 3.0f}, any, any},
        {"mri_brain/ch2.nii.gz", {181, 217, 181}, {1, 1, 1}, any, any},
        {"mri_brain/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz", {197, 233, 189}, {1, 1, 1}, any, any},
        {"mri_brain/FLAIR.nrrd", {124, 160, 140}, {1, 1, 1}, any, any},
        {"dti_brain/FA.nii.gz", {84, 92, 56}, {2.2f, 2.2f, 2.2f}, any, any},
        {"dti_brain/V1.nii.gz", {84, 92, 56}, {2.2f, 2.2f, 2.2f}, any, any},
        {"microct_walnut/walnut.nhdr", {128, 96, 114}, {1, 1, 1}, 0, 22526},
        {"sim_classic/nucleon.nrrd", {41, 41, 41}, {1, 1, 1}, any, any},
        {"sim_classic/neghip.slc", {66, 66, 66}, {1, 1, 1}, any, any},
        {"sim_classic/ironProt.vtk", {68, 68, 68}, {1, 1, 1}, any, any},
        {"sim_classic/Bucky.nhdr", {32, 32, 32}, {1, 1, 1}, any, any},
        {"ct_head_vtk_headsq/quarter.nhdr", {64, 64, 93}, {3.2f, 3.2f, 1.5f}, 0, 3926},
        {"mri_head_vtk_small/HeadMRVolume.mhd", {48, 62, 42}, {4, 4, 4}, any, any},
        {"dicom_single/CT_small.dcm", {128, 128, 1}, {0.661468f, 0.661468f, 5.0f}, any, any},
        {"dicom_single/MR_small.dcm", {64, 64, 1}, {0.3125f, 0.3125f, 0.8f}, any, any}, // slice thickness 0.8
        {"dicom_single/emri_small.dcm", {64, 64, 10}, {1, 1, 1}, any, any},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.path);
        Volume v = loadVolume({.spec = root + "/" + c.path});
        EXPECT_EQ(v.dims, c.dims);
        for (int i = 0; i < 3; ++i)
            EXPECT_NEAR(v.spacing[i], c.spacing[i], 2e-3 * c.spacing[i]) << "axis " << i;
        if (!std::isnan(c.lo)) {
            EXPECT_DOUBLE_EQ(v.valueMin, c.lo);
            EXPECT_DOUBLE_EQ(v.valueMax, c.hi);
        }
        EXPECT_GT(v.valueMax, v.valueMin);
    }
    // The DICOM series in Hounsfield units: stored values with RescaleIntercept -1000.
    Volume ct = loadVolume({.spec = root + "/ct_chest_pancreas_dicom/series"});
    EXPECT_EQ(ct.valueMin, -1000.0);
}

TEST(SharedData, EveryDatasetRenders) {
    std::string root = test::sharedDataDir();
    if (root.empty()) GTEST_SKIP() << "../shared/data is not present";
    for (const char* p :
         {"engine/engine_256x256x128_uint8.nhdr", "engine/engine_256x256x128_uint8.raw.gz",
          "ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr", "ct_chest_pancreas_dicom/series",
          "mri_brain/ch2.nii.gz", "mri_brain/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz",
          "mri_brain/FLAIR.nrrd", "dti_brain/FA.nii.gz", "dti_brain/V1.nii.gz", "microct_walnut/walnut.nhdr",
          "sim_classic/nucleon.nrrd", "sim_classic/neghip.slc", "sim_classic/ironProt.vtk",
          "sim_classic/Bucky.nhdr", "ct_head_vtk_headsq/quarter.nhdr", "mri_head_vtk_small/HeadMRVolume.mhd",
          "dicom_single/CT_small.dcm", "dicom_single/MR_small.dcm", "dicom_single/emri_small.dcm"}) {
        auto r = test::runCommand(std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " + root + "/" + p +
                                  // The paper's geometry (h for 768^2 and 32 layers) at the test size.
                                  " --hmd paper --width 64 --height 64 --near 0.4586 --quiet --out " +
                                  (tempDir() / "render").string());
        EXPECT_EQ(r.code, 0) << p << "\n" << r.output;
        // Something of the volume is on screen in both eyes.
        for (const char* eye : {"left.png", "right.png"}) {
            ImageRGBA img = io::readPng(tempDir() / "render" / eye);
            double lit = 0;
            for (const auto& px : img.pixels)
                lit += (px.r + px.g + px.b) > 0.05f;
            EXPECT_GT(lit, 20.0) << p << " " << eye;
        }
    }
}

// One int16 volume, written as NRRD, NIfTI-1, MetaImage and VTK (big-endian), loads identically.
TEST(Formats, SameVolumeInFourFormats) {
    fs::path d = tempDir();
    const glm::uvec3 dims(5, 4, 3);
    std::vector<std::int16_t> values(5 * 4 * 3);
    for (std::size_t i = 0; i < values.size(); ++i)
        values[i] = std::int16_t(int(i * 37 % 200) - 60);
    std::size_t bytes = values.size() * 2;
    writeBytes(d / "v.nrrd",
               "NRRD0004\ntype: short\ndimension: 3\nsizes: 5 4 3\nspacings: 0.5 0.75 2\nendian: "
               "little\nencoding: raw\n\n",
               values.data(), bytes);
    char nifti[352] = {};
    auto put = [&](int offset, auto value) { std::memcpy(nifti + offset, &value, sizeof value); };
    put(0, std::int32_t(348));
    std::int16_t dim[8] = {3, 5, 4, 3, 1, 1, 1, 1};
    std::memcpy(nifti + 40, dim, sizeof dim);
    put(70, std::int16_t(4));  // DT_INT16
    put(72, std::int16_t(16)); // bitpix
    float pixdim[8] = {1, 0.5f, 0.75f, 2, 1, 1, 1, 1};
    std::memcpy(nifti + 76, pixdim, sizeof pixdim);
    put(108, 352.0f); // vox_offset
    std::memcpy(nifti + 344, "n+1", 4);
    writeBytes(d / "v.nii", std::string(nifti, 352), values.data(), bytes);
    writeBytes(d / "v.mhd",
               "ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementSpacing = 0.5 0.75 2\nElementType = "
               "MET_SHORT\nElementByteOrderMSB = False\nElementDataFile = v.raw\n",
               nullptr, 0);
    writeBytes(d / "v.raw", "", values.data(), bytes);
    std::vector<std::int16_t> big(values);
    for (auto& v : big)
        v = std::int16_t((std::uint16_t(v) >> 8) | (std::uint16_t(v) << 8));
    writeBytes(
        d / "v.vtk",
        "# vtk DataFile Version 3.0\ntest\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 5 4 3\nSPACING 0.5 "
        "0.75 2\nORIGIN 0 0 0\nPOINT_DATA 60\nSCALARS s short 1\nLOOKUP_TABLE default\n",
        big.data(), bytes);
    Volume reference = loadVolume({.spec = (d / "v.nrrd").string()});
    EXPECT_EQ(detectVolumeFormat(d / "v.nrrd"), VolumeFormat::Nrrd);
    EXPECT_EQ(reference.valueMin, -60);
    for (const char* f : {"v.nii", "v.mhd", "v.vtk"}) {
        SCOPED_TRACE(f);
        Volume v = loadVolume({.spec = (d / f).string()});
        EXPECT_EQ(v.dims, dims);
        EXPECT_EQ(v.spacing, glm::vec3(0.5f, 0.75f, 2.0f));
        EXPECT_EQ(v.valueMin, reference.valueMin);
        EXPECT_EQ(v.valueMax, reference.valueMax);
        EXPECT_EQ(v.texels16, reference.texels16);
    }
}

TEST(Formats, MalformedFilesAreClearErrors) {
    fs::path d = tempDir();
    std::vector<std::uint8_t> data(64, 7);
    auto load = [&](const char* name) { return [&, name] { loadVolume({.spec = (d / name).string()}); }; };
    writeBytes(d / "short.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n",
               data.data(), data.size());
    expectInputError(load("short.nrrd"), {"short.nrrd"});
    writeBytes(d / "huge.nrrd",
               "NRRD0004\ntype: float\ndimension: 3\nsizes: 1000000 1000000 1000000\nendian: "
               "little\nencoding: raw\n\n",
               data.data(), 8);
    expectInputError(load("huge.nrrd"), {"huge.nrrd", "1000000"});
    writeBytes(d / "nan.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nspacings: nan 1 1\nencoding: raw\n\n",
               data.data(), 64);
    expectInputError(load("nan.nrrd"), {"nan.nrrd"});
    writeBytes(d / "neg.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nspacings: -1 1 1\nencoding: raw\n\n",
               data.data(), 64);
    expectInputError(load("neg.nrrd"), {"neg.nrrd"});
    writeBytes(d / "2d.nrrd", "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 8 8\nencoding: raw\n\n",
               data.data(), 64);
    expectInputError(load("2d.nrrd"), {"2d.nrrd", "3-dimensional"});
    writeBytes(d / "gz.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n",
               "\x1f\x8b\x08\x00garbage-not-deflate", 24);
    expectInputError(load("gz.nrrd"), {"gz.nrrd"});
    writeBytes(d / "bad.mhd",
               "NDims = 3\nDimSize = 0 4 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", data.data(),
               64);
    expectInputError(load("bad.mhd"), {"bad.mhd", "DimSize"});
    writeBytes(d / "trunc.mhd",
               "NDims = 3\nDimSize = 8 8 8\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", data.data(),
               64);
    expectInputError(load("trunc.mhd"), {"trunc.mhd", "truncated"});
    writeBytes(d / "type.mhd",
               "NDims = 3\nDimSize = 4 4 4\nElementType = MET_COMPLEX\nElementDataFile = LOCAL\n",
               data.data(), 64);
    expectInputError(load("type.mhd"), {"type.mhd", "MET_COMPLEX"});
    writeBytes(d / "trunc.vtk",
               "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 8 8 "
               "8\nPOINT_DATA 512\nSCALARS s unsigned_char\nLOOKUP_TABLE default\n",
               data.data(), 64);
    expectInputError(load("trunc.vtk"), {"trunc.vtk", "truncated"});
    // Issue 15: a negative count was read as 18446744073709551615 and printed so.
    writeBytes(d / "negative.vtk",
               "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4 4 "
               "4\nPOINT_DATA -1\nSCALARS s unsigned_char\nLOOKUP_TABLE default\n",
               data.data(), 64);
    expectInputError(load("negative.vtk"), {"negative.vtk", "POINT_DATA '-1' is not a voxel count"});
    writeBytes(d / "grid.vtk", "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n", nullptr,
               0);
    expectInputError(load("grid.vtk"), {"grid.vtk", "STRUCTURED_POINTS"});
    writeBytes(d / "bad.slc", "22222 4 4 4 8\n", nullptr, 0);
    expectInputError(load("bad.slc"), {"bad.slc", "magic"});
    writeBytes(d / "trunc.slc", "11111 4 4 4 8\n1 1 1\n1 6 0 1\n0 0 X", nullptr, 0);
    expectInputError(load("trunc.slc"), {"trunc.slc", "slice"});
    std::string nifti(352, '\0');
    std::int32_t hdr = 348;
    std::memcpy(nifti.data(), &hdr, 4);
    std::memcpy(nifti.data() + 344, "n+1", 4);
    writeBytes(d / "zero.nii", nifti, nullptr, 0);
    expectInputError(load("zero.nii"), {"zero.nii"});
    fs::create_directories(d / "empty");
    expectInputError(load("empty"), {"empty", "empty folder"});
    fs::create_directories(d / "notdicom");
    writeBytes(d / "notdicom" / "a.txt", "hello", nullptr, 0);
    expectInputError(load("notdicom"), {"notdicom", "no DICOM"});
    std::string root = test::sharedDataDir();
    if (!root.empty()) { // two series in one folder
        fs::create_directories(d / "mixed");
        fs::copy_file(root + "/dicom_single/CT_small.dcm", d / "mixed" / "a.dcm",
                      fs::copy_options::overwrite_existing);
        fs::copy_file(root + "/dicom_single/MR_small.dcm", d / "mixed" / "b.dcm",
                      fs::copy_options::overwrite_existing);
        expectInputError(load("mixed"), {"mixed", "2 series"});
        // A truncated DICOM file.
        auto bytes = fs::file_size(root + "/dicom_single/CT_small.dcm");
        fs::copy_file(root + "/dicom_single/CT_small.dcm", d / "cut.dcm",
                      fs::copy_options::overwrite_existing);
        fs::resize_file(d / "cut.dcm", bytes / 2);
        expectInputError(load("cut.dcm"), {"cut.dcm"});
    }
}

// Issue 15: tiny gzip inputs declaring gigabytes are refused before anything is allocated (deflate
// expands at most 1032:1): a 24-byte .raw.gz of 16384x16384x16, an attached gzip NRRD and a
// detached one of 4 GiB, and a .nii.gz of 2048^3 (each reached about 4 GB before the refusal).
TEST(Formats, GzipDeclaringMoreThanItCanHoldIsRefused) {
    fs::path d = tempDir();
    auto gzipBytes = [](std::vector<std::uint8_t> zeros) {
        std::size_t n = zeros.size();
        uLongf size = compressBound(uLong(n)) + 32;
        std::vector<std::uint8_t> out(size);
        z_stream z{};
        deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY); // gzip wrapper
        z.next_in = zeros.data(), z.avail_in = uInt(n), z.next_out = out.data(), z.avail_out = uInt(size);
        deflate(&z, Z_FINISH);
        out.resize(z.total_out);
        deflateEnd(&z);
        return out;
    };
    auto gzipOf = [&](std::size_t n) { return gzipBytes(std::vector<std::uint8_t>(n, 0)); };
    auto small = gzipOf(64);
    auto load = [&](const char* name) { return [&, name] { loadVolume({.spec = (d / name).string()}); }; };
    writeBytes(d / "x_16384x16384x16_uint8.raw.gz", "", small.data(), small.size());
    expectInputError(load("x_16384x16384x16_uint8.raw.gz"), {"x_16384x16384x16_uint8.raw.gz", "1032:1"});
    writeBytes(d / "big.nrrd",
               "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2048 2048 1024\nencoding: gzip\n\n", small.data(),
               small.size());
    expectInputError(load("big.nrrd"), {"big.nrrd", "4294967296 bytes", "1032:1"});
    writeBytes(d / "big_data.raw.gz", "", small.data(), small.size());
    writeBytes(d / "detached.nhdr",
               "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2048 2048 1024\nencoding: gzip\ndata file: "
               "big_data.raw.gz\n",
               nullptr, 0);
    expectInputError(load("detached.nhdr"), {"detached.nhdr", "1032:1"});
    // NIfTI-1: 2048^3 uint8 behind a 352-byte header, gzip-compressed to a few hundred bytes.
    std::vector<std::uint8_t> nifti(352 + 64, 0);
    auto put = [&](std::size_t at, auto value) { std::memcpy(nifti.data() + at, &value, sizeof value); };
    put(0, std::int32_t(348));
    const std::int16_t dim[8] = {3, 2048, 2048, 2048, 1, 1, 1, 1};
    std::memcpy(nifti.data() + 40, dim, sizeof dim);
    put(70, std::int16_t(2)), put(72, std::int16_t(8)); // DT_UINT8, 8 bits
    const float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    std::memcpy(nifti.data() + 76, pixdim, sizeof pixdim);
    put(108, 352.0f);
    std::memcpy(nifti.data() + 344, "n+1", 4);
    auto packed = gzipBytes(nifti);
    writeBytes(d / "big.nii.gz", "", packed.data(), packed.size());
    expectInputError(load("big.nii.gz"), {"big.nii.gz", "1032:1"});
    // A well-formed one still loads: 64^3 zeros compress to a few hundred bytes.
    auto zeros = gzipOf(64 * 64 * 64);
    writeBytes(d / "fine.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 64 64 64\nencoding: gzip\n\n",
               zeros.data(), zeros.size());
    EXPECT_EQ(loadVolume({.spec = (d / "fine.nrrd").string()}).dims, glm::uvec3(64));
    // And through the product, none costs more memory than a small job.
    for (const char* name : {"x_16384x16384x16_uint8.raw.gz", "big.nrrd", "detached.nhdr", "big.nii.gz"}) {
        auto r = test::runCommandMeasured(std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " +
                                          (d / name).string() + " --width 32 --height 32 --quiet --out " +
                                          (d / "out").string());
        EXPECT_EQ(r.code, 2) << name << "\n" << r.output;
        EXPECT_LT(r.peakKiB, kSmallJobKiB) << name;
    }
}

TEST(Formats, DeviceLimitOrDownsample) {
    fs::path d = tempDir();
    // One voxel longer than the device allows (4096 on lavapipe).
    std::uint32_t n = test::context().limits().maxImageDimension3D + 1;
    std::vector<std::uint8_t> line(std::size_t(n) * 2, 100);
    std::string name = "long_" + std::to_string(n) + "x2x1_uint8.raw";
    writeBytes(d / name, "", line.data(), line.size());
    std::string exe = std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " + (d / name).string() +
                      " --width 32 --height 32 --quiet --out " + (d / "out").string();
    auto r = test::runCommand(exe);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("maxImageDimension3D"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("--max-dim"), std::string::npos) << r.output;
    auto ok = test::runCommand(exe + " --max-dim " + std::to_string(n / 2));
    EXPECT_EQ(ok.code, 0) << ok.output;
}

TEST(Formats, BadFileViaTheCliExitsWithTwo) {
    fs::path d = tempDir();
    writeBytes(d / "cli.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n", "abc",
               3);
    auto r =
        test::runCommand(std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " + (d / "cli.nrrd").string() +
                         " --width 32 --height 32 --out " + (d / "out").string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("cli.nrrd"), std::string::npos) << r.output;
}

// Inputs that are not files (issue 15): a FIFO blocked forever in open, /dev/zero and a symlink
// loop were reported as "no such file". Each is refused by type, at once.
TEST(Formats, FifosDevicesAndLinkLoopsAreRefusedByType) {
    fs::path d = tempDir();
    fs::path fifo = d / "volume.fifo";
    fs::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    fs::path loop = d / "loop.nrrd";
    fs::remove(loop);
    fs::create_symlink(loop, loop);
    struct Case {
        std::string input, needle;
    };
    for (const Case& c : {Case{fifo.string(), "a FIFO"}, Case{"/dev/zero --dims 8x8x8 --type u8", "a device"},
                          Case{loop.string(), "cannot be opened"}}) {
        auto r = test::runCommand("timeout 20 " + std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " +
                                  c.input + " --width 32 --height 32 --quiet --out " + (d / "out").string());
        EXPECT_EQ(r.code, 2) << c.input << "\n" << r.output;
        EXPECT_NE(r.output.find(c.needle), std::string::npos) << r.output;
    }
}

// The reproducers of ../shared/repro (issue 15): each is an input error naming the file, exit 2 —
// the GDCM assertions too, which now abort only the DICOM reader's child process — and none costs
// more memory than a small job (gdcm_huge_allocation.dcm, 129 KiB, reached 3.9 GB in GDCM).
TEST(Formats, ReproducersAreInputErrors) {
    fs::path repro = fs::path(STEREOCAST_SOURCE_DIR) / "../shared/repro";
    if (!fs::is_directory(repro)) GTEST_SKIP() << "no ../shared/repro";
    int checked = 0;
    for (const char* sub : {"nifti", "metaimage", "dicom"})
        for (const auto& e : fs::directory_iterator(repro / sub)) {
            auto r = test::runCommandMeasured(std::string(STEREOCAST_BIN_DIR) + "/stereocast-render " +
                                              e.path().string() + " --width 32 --height 32 --quiet --out " +
                                              (tempDir() / "repro").string());
            EXPECT_EQ(r.code, 2) << e.path() << "\n" << r.output;
            if (!(kAsan && std::string(sub) == "dicom")) {
                EXPECT_LT(r.peakKiB, kSmallJobKiB) << e.path();
            }
            EXPECT_NE(r.output.find(e.path().filename().string()), std::string::npos) << r.output;
            EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
            EXPECT_LT(r.output.size(), 600u) << "a message, not a dump: " << r.output;
            ++checked;
        }
    EXPECT_GE(checked, 10);
}

} // namespace
} // namespace sc

namespace sc {
namespace {

// A short replay of the fuzz campaign's corpora (issue 15): tests/data/fuzz/<target> holds a spread
// of each corpus by size (docs/fuzzing.md). Every input ends in a result or an sc::Error (input or
// device limit), in process: a crash, a sanitizer report or another exception fails the suite.
TEST(Formats, FuzzCorporaReplay) {
    fs::path root = fs::path(STEREOCAST_SOURCE_DIR) / "tests/data/fuzz";
    std::size_t replayed = 0;
    for (const auto& dir : fs::directory_iterator(root)) {
        std::string target = dir.path().filename().string();
        for (const auto& e : fs::directory_iterator(dir.path())) {
            const fs::path& p = e.path();
            auto text = [&] {
                std::ifstream in(p, std::ios::binary);
                return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            };
            try {
                if (target == "nrrd")
                    loadNrrd(p);
                else if (target == "nifti")
                    loadNifti(p);
                else if (target == "metaimage")
                    loadMetaImage(p);
                else if (target == "vtk")
                    loadVtk(p);
                else if (target == "slc")
                    loadSlc(p);
                else if (target == "raw")
                    loadRaw(p, {.dims = {16, 16, 8}, .type = ScalarType::U8});
                else if (target == "tf")
                    TransferFunction::fromJson(text(), p.string());
                else if (target == "hmd")
                    stereo::StereoRig(stereo::hmdProfileFromJson(text(), p.string()), {});
                else if (target == "gltf")
                    mesh::loadGltf(p);
                else
                    ADD_FAILURE() << "no loader for " << target;
            } catch (const Error&) {
            } catch (const std::exception& x) {
                ADD_FAILURE() << p << ": " << x.what();
            }
            ++replayed;
        }
    }
    EXPECT_GE(replayed, 150u);
}

} // namespace
} // namespace sc
