#include "io/output_batch.hpp"
#include "core/error.hpp"
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace sc::io {
namespace fs = std::filesystem;

void writeFailed(const fs::path& path, const std::string& why) {
    throw Error(ErrorKind::Input, path.string() + ": cannot write (" + why + ")");
}

OutputBatch::~OutputBatch() {
    for (const auto& s : staged_) {
        std::error_code ec;
        fs::remove(s.temporary, ec);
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
    staged_.push_back({temporary, path});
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
    FolderLock lock(staged_.empty() ? fs::path(".") : staged_.front().target.parent_path());
    for (const auto& s : staged_) {
        std::error_code ec;
        fs::rename(s.temporary, s.target, ec);
        if (ec) writeFailed(s.target, ec.message());
    }
    staged_.clear();
    if (whileLocked) whileLocked();
}

void writeFileAtomically(const fs::path& path, std::string_view bytes) {
    OutputBatch batch;
    batch.add(path, bytes);
    batch.commit();
}

} // namespace sc::io
