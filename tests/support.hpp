// Shared test support: one validated Vulkan context per test binary (lavapipe in ./test.sh), a
// check that no test produced a validation message, and image comparison statistics.
#pragma once
#include "core/error.hpp"
#include "core/image.hpp"
#include "vk/context.hpp"
#include <filesystem>
#include <gtest/gtest.h>
#include <memory>
#include <optional>

namespace sc::test {

gpu::Context& context();

// The device's subgroup size (lavapipe: LP_NATIVE_VECTOR_WIDTH / 32 lanes).
std::uint32_t subgroupSize();

// Fixture for GPU tests: fails a test during which the validation layer spoke.
class GpuTest : public ::testing::Test {
  protected:
    void SetUp() override { before_ = context().validationMessages(); }
    void TearDown() override {
        EXPECT_EQ(context().validationMessages(), before_)
            << "validation messages during this test (see stderr)";
    }

  private:
    std::uint32_t before_ = 0;
};

struct ImageDiff {
    double maxAbs = 0;       // largest channel difference (RGB and alpha)
    double meanAbs = 0;      // mean over pixels and RGBA channels
    double fractionOver = 0; // fraction of pixels whose largest channel difference exceeds `threshold`
};
ImageDiff compareImages(const ImageRGBA& a, const ImageRGBA& b, double threshold);

// Alpha-weighted centroid column of an image (the object's horizontal position), in pixels.
double alphaCentroidX(const ImageRGBA& image);

// Share of the rows with a visible pixel (r + g + b > 0.1) among columns [x0, x1) (x1 0: all):
// how much of a view's height the volume fills.
double litRowShare(const ImageRGBA& image, std::uint32_t x0 = 0, std::uint32_t x1 = 0);

// Share of the pixels whose alpha exceeds `threshold`.
double alphaShare(const ImageRGBA& image, float threshold);

// Runs a shell command, capturing stdout and stderr together.
struct CommandResult {
    int code = -1; // exit status, -1 when the command did not exit normally
    std::string output;
};
CommandResult runCommand(const std::string& command);

// runCommand, also measuring the peak resident memory (KiB) of the command and every process it
// started: run from a fresh child process, whose RUSAGE_CHILDREN covers that tree alone.
struct MeasuredCommand : CommandResult {
    long peakKiB = -1;
};
MeasuredCommand runCommandMeasured(const std::string& command);

// Whether a preview's output says it found no display: under a loaded machine xvfb-run's private X
// server failed now and then. That is the harness, not the preview, and the callers run it once more.
bool xServerFailed(const std::string& previewOutput);

// A per-process scratch folder under the system's temporary directory.
std::filesystem::path tempDir(const std::string& name);

// An environment variable (one of engine/core/debug.hpp's switches) set for one scope and unset at
// its end, also when the scope ends by an exception. An empty value leaves it unset.
class ScopedEnv {
  public:
    ScopedEnv(const char* name, const std::string& value);
    ~ScopedEnv();
    ScopedEnv(const ScopedEnv&) = delete;
    ScopedEnv& operator=(const ScopedEnv&) = delete;

  private:
    const char* name_;
};

// Runs f and expects an error of `kind` (bad input or a device limit: exit code 2) whose message
// contains every needle.
template <class F> void expectError(ErrorKind kind, F f, std::initializer_list<std::string> needles) {
    try {
        f();
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), kind) << e.what();
        EXPECT_EQ(e.exitCode(), 2);
        for (const auto& n : needles)
            EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
    }
}

template <class F> void expectInputError(F f, std::initializer_list<std::string> needles) {
    expectError(ErrorKind::Input, f, needles);
}

// Path of ../shared/data when it exists (tests that need it skip otherwise).
std::string sharedDataDir();

} // namespace sc::test
