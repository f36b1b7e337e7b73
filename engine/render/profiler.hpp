// The benchmark behind stereocast-profile: sweeps of datasets x resolutions x layer counts x shading
// over a turn about y, with two-pass and the stereo variants (layers, fused, with and without each
// improvement) interleaved frame by frame, GPU timestamps per pass,
// medians with min/max, and the paper's figures (Fig. 6, 10, 11, Table 2) as CSV, JSON and SVG.
#pragma once
#include "render/job.hpp"
#include <filesystem>
#include <ostream>

namespace sc::render {

struct BenchDataset {
    std::string name;
    VolumeSource source;
    std::string tf;
    bool optional = false; // skipped (with a note) when its file is missing
};

// One stereo renderer configuration of the sweep, measured against the two-pass baseline.
struct BenchVariant {
    std::string name;
    Mode mode = kDefaultMode;
    Improvements improvements;
};

struct BenchConfig {
    std::string name;
    std::string hmd = "paper";
    std::uint32_t frames = 50; // steps of the 360 degree turn
    std::uint32_t warmup = 1;  // untimed frames per configuration
    std::uint32_t repeat = 2;  // interleaved runs per frame and variant; the fastest counts
    LayerInit layerInit = LayerInit::Spans;
    std::vector<std::uint32_t> resolutions{512};
    // Instead of square resolutions: per-eye sizes as these fractions of the profile's (0.5: 540x600
    // for the Vive), so asymmetric frusta keep their aspect.
    std::vector<double> scales;
    std::vector<std::uint32_t> layers{32}; // h from eq. 9 for each L
    std::vector<ShadingOptions> shading{{}};
    std::vector<BenchVariant> variants{{"hybrid", Mode::Hybrid, {}}};
    std::vector<bool> skipEmpty{false}; // empty-space skipping off/on (baseline and variants alike)
    std::vector<BenchDataset> datasets;
    // Fig. 11: clear and composite overhead against L per resolution (first dataset, clear init).
    std::vector<std::uint32_t> overheadResolutions;
    std::vector<std::uint32_t> overheadLayers;
    std::uint32_t overheadFrames = 3;
};

// A preset name (config/bench/NAME.json, embedded) or a JSON file path.
BenchConfig loadBenchConfig(const std::string& nameOrPath);

struct ProfileOptions {
    BenchConfig config;
    std::filesystem::path out = "out/profile";
    std::string device;
    bool validation = false;
    bool quiet = false;
};

// Median, minimum and maximum of a series of measurements.
struct Stat {
    double median = 0, min = 0, max = 0;
};
Stat stat(std::vector<double> values);

// One frame of one variant: its fastest run, the baseline's fastest run, and DSSIM against it.
struct FrameSample {
    std::uint32_t frame = 0;
    double angleDeg = 0;
    FrameTimes twoPass, stereo;
    double dssim = 0;
    double holes25 = 0, holes10 = 0; // lit reference pixels off by > 0.25, > 0.1 (metrics/holes.hpp)
    double speedup() const { return render::speedup(stereo.stereoMs, twoPass.leftMs, twoPass.rightMs); }
};

// One row of the sweep: a dataset, size, L, shading, skipping and variant over all frames.
struct ProfileRun {
    std::string dataset;
    std::uint32_t width = 0, height = 0, layers = 0;
    BenchVariant variant;
    ShadingOptions shading;
    bool skipEmpty = false;
    double nearPlane = 0;
    std::uint64_t layerBytes = 0, spanBytes = 0, extraBytes = 0;
    std::uint32_t sharedBytes = 0;
    std::vector<FrameSample> frames;
    // From the frames (ProfileRun::finish).
    Stat left, right, stereo, clear, cast, composite, recast, vFrames;
    double recastShare = 0; // hybrid: mean share of the eye's pixels re-cast
    double speedupV = 0, dssimMean = 0, dssimMax = 0;
    double holes25Mean = 0, holes25Max = 0, holes10Mean = 0, holes10Max = 0;
    void finish();
};

// Fig. 11: clear and composite time of one size and L.
struct OverheadRow {
    std::uint32_t width = 0, layers = 0;
    double clearMs = 0, compositeMs = 0;
    std::uint64_t layerBytes = 0;
};

// Runs the sweep; writes frames.csv, summary.csv, summary.json, overhead.csv, trace.json and the
// plots into options.out; prints a table. Returns the summary JSON.
nlohmann::json runProfile(const ProfileOptions& options, std::ostream& log);

} // namespace sc::render
