// DICOM through GDCM in a child process. Debian's GDCM asserts (abort) on some malformed files
// (../shared/repro/dicom/gdcm_assert_*.dcm), and no validation of ours can know every such path
// through its parser; a child that dies takes only itself down, and the parent reports the file. The
// child sends the finished Volume back through a pipe.
#include "core/error.hpp"
#include "core/limits.hpp"
#include "volume/formats.hpp"
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace sc {
namespace {

// The Volume's fields, flat: what the child writes and the parent reads, in this order.
struct VolumeHeader {
    std::uint32_t dims[3];
    float spacing[3];
    std::int32_t sourceType, format;
    double valueMin, valueMax;
    std::int32_t oriented, hasWindow;
    float axes[9];
    double window[2];
    double indexToPhysical[16];
    char physicalFrame[32];
    std::uint64_t nameBytes, hintBytes, texelBytes;
};

bool writeAll(int fd, const void* data, std::size_t n) {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
        ssize_t w = ::write(fd, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return false;
        p += w, n -= std::size_t(w);
    }
    return true;
}

void sendVolume(int fd, const Volume& v) {
    VolumeHeader h{};
    for (int i = 0; i < 3; ++i)
        h.dims[i] = v.dims[i], h.spacing[i] = v.spacing[i];
    h.sourceType = std::int32_t(v.sourceType);
    h.format = std::int32_t(v.format);
    h.valueMin = v.valueMin, h.valueMax = v.valueMax;
    h.oriented = v.oriented;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            h.axes[3 * c + r] = v.axes[c][r];
    h.hasWindow = v.window.has_value();
    if (v.window) h.window[0] = (*v.window)[0], h.window[1] = (*v.window)[1];
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            h.indexToPhysical[4 * c + r] = v.indexToPhysical[c][r];
    std::snprintf(h.physicalFrame, sizeof h.physicalFrame, "%s", v.physicalFrame.c_str());
    h.nameBytes = v.name.size();
    h.hintBytes = v.modalityHint.size();
    h.texelBytes = v.textureBytes();
    if (!writeAll(fd, &h, sizeof h) || !writeAll(fd, v.name.data(), v.name.size()) ||
        !writeAll(fd, v.modalityHint.data(), v.modalityHint.size()) ||
        !writeAll(fd, v.textureData(), v.textureBytes()))
        _exit(3);
}

Volume receiveVolume(const std::string& bytes, const std::string& what) {
    auto broken = [&] {
        throw Error(ErrorKind::Internal, what + ": the DICOM reader's answer is malformed");
    };
    if (bytes.size() < sizeof(VolumeHeader)) broken();
    VolumeHeader h;
    std::memcpy(&h, bytes.data(), sizeof h);
    // Subtracted, not summed: a corrupt texel count near 2^64 must not wrap onto the real size.
    if (h.nameBytes > 4096 || h.hintBytes > 4096 || bytes.size() - sizeof h < h.nameBytes + h.hintBytes ||
        h.texelBytes != bytes.size() - sizeof h - h.nameBytes - h.hintBytes)
        broken();
    for (std::uint32_t d : h.dims)
        if (d == 0 || d > kMaxImageSide) broken();
    if (h.format != std::int32_t(TexelFormat::R8) && h.format != std::int32_t(TexelFormat::R16)) broken();
    if (h.sourceType < 0 || h.sourceType > std::int32_t(ScalarType::F64)) broken();
    Volume v;
    v.name.assign(bytes.data() + sizeof h, h.nameBytes);
    v.modalityHint.assign(bytes.data() + sizeof h + h.nameBytes, h.hintBytes);
    v.dims = glm::uvec3(h.dims[0], h.dims[1], h.dims[2]);
    v.spacing = glm::vec3(h.spacing[0], h.spacing[1], h.spacing[2]);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            v.indexToPhysical[c][r] = h.indexToPhysical[4 * c + r];
    h.physicalFrame[sizeof h.physicalFrame - 1] = '\0';
    v.physicalFrame = h.physicalFrame;
    v.sourceType = ScalarType(h.sourceType);
    v.format = TexelFormat(h.format);
    v.valueMin = h.valueMin, v.valueMax = h.valueMax;
    v.oriented = h.oriented != 0;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            v.axes[c][r] = h.axes[3 * c + r];
    if (h.hasWindow) v.window = glm::dvec2(h.window[0], h.window[1]);
    const char* texels = bytes.data() + sizeof h + h.nameBytes + h.hintBytes;
    if (h.texelBytes != v.voxelCount() * (v.format == TexelFormat::R8 ? 1 : 2)) broken();
    if (v.format == TexelFormat::R8)
        v.texels8.assign(texels, texels + h.texelBytes);
    else {
        v.texels16.resize(v.voxelCount());
        std::memcpy(v.texels16.data(), texels, h.texelBytes);
    }
    return v;
}

// GDCM allocates the pixel data a file declares before reading it (a 129 KiB file,
// ../shared/repro/dicom/gdcm_huge_allocation.dcm, asked for 4 GB). The child's address space is
// capped at what it maps now plus what the input can need: a fixed allowance for the reader and
// kBytesPerInputByte for each byte of the input's files (compressed pixel data expands; a
// volume's texels are at most 8 bytes a voxel), at most half the machine's memory. Sanitizer
// builds map terabytes of shadow memory and are left uncapped.
constexpr std::uint64_t kReaderAllowance = 256ull << 20, kBytesPerInputByte = 64;

std::uint64_t inputBytes(const std::filesystem::path& input) {
    std::error_code ec;
    if (!std::filesystem::is_directory(input, ec)) return std::filesystem::file_size(input, ec);
    std::uint64_t total = 0; // GDCM reads the folder's files, not its subfolders
    for (const auto& e : std::filesystem::directory_iterator(input, ec))
        if (e.is_regular_file(ec)) total += e.file_size(ec);
    return total;
}

std::uint64_t childMemoryLimit(const std::filesystem::path& input) {
    std::uint64_t mapped = 0;
    if (FILE* statm = std::fopen("/proc/self/statm", "r")) {
        unsigned long long pages = 0;
        if (std::fscanf(statm, "%llu", &pages) == 1) mapped = pages * std::uint64_t(::sysconf(_SC_PAGESIZE));
        std::fclose(statm);
    }
    std::uint64_t ram = std::uint64_t(::sysconf(_SC_PHYS_PAGES)) * std::uint64_t(::sysconf(_SC_PAGESIZE));
    std::uint64_t need = kReaderAllowance + std::min(inputBytes(input), ram) * kBytesPerInputByte;
    return mapped + std::min(need, std::max(ram / 2, kReaderAllowance));
}

// Set when an allocation ran into the cap: GDCM catches the std::bad_alloc and reports only that it
// could not read the file, so the child adds the reason.
bool gAllocationRefused = false;

void noteRefusedAllocation() {
    gAllocationRefused = true;
    std::set_new_handler(nullptr);
    throw std::bad_alloc();
}

void capChildMemory(const std::filesystem::path& input) {
    std::set_new_handler(noteRefusedAllocation);
#if defined(__SANITIZE_ADDRESS__)
    (void)input;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
    (void)input;
#else
    struct rlimit limit {};
    limit.rlim_cur = limit.rlim_max = rlim_t(childMemoryLimit(input));
    ::setrlimit(RLIMIT_AS, &limit);
#endif
#else
    struct rlimit limit {};
    limit.rlim_cur = limit.rlim_max = rlim_t(childMemoryLimit(input));
    ::setrlimit(RLIMIT_AS, &limit);
#endif
}

} // namespace

Volume loadDicomIsolated(const std::filesystem::path& input, const LoadProgress& progress) {
    const std::string what = input.string();
    int data[2], message[2];
    if (::pipe(data) != 0 || ::pipe(message) != 0)
        throw Error(ErrorKind::Internal, what + ": cannot create a pipe (" + std::strerror(errno) + ")");
    pid_t pid = ::fork();
    if (pid < 0) throw Error(ErrorKind::Internal, what + ": cannot fork (" + std::strerror(errno) + ")");
    if (pid == 0) { // the child: parse, send, exit without running the parent's destructors
        ::close(data[0]), ::close(message[0]);
        const std::string refusedAllocation =
            "the DICOM reader asked for more memory than " + std::to_string(inputBytes(input) >> 10) +
            " KiB of input can need, over " +
            std::to_string((kReaderAllowance + inputBytes(input) * kBytesPerInputByte) >> 20) +
            " MiB: it declares more pixel data than it holds";
        try {
            capChildMemory(input);
            sendVolume(data[1], loadDicom(input, progress));
            _exit(0);
        } catch (const std::bad_alloc&) {
            std::string m = what + ": " + refusedAllocation;
            writeAll(message[1], m.data(), m.size());
            _exit(2);
        } catch (const Error& e) {
            std::string m = e.what();
            if (gAllocationRefused) m += " (" + refusedAllocation + ")";
            writeAll(message[1], m.data(), m.size());
            _exit(e.exitCode() == 2 ? 2 : 4);
        } catch (...) {
            _exit(5);
        }
    }
    ::close(data[1]), ::close(message[1]);
    // Read both pipes to their ends (the message is short: written only after the data closes).
    std::string bytes, text;
    char buf[1 << 16];
    for (ssize_t n; (n = ::read(data[0], buf, sizeof buf)) != 0;) {
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) break;
        bytes.append(buf, std::size_t(n));
    }
    for (ssize_t n; (n = ::read(message[0], buf, sizeof buf)) != 0;) {
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) break;
        text.append(buf, std::size_t(n));
    }
    ::close(data[0]), ::close(message[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (WIFSIGNALED(status))
        inputError(what + ": the DICOM reader (GDCM) failed on this file (" + strsignal(WTERMSIG(status)) +
                   "): malformed DICOM");
    int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (code == 2) inputError(text);
    if (code != 0) throw Error(ErrorKind::Internal, text.empty() ? what + ": the DICOM reader failed" : text);
    return receiveVolume(bytes, what);
}

} // namespace sc
