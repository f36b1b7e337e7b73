#include "support.hpp"
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace sc::test {

gpu::Context& context() {
    static gpu::Context ctx({.validation = true, .quiet = true});
    return ctx;
}

std::uint32_t subgroupSize() {
    return context().subgroups().subgroupSize;
}

ImageDiff compareImages(const ImageRGBA& a, const ImageRGBA& b, double threshold) {
    ImageDiff d;
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    if (a.pixels.size() != b.pixels.size() || a.pixels.empty()) return d;
    std::size_t over = 0;
    double sum = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        double m = 0;
        for (int c = 0; c < 4; ++c) {
            double e = std::abs(double(a.pixels[i][c]) - double(b.pixels[i][c]));
            if (std::isnan(e)) e = std::numeric_limits<double>::infinity(); // NaN differs from everything
            m = std::max(m, e);
            sum += e;
        }
        d.maxAbs = std::max(d.maxAbs, m);
        if (m > threshold) ++over;
    }
    d.meanAbs = sum / (4.0 * double(a.pixels.size()));
    d.fractionOver = double(over) / double(a.pixels.size());
    return d;
}

double alphaCentroidX(const ImageRGBA& image) {
    double sw = 0, sx = 0;
    for (std::uint32_t y = 0; y < image.height; ++y)
        for (std::uint32_t x = 0; x < image.width; ++x) {
            double w = image.at(x, y).a;
            sw += w;
            sx += w * (double(x) + 0.5);
        }
    return sw > 0 ? sx / sw : -1.0;
}

double litRowShare(const ImageRGBA& image, std::uint32_t x0, std::uint32_t x1) {
    if (x1 == 0) x1 = image.width;
    std::uint32_t lit = 0;
    for (std::uint32_t y = 0; y < image.height; ++y)
        for (std::uint32_t x = x0; x < x1; ++x)
            if (image.at(x, y).r + image.at(x, y).g + image.at(x, y).b > 0.1f) {
                ++lit;
                break;
            }
    return image.height ? double(lit) / double(image.height) : 0.0;
}

bool xServerFailed(const std::string& previewOutput) {
    return previewOutput.find("cannot open a window: no display") != std::string::npos;
}

ScopedEnv::ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (!value.empty()) setenv(name, value.c_str(), 1);
}

ScopedEnv::~ScopedEnv() {
    unsetenv(name_);
}

CommandResult runCommand(const std::string& command) {
    CommandResult r;
    FILE* p = popen((command + " 2>&1").c_str(), "r");
    if (!p) return r;
    char buf[4096];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, p))
        r.output.append(buf, n);
    int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

double alphaShare(const ImageRGBA& image, float threshold) {
    double n = 0;
    for (const auto& p : image.pixels)
        n += p.a > threshold;
    return image.pixels.empty() ? 0.0 : n / double(image.pixels.size());
}

MeasuredCommand runCommandMeasured(const std::string& command) {
    MeasuredCommand r;
    int pipeFds[2];
    if (::pipe(pipeFds) != 0) return r;
    pid_t pid = ::fork();
    if (pid < 0) return r;
    if (pid == 0) { // a fresh process: its children's rusage is the command's alone
        ::close(pipeFds[0]);
        CommandResult c = runCommand(command);
        struct rusage usage {};
        ::getrusage(RUSAGE_CHILDREN, &usage);
        long header[2] = {c.code, usage.ru_maxrss};
        ssize_t ok = ::write(pipeFds[1], header, sizeof header);
        ok += ::write(pipeFds[1], c.output.data(), c.output.size());
        _exit(ok > 0 ? 0 : 1);
    }
    ::close(pipeFds[1]);
    std::string bytes;
    char buf[4096];
    for (ssize_t n; (n = ::read(pipeFds[0], buf, sizeof buf)) != 0;) {
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) break;
        bytes.append(buf, std::size_t(n));
    }
    ::close(pipeFds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    long header[2];
    if (bytes.size() < sizeof header) return r;
    std::memcpy(header, bytes.data(), sizeof header);
    r.code = int(header[0]);
    r.peakKiB = header[1];
    r.output = bytes.substr(sizeof header);
    return r;
}

std::filesystem::path tempDir(const std::string& name) {
    auto d =
        std::filesystem::temp_directory_path() / ("stereocast-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
}

std::string sharedDataDir() {
    for (const char* p : {"../shared/data", "../../shared/data", "../../../shared/data"}) {
        std::filesystem::path dir = std::filesystem::path(STEREOCAST_SOURCE_DIR) / p;
        if (std::filesystem::is_directory(dir)) return std::filesystem::canonical(dir).string();
    }
    return "";
}

} // namespace sc::test
