// Output files that replace earlier ones whole or not at all. Every file of a batch is written to a
// temporary in its own folder (checked writes, fsync); commit() renames them all into place, so a run
// that fails or is interrupted before it leaves the previous run's files as they were, and a reader
// never sees a half-written file. A write error (full disk, quota, size limit) is an input error
// naming the file and the reason: exit 2.
#pragma once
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
    void commit(const std::function<void()>& whileLocked = {});

  private:
    std::filesystem::path temporaryFor(const std::filesystem::path& path);
    struct Staged {
        std::filesystem::path temporary, target;
        int slot = -1; // in the table SIGINT/SIGTERM/SIGHUP clean up (output_batch.cpp)
    };
    std::vector<Staged> staged_;
};

// The error of a failed output: an input error (exit 2) naming the file and the reason.
[[noreturn]] void writeFailed(const std::filesystem::path& path, const std::string& why);

// One file written the same way (a batch of one).
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

} // namespace sc::io
