#include "io/output_batch.hpp"
#include "core/error.hpp"
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <mutex>
#include <sys/file.h>
#include <unistd.h>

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

void installSignalCleanup() {
    static std::once_flag once;
    std::call_once(once, [] {
        for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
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
    staged_.push_back({temporary, path, registerTemporary(temporary)});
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

void OutputBatch::commit(const std::function<void()>& whileLocked) {
    if (staged_.empty() && !whileLocked) return;
    fs::path folder = staged_.empty() ? fs::path(".") : staged_.front().target.parent_path();
    FolderLock lock(folder);
    for (auto& s : staged_) {
        std::error_code ec;
        fs::rename(s.temporary, s.target, ec);
        if (ec) writeFailed(s.target, ec.message());
        unregisterTemporary(s.slot);
        s.slot = -1; // renamed: no longer this batch's to remove, and the slot may be reused
    }
    staged_.clear();
    removeDeadRunsTemporaries(folder);
    if (whileLocked) whileLocked();
}

void writeFileAtomically(const fs::path& path, std::string_view bytes) {
    OutputBatch batch;
    batch.add(path, bytes);
    batch.commit();
}

} // namespace sc::io
