// What stereocast-profile writes, from its typed rows: summary.json, summary.csv, frames.csv,
// overhead.csv, trace.json (Chrome trace events of one frame), the paper's plots as SVG and the table
// on the terminal.
#pragma once
#include "render/profiler.hpp"

namespace sc::render {

struct ProfileReport {
    const BenchConfig& config;
    const std::vector<BenchDataset>& datasets; // those that were available
    std::string device, driver;
    const std::vector<ProfileRun>& runs;
    const std::vector<OverheadRow>& overhead;
    const nlohmann::json& trace;
};

// Trace events of frame 0 of runs[first...] (the baseline, then each variant, one after the other).
nlohmann::json traceEvents(const std::vector<ProfileRun>& runs, std::size_t first,
                           const std::string& dataset);

nlohmann::json profileSummaryJson(const ProfileReport& report);
void writeProfileFiles(const ProfileReport& report, const std::filesystem::path& out);
void printProfileTable(const ProfileReport& report, const std::filesystem::path& out, std::ostream& log);

} // namespace sc::render
