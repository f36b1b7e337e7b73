// Output files that replace earlier ones whole or not at all. Every file of a batch is written to a
// temporary in its own folder (checked writes, fsync); commit() renames them all into place, so a run
// that fails or is interrupted before it leaves the previous run's files as they were, and a reader
// never sees a half-written file. A write error (full disk, quota, size limit) is an input error
// naming the file and the reason: exit 2.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace sc::io {

class OutputBatch {
  public:
    OutputBatch() = default;
    OutputBatch(const OutputBatch&) = delete;
    OutputBatch& operator=(const OutputBatch&) = delete;
    ~OutputBatch(); // removes the temporaries of an uncommitted batch

    // Stages `bytes` as `path`.
    void add(const std::filesystem::path& path, std::string_view bytes);
    // Renames every staged file into place, in order, holding a lock on the first file's folder
    // (.stereocast.lock) so that concurrent runs into one folder commit one after the other; then
    // runs `whileLocked` (removing the files of an earlier, longer run, say).
    // SIGINT, SIGTERM and SIGHUP wait until the renames are done, so an interrupt never splits them.
    void commit(const std::function<void()>& whileLocked = {});

    // Names the run's manifest (manifest.json in the output folder). commit() then removes the
    // previous run's manifest before it renames anything and writes this one last, listing every
    // file of the batch with its size and CRC-32 under `runId`. A folder without a manifest is
    // mid-commit or was cut short there (SIGKILL, power loss): checkManifest() says so.
    void setManifest(const std::filesystem::path& path, std::string runId);

  private:
    std::filesystem::path temporaryFor(const std::filesystem::path& path);
    struct Staged {
        std::filesystem::path temporary, target;
        std::uint64_t bytes = 0;
        std::uint32_t crc32 = 0;
        int slot = -1; // in the table SIGINT/SIGTERM/SIGHUP clean up (output_batch.cpp)
    };
    void writeManifest(const std::function<void()>& whileLocked);
    std::vector<Staged> staged_;
    std::filesystem::path manifest_;
    std::string runId_;
};

// A run id unique across processes and runs (process id, time, random bits), for summary.json and
// the manifest.
std::string newRunId();

// What a folder's manifest.json vouches for: the run, its files, and every way the folder disagrees
// (no manifest, a listed file missing or changed, a file of the run's kind the manifest does not
// list). Empty `problems` means the folder holds exactly one run's files, whole.
struct ManifestCheck {
    std::string runId;
    std::vector<std::string> files, problems;
};
ManifestCheck checkManifest(const std::filesystem::path& manifest);
// The file names a manifest lists (none when it is missing or malformed), without reading the files.
std::vector<std::string> manifestNames(const std::filesystem::path& manifest);

// The error of a failed output: an input error (exit 2) naming the file and the reason.
[[noreturn]] void writeFailed(const std::filesystem::path& path, const std::string& why);

// One file written the same way (a batch of one).
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

} // namespace sc::io
