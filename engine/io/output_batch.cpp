#include "io/output_batch.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <sys/file.h>
#include <unistd.h>
#include <zlib.h>

namespace sc::io {
namespace fs = std::filesystem;

namespace {

// The temporaries of every batch in flight, in a fixed table a signal handler can walk without
// allocating: SIGINT, SIGTERM or SIGHUP during a run (a --sequence of many frames) removes them
// and then ends the process as the signal would have. A path too long for a slot, or more than
// kSlots in flight, goes unregistered (the destructors still remove them on a normal exit).
constexpr int kSlots = 512;
constexpr std::size_t kSlotPath = 512;
char gTemporaries[kSlots][kSlotPath];
std::atomic<int> gSlotState[kSlots]; // 0 free, 1 being written, 2 holds a path

extern "C" void removeTemporariesAndDie(int sig) {
    for (int i = 0; i < kSlots; ++i)
        if (gSlotState[i].load() == 2) ::unlink(gTemporaries[i]);
    ::signal(sig, SIG_DFL);
    ::raise(sig);
}

constexpr int kCleanedSignals[] = {SIGINT, SIGTERM, SIGHUP};

// Holds the cleaned-up signals back while a batch renames its files: a signal arriving then is
// delivered when the renames are done, so an interrupt never leaves half a run in place.
class SignalsHeld {
  public:
    SignalsHeld() {
        sigset_t set;
        sigemptyset(&set);
        for (int sig : kCleanedSignals)
            sigaddset(&set, sig);
        ::pthread_sigmask(SIG_BLOCK, &set, &old_);
    }
    ~SignalsHeld() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
    SignalsHeld(const SignalsHeld&) = delete;
    SignalsHeld& operator=(const SignalsHeld&) = delete;

  private:
    sigset_t old_{};
};

std::uint32_t crcOf(std::string_view bytes) {
    uLong crc = ::crc32(0L, Z_NULL, 0);
    const auto* p = reinterpret_cast<const Bytef*>(bytes.data());
    for (std::size_t left = bytes.size(); left > 0;) { // crc32 takes a uInt length
        uInt n = uInt(std::min<std::size_t>(left, 1u << 30));
        crc = ::crc32(crc, p, n);
        p += n, left -= n;
    }
    return std::uint32_t(crc);
}

std::string hex32(std::uint32_t v) {
    char text[9];
    std::snprintf(text, sizeof text, "%08x", v);
    return text;
}

void installSignalCleanup() {
    static std::once_flag once;
    std::call_once(once, [] {
        for (int sig : kCleanedSignals) {
            struct sigaction old {};
            if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL)
                continue; // keep a caller's
            struct sigaction sa {};
            sa.sa_handler = removeTemporariesAndDie;
            sigemptyset(&sa.sa_mask);
            ::sigaction(sig, &sa, nullptr);
        }
    });
}

int registerTemporary(const fs::path& path) {
    installSignalCleanup();
    const std::string& text = path.native();
    if (text.size() >= kSlotPath) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int expected = 0;
        if (!gSlotState[i].compare_exchange_strong(expected, 1)) continue;
        std::memcpy(gTemporaries[i], text.c_str(), text.size() + 1);
        gSlotState[i].store(2);
        return i;
    }
    return -1;
}

void unregisterTemporary(int slot) {
    if (slot >= 0) gSlotState[slot].store(0);
}

// Temporaries a killed run left (SIGKILL, a crash, power loss): .stereocast-PID-N-NAME.tmp whose
// process no longer exists. Removed under the folder lock, so no live run's files are touched.
void removeDeadRunsTemporaries(const fs::path& folder) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder.empty() ? fs::path(".") : folder, ec)) {
        std::string name = e.path().filename().string();
        if (name.rfind(".stereocast-", 0) != 0 || e.path().extension() != ".tmp") continue;
        char* end = nullptr;
        long pid = std::strtol(name.c_str() + 12, &end, 10);
        if (pid <= 0 || *end != '-' || pid == long(::getpid())) continue;
        if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove(e.path(), ec);
    }
}

} // namespace

void writeFailed(const fs::path& path, const std::string& why) {
    throw Error(ErrorKind::Input, path.string() + ": cannot write (" + why + ")");
}

OutputBatch::~OutputBatch() {
    for (const auto& s : staged_) {
        std::error_code ec;
        fs::remove(s.temporary, ec);
        unregisterTemporary(s.slot);
    }
}

fs::path OutputBatch::temporaryFor(const fs::path& path) {
    static std::atomic<unsigned> counter{0};
    fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    return dir / (".stereocast-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" +
                  path.filename().string() + ".tmp");
}

void OutputBatch::add(const fs::path& path, std::string_view bytes) {
    fs::path temporary = temporaryFor(path);
    int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) writeFailed(path, std::strerror(errno));
    staged_.push_back({temporary, path, bytes.size(), crcOf(bytes), registerTemporary(temporary)});
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
        ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            int err = n < 0 ? errno : ENOSPC;
            ::close(fd);
            writeFailed(path, std::strerror(err));
        }
        p += n, left -= std::size_t(n);
    }
    int rc = ::fsync(fd), err = errno;
    if (::close(fd) != 0 && rc == 0) rc = -1, err = errno;
    if (rc != 0) writeFailed(path, std::strerror(err));
}

// Held while a batch renames its files: two runs into one folder commit one after the other, so the
// folder ends with one run's files whole, never a mix (flock: released when the descriptor closes,
// also when the process dies).
class FolderLock {
  public:
    explicit FolderLock(const fs::path& folder) {
        fs::path lock = (folder.empty() ? fs::path(".") : folder) / ".stereocast.lock";
        fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd_ < 0) writeFailed(lock, std::strerror(errno));
        while (::flock(fd_, LOCK_EX) != 0)
            if (errno != EINTR) writeFailed(lock, std::strerror(errno));
    }
    ~FolderLock() { ::close(fd_); }
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

  private:
    int fd_ = -1;
};

void OutputBatch::setManifest(const fs::path& path, std::string runId) {
    manifest_ = path;
    runId_ = std::move(runId);
}

void OutputBatch::commit(const std::function<void()>& whileLocked) {
    if (staged_.empty() && !whileLocked && manifest_.empty()) return;
    fs::path folder = !manifest_.empty() ? manifest_.parent_path()
                      : staged_.empty()  ? fs::path(".")
                                         : staged_.front().target.parent_path();
    FolderLock lock(folder);
    SignalsHeld held;
    std::vector<std::string> earlier; // the previous run's files, by its manifest
    if (!manifest_.empty()) {         // from here until the new one is in place, the folder is mid-commit
        earlier = manifestNames(manifest_);
        std::error_code ec;
        fs::remove(manifest_, ec);
        if (ec) writeFailed(manifest_, ec.message());
    }
    std::vector<Staged> renamed;
    for (auto& s : staged_) {
        std::error_code ec;
        fs::rename(s.temporary, s.target, ec);
        if (ec) writeFailed(s.target, ec.message());
        unregisterTemporary(s.slot);
        s.slot = -1; // renamed: no longer this batch's to remove, and the slot may be reused
        renamed.push_back(s);
    }
    staged_.clear();
    removeDeadRunsTemporaries(folder);
    if (whileLocked) whileLocked();
    if (manifest_.empty()) return;
    nlohmann::json files = nlohmann::json::array();
    std::set<std::string> names;
    for (const auto& s : renamed) {
        std::string name = s.target.lexically_relative(folder).generic_string();
        names.insert(name);
        files.push_back({{"name", name}, {"bytes", s.bytes}, {"crc32", hex32(s.crc32)}});
    }
    for (const auto& name : earlier) // an earlier run's file this run does not replace
        if (!names.count(name) && name.find('/') == std::string::npos && name != "..") {
            std::error_code ec;
            fs::remove(folder / name, ec);
        }
    nlohmann::json manifest{{"run_id", runId_}, {"files", files}};
    std::string text = manifest.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    OutputBatch one; // the manifest itself: written, synced and renamed like every other file
    one.add(manifest_, text);
    std::error_code ec;
    fs::rename(one.staged_.front().temporary, manifest_, ec);
    if (ec) writeFailed(manifest_, ec.message());
    unregisterTemporary(one.staged_.front().slot);
    one.staged_.clear();
}

std::string newRunId() {
    std::random_device entropy;
    auto now = std::chrono::system_clock::now().time_since_epoch();
    char text[64];
    std::snprintf(text, sizeof text, "%d-%llx-%08x", int(::getpid()),
                  (unsigned long long)std::chrono::duration_cast<std::chrono::microseconds>(now).count(),
                  unsigned(entropy()));
    return text;
}

namespace {

// The manifest's JSON, or nothing when it is missing or not one of ours.
std::optional<nlohmann::json> readManifest(const fs::path& manifest) {
    std::ifstream in(manifest, std::ios::binary);
    if (!in) return std::nullopt;
    auto json = nlohmann::json::parse(in, nullptr, false);
    if (json.is_discarded() || !json.is_object() || !json.contains("files") || !json["files"].is_array())
        return std::nullopt;
    return json;
}

} // namespace

std::vector<std::string> manifestNames(const fs::path& manifest) {
    std::vector<std::string> names;
    if (auto json = readManifest(manifest))
        for (const auto& f : (*json)["files"])
            if (f.is_object()) names.push_back(f.value("name", ""));
    return names;
}

ManifestCheck checkManifest(const fs::path& manifest) {
    ManifestCheck check;
    std::error_code ec;
    if (!fs::exists(manifest, ec)) {
        check.problems.push_back(manifest.string() +
                                 ": no manifest (the run into this folder was cut short while committing, "
                                 "or the folder is not a stereocast output)");
        return check;
    }
    auto read = readManifest(manifest);
    if (!read) {
        check.problems.push_back(manifest.string() + ": not a stereocast manifest");
        return check;
    }
    nlohmann::json& json = *read;
    check.runId = json.value("run_id", "");
    fs::path folder = manifest.parent_path().empty() ? fs::path(".") : manifest.parent_path();
    std::set<std::string> listed{manifest.filename().string()};
    for (const auto& f : json["files"]) {
        std::string name = f.value("name", "");
        listed.insert(name);
        check.files.push_back(name);
        std::ifstream file(folder / name, std::ios::binary);
        if (!file) {
            check.problems.push_back(name + ": listed but missing");
            continue;
        }
        std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
        if (bytes.size() != f.value("bytes", std::uint64_t(0)) || hex32(crcOf(bytes)) != f.value("crc32", ""))
            check.problems.push_back(name + ": differs from the manifest (size or CRC-32)");
    }
    for (const auto& e : fs::directory_iterator(folder, ec)) {
        std::string name = e.path().filename().string();
        if (name.front() == '.' || !e.is_regular_file() || listed.count(name)) continue;
        check.problems.push_back(name + ": not of run " + check.runId);
    }
    return check;
}

void writeFileAtomically(const fs::path& path, std::string_view bytes) {
    OutputBatch batch;
    batch.add(path, bytes);
    batch.commit();
}

} // namespace sc::io
