// Volume sources and transfer functions: built-ins, raw files (plain and gzip), bad input.
#include "core/error.hpp"
#include "support.hpp"
#include "volume/load.hpp"
#include "volume/transfer_function.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <zlib.h>

namespace sc {
namespace {

namespace fs = std::filesystem;

fs::path tempDir() {
    return test::tempDir("volume");
}

void writeFile(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

void writeGzip(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
    gzFile f = gzopen(p.c_str(), "wb");
    gzwrite(f, bytes.data(), unsigned(bytes.size()));
    gzclose(f);
}

using test::expectInputError;

TEST(Builtins, AllGenerate) {
    for (const auto& name : builtinVolumeNames()) {
        Volume v = makeBuiltinVolume(name, 16);
        EXPECT_EQ(v.dims, glm::uvec3(16));
        EXPECT_EQ(v.textureBytes(), v.voxelCount() * (v.format == TexelFormat::R8 ? 1 : 2));
    }
    Volume box = makeBuiltinVolume("box");
    EXPECT_EQ(box.dims, glm::uvec3(64)) << "the paper's solid box is 64^3";
    expectInputError([] { makeBuiltinVolume("teapot"); }, {"teapot", "phantom"});
    expectInputError([] { makeBuiltinVolume("box", 100000); }, {"100000"});
}

TEST(Raw, LoadsPlainAndGzip) {
    fs::path d = tempDir();
    std::vector<std::uint8_t> bytes(4 * 3 * 2);
    for (std::size_t i = 0; i < bytes.size(); ++i)
        bytes[i] = std::uint8_t(i * 10);
    writeFile(d / "a.raw", bytes);
    writeGzip(d / "a.raw.gz", bytes);
    for (const char* name : {"a.raw", "a.raw.gz"}) {
        Volume v = loadRaw(d / name, {.dims = {4, 3, 2}, .type = ScalarType::U8});
        EXPECT_EQ(v.dims, glm::uvec3(4, 3, 2));
        EXPECT_EQ(v.texels8, bytes);
        EXPECT_FLOAT_EQ(v.texel(1, 0, 0), 10.0f / 255.0f);
        EXPECT_FLOAT_EQ(v.texel(0, 1, 0), 40.0f / 255.0f) << "x fastest, then y";
        EXPECT_FLOAT_EQ(v.texel(0, 0, 1), 120.0f / 255.0f);
    }
}

TEST(Raw, SixteenBitIsNormalisedOverItsRange) {
    fs::path d = tempDir();
    std::vector<std::int16_t> values = {-1000, 0, 1000, 3000};
    std::vector<std::uint8_t> bytes(values.size() * 2);
    std::memcpy(bytes.data(), values.data(), bytes.size());
    writeFile(d / "ct.raw", bytes);
    Volume v = loadRaw(d / "ct.raw", {.dims = {4, 1, 1}, .type = ScalarType::I16});
    EXPECT_EQ(v.format, TexelFormat::R16);
    EXPECT_EQ(v.valueMin, -1000.0);
    EXPECT_EQ(v.valueMax, 3000.0);
    EXPECT_EQ(v.texels16[0], 0);
    EXPECT_EQ(v.texels16[3], 65535);
    EXPECT_EQ(v.texels16[1], std::uint16_t(std::lround(1000.0 / 4000.0 * 65535.0)));
}

TEST(Raw, DimsFromFileName) {
    RawDesc d;
    ASSERT_TRUE(rawDescFromName("engine_256x256x128_uint8.raw.gz", d));
    EXPECT_EQ(d.dims, glm::uvec3(256, 256, 128));
    EXPECT_EQ(d.type, ScalarType::U8);
    EXPECT_FALSE(rawDescFromName("volume.raw", d));
}

TEST(Raw, BadInputIsAClearError) {
    fs::path d = tempDir();
    writeFile(d / "small.raw", std::vector<std::uint8_t>(10));
    expectInputError(
        [&] {
            loadRaw(d / "small.raw", {.dims = {4, 4, 4}, .type = ScalarType::U8});
        },
        {"small.raw", "10 bytes", "64"});
    expectInputError(
        [&] {
            loadRaw(d / "small.raw", {.dims = {2, 2, 2}, .type = ScalarType::U8});
        },
        {"small.raw", "10 bytes"});
    // Truncated gzip stream: the first half of a compressed file.
    std::vector<std::uint8_t> big(4096);
    for (std::size_t i = 0; i < big.size(); ++i)
        big[i] = std::uint8_t((i * 7919) >> 3);
    writeGzip(d / "t.raw.gz", big);
    auto size = fs::file_size(d / "t.raw.gz");
    fs::resize_file(d / "t.raw.gz", size / 2);
    expectInputError(
        [&] {
            loadRaw(d / "t.raw.gz", {.dims = {16, 16, 16}, .type = ScalarType::U8});
        },
        {"t.raw.gz"});
    // Corrupt gzip: valid header, garbage body.
    writeGzip(d / "c.raw.gz", big);
    {
        std::fstream f(d / "c.raw.gz", std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(20);
        std::string junk(64, '\x5a');
        f.write(junk.data(), std::streamsize(junk.size()));
    }
    expectInputError(
        [&] {
            loadRaw(d / "c.raw.gz", {.dims = {16, 16, 16}, .type = ScalarType::U8});
        },
        {"c.raw.gz"});
    // Absurd dimensions are rejected before any allocation.
    expectInputError([&] { parseDims("1000000x1x1", "v.raw"); }, {"v.raw", "1000000"});
    expectInputError([&] { parseDims("0x4x4", "v.raw"); }, {"v.raw"});
    expectInputError([&] { parseDims("4x4", "v.raw"); }, {"XxYxZ"});
    expectInputError(
        [&] {
            loadRaw(d / "small.raw", {.dims = {16384, 16384, 16384}, .type = ScalarType::F32});
        },
        {"8 GiB"});
    // NaN voxels.
    float nan = std::nanf("");
    std::vector<std::uint8_t> fb(8);
    float vals[2] = {1.0f, nan};
    std::memcpy(fb.data(), vals, 8);
    writeFile(d / "nan.raw", fb);
    expectInputError([&] { loadRaw(d / "nan.raw", {.dims = {2, 1, 1}, .type = ScalarType::F32}); }, {"NaN"});
    expectInputError(
        [&] {
            loadRaw(d / "missing.raw", {.dims = {2, 1, 1}});
        },
        {"missing.raw", "no such file"});
    expectInputError([] { parseScalarType("complex64"); }, {"complex64"});
    expectInputError([] { loadVolume({.spec = "/nonexistent/vol.raw"}); }, {"vol.raw"});
}

TEST(TransferFunction, TableInterpolatesControlPoints) {
    auto tf = TransferFunction::fromJson(
        R"({"name":"t","points":[{"value":0.0,"color":[0,0,0],"alpha":0.0},{"value":1.0,"color":[1,0.5,0],"alpha":1.0}]})",
        "t.json");
    ASSERT_EQ(tf.table().size(), 256u);
    for (std::uint32_t i = 0; i < 256; i += 51) {
        float x = (float(i) + 0.5f) / 256.0f;
        EXPECT_NEAR(tf.table()[i].r, x, 1e-3);
        EXPECT_NEAR(tf.table()[i].g, 0.5f * x, 1e-3);
        EXPECT_NEAR(tf.table()[i].a, x, 1e-3);
    }
    for (const auto& name : TransferFunction::presetNames())
        EXPECT_NO_THROW(TransferFunction::load(name)) << name;
    EXPECT_GE(TransferFunction::presetNames().size(), 4u);
}

// The GPU's table holds log2(1 - opacity) per entry (the opacity correction is then one exp2):
// exactly 0 where transparent, the finite opaque value where opaque, the half-rounded log elsewhere.
TEST(TransferFunction, GpuTableHoldsLog2Transmittance) {
    auto tf = TransferFunction::fromJson(
        R"({"points":[{"value":0.25,"color":[0.2,0.4,0.6],"alpha":0},{"value":0.5,"color":[1,1,1],"alpha":0.5},)"
        R"({"value":0.75,"color":[1,1,1],"alpha":1}]})",
        "ramp.json");
    const auto& t = tf.table();
    const auto& g = tf.gpuTable();
    ASSERT_EQ(g.size(), t.size());
    int transparent = 0, opaque = 0, between = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        EXPECT_EQ(glm::vec3(g[i]), glm::vec3(t[i])) << i;
        if (t[i].a == 0.0f) {
            EXPECT_EQ(g[i].a, 0.0f) << i;
            ++transparent;
        } else if (t[i].a == 1.0f) {
            EXPECT_EQ(g[i].a, TransferFunction::kOpaqueLog2Transmittance) << i;
            ++opaque;
        } else {
            // 1 - 2^log recovers the opacity to the log's half precision (2^-11 relative).
            double log2T = std::log2(1.0 - double(t[i].a));
            EXPECT_NEAR(g[i].a, log2T, std::abs(log2T) * 1e-3 + 1e-7) << i;
            EXPECT_LT(g[i].a, 0.0f) << i;
            ++between;
        }
    }
    EXPECT_GT(transparent, 50);
    EXPECT_GT(opaque, 50);
    EXPECT_GT(between, 100);
    // The smallest half opacity still has a nonzero log: nothing visible is made transparent.
    auto faint = TransferFunction::fromJson(
        R"({"points":[{"value":0,"color":[1,1,1],"alpha":6e-8},{"value":1,"color":[1,1,1],"alpha":6e-8}]})",
        "faint.json");
    EXPECT_GT(faint.table()[0].a, 0.0f);
    EXPECT_LT(faint.gpuTable()[0].a, 0.0f);
}

// The clear range (TransferFunction::clearRange): every coordinate in it looks up only transparent
// entries, under a linear filter with exact weights and with its coordinate and weight rounded to
// 1/256 of an entry (a GPU's), the sampler clamping to the table's ends. Each finite end lies exactly
// 1.5 entries inside the end of a whole run of transparent entries (one entry of margin), and of the
// runs the one covering most of [-1, 2] is taken. The casts pass the samples there without the
// lookup, so a range an entry too wide changes images (PassingClearSamplesChangesNothing).
TEST(TransferFunction, ClearRangeLooksUpOnlyTransparentEntries) {
    auto opacityAt = [](const TransferFunction& tf, double u, bool rounded) {
        const auto& t = tf.table();
        const int n = int(t.size());
        double x = u * n - 0.5;
        if (rounded) x = std::round(x * 256.0) / 256.0;
        double base = std::floor(x), w = x - base;
        auto entry = [&](double i) { return double(t[std::size_t(std::clamp(int(i), 0, n - 1))].a); };
        return (1.0 - w) * entry(base) + w * entry(base + 1.0);
    };
    auto tfJson = [](std::vector<std::pair<double, double>> points) {
        std::string out = R"({"points":[)";
        for (std::size_t i = 0; i < points.size(); ++i)
            out += std::string(i ? "," : "") + R"({"value":)" + std::to_string(points[i].first) +
                   R"(,"color":[1,1,1],"alpha":)" + std::to_string(points[i].second) + "}";
        return out + "]}";
    };
    std::vector<std::pair<std::string, TransferFunction>> tfs;
    for (const auto& name : TransferFunction::presetNames())
        tfs.emplace_back(name, TransferFunction::load(name));
    // Opaque at 0: a run in the middle, the longer of two; one at the top; the whole table.
    tfs.emplace_back("middle",
                     TransferFunction::fromJson(
                         tfJson({{0, 0.3}, {0.2, 0}, {0.5, 0}, {0.6, 0.2}, {0.8, 0}, {0.85, 0}, {0.95, 0.1}}),
                         "middle.json"));
    tfs.emplace_back("top", TransferFunction::fromJson(tfJson({{0, 0.5}, {0.5, 0}, {1, 0}}), "top.json"));
    tfs.emplace_back("empty", TransferFunction::fromJson(tfJson({{0, 0}, {1, 0}}), "empty.json"));
    for (const auto& [name, tf] : tfs) {
        SCOPED_TRACE(name);
        const auto& t = tf.table();
        const int n = int(t.size());
        glm::vec2 r = tf.clearRange();
        ASSERT_LE(r.x, r.y) << "every TF here has a transparent run";
        double lo = std::max(double(r.x), -0.25), hi = std::min(double(r.y), 1.25);
        for (int s = 0; s <= 20000; ++s) {
            double u = lo + (hi - lo) * s / 20000.0;
            ASSERT_EQ(opacityAt(tf, u, false), 0.0) << "u " << u;
            ASSERT_EQ(opacityAt(tf, u, true), 0.0) << "u " << u;
        }
        auto transparent = [&](int i) { return i >= 0 && i < n && !(t[std::size_t(i)].a > 0.0f); };
        if (r.x > -TransferFunction::kUnbounded) {
            double first = double(r.x) * n - 1.5;
            ASSERT_NEAR(first, std::round(first), 1e-4);
            EXPECT_TRUE(transparent(int(std::round(first))) && !transparent(int(std::round(first)) - 1));
        }
        if (r.y < TransferFunction::kUnbounded) {
            double last = double(r.y) * n + 1.5;
            ASSERT_NEAR(last, std::round(last), 1e-4);
            EXPECT_TRUE(transparent(int(std::round(last))) && !transparent(int(std::round(last)) + 1));
        }
    }
    glm::vec2 middle = tfs[tfs.size() - 3].second.clearRange();
    EXPECT_GT(middle.x, 0.2f);
    EXPECT_LT(middle.y, 0.5f);
    EXPECT_EQ(tfs[tfs.size() - 2].second.clearRange().y, TransferFunction::kUnbounded);
    EXPECT_EQ(tfs.back().second.clearRange(),
              glm::vec2(-TransferFunction::kUnbounded, TransferFunction::kUnbounded));
    // One transparent entry at the start covers a window's values below the table (the open end).
    auto air = TransferFunction::fromJson(
        tfJson({{0, 0}, {0.0025, 0}, {0.004, 0.2}, {0.3, 0}, {0.31, 0}, {1, 0.5}}), "air.json");
    EXPECT_EQ(air.clearRange().x, -TransferFunction::kUnbounded);
    auto opaque = TransferFunction::fromJson(tfJson({{0, 0.01}, {1, 0.5}}), "opaque.json");
    EXPECT_GT(opaque.clearRange().x, opaque.clearRange().y) << "no transparent entry: empty";
}

TEST(TransferFunction, BadFilesAreClearErrors) {
    auto bad = [](const std::string& text, std::initializer_list<std::string> needles) {
        expectInputError([&] { TransferFunction::fromJson(text, "my_tf.json"); }, needles);
    };
    bad("{ not json", {"my_tf.json", "not valid JSON"});
    bad(R"({"name": [1], "points": []})", {"my_tf.json"});
    bad("[1,2]", {"my_tf.json", "object"});
    bad(R"({"name":"x"})", {"my_tf.json", "points"});
    bad(R"({"points":[{"value":0,"color":[0,0,0],"alpha":0}]})", {"at least 2"});
    bad(R"({"points":[{"value":0.5,"color":[0,0,0],"alpha":0},{"value":0.2,"color":[0,0,0],"alpha":0}]})",
        {"sorted"});
    bad(R"({"points":[{"value":0,"color":[0,0],"alpha":0},{"value":1,"color":[0,0,0],"alpha":0}]})",
        {"[r, g, b]"});
    bad(R"({"points":[{"value":0,"color":[0,0,0],"alpha":2},{"value":1,"color":[0,0,0],"alpha":0}]})",
        {"alpha", "[0, 1]"});
    bad(R"({"points":[{"value":0,"color":[0,0,0]},{"value":1,"color":[0,0,0],"alpha":0}]})", {"points[0]"});
    expectInputError([] { TransferFunction::load("/nonexistent/tf.json"); },
                     {"/nonexistent/tf.json", "presets"});
}

} // namespace
} // namespace sc
