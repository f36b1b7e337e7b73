// Raw voxel files, plain or gzip-compressed (zlib's gzread reads both). Sizes are checked before
// anything large is allocated.
#include "core/error.hpp"
#include "core/limits.hpp"
#include "volume/formats.hpp"
#include "volume/volume.hpp"
#include <algorithm>
#include <cmath>
#include <regex>
#include <zlib.h>

namespace sc {

namespace {
constexpr std::uint64_t kMaxAxis = kMaxImageSide; // larger than any device's 3D image limit
constexpr std::uint64_t kMaxBytes = 8ull << 30;   // 8 GiB of voxels
} // namespace

glm::uvec3 parseDims(const std::string& text, const std::string& what) {
    static const std::regex re(R"(^\s*(\d+)\s*[xX, ]\s*(\d+)\s*[xX, ]\s*(\d+)\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        inputError(what + ": dimensions '" + text + "' are not of the form XxYxZ");
    glm::uvec3 d;
    for (int i = 0; i < 3; ++i) {
        std::string s = m[i + 1].str();
        if (s.size() > 9 || std::stoull(s) == 0 || std::stoull(s) > kMaxAxis)
            inputError(what + ": dimension '" + s + "' is outside 1.." + std::to_string(kMaxAxis));
        d[i] = std::uint32_t(std::stoull(s));
    }
    return d;
}

bool rawDescFromName(const std::filesystem::path& path, RawDesc& out) {
    static const std::regex re(R"((\d+)x(\d+)x(\d+)_(uint8|uint16|int16|float32|float|u8|u16|i16|f32))");
    std::smatch m;
    std::string name = path.filename().string();
    if (!std::regex_search(name, m, re)) return false;
    out.dims = parseDims(m[1].str() + "x" + m[2].str() + "x" + m[3].str(), path.string());
    out.type = parseScalarType(m[4].str());
    return true;
}

Volume loadRaw(const std::filesystem::path& path, const RawDesc& desc) {
    const std::string what = path.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) inputError(what + ": no such file");
    for (int i = 0; i < 3; ++i)
        if (desc.dims[i] == 0 || desc.dims[i] > kMaxAxis)
            inputError(what + ": dimension " + std::to_string(desc.dims[i]) + " is outside 1.." +
                       std::to_string(kMaxAxis));
    for (int i = 0; i < 3; ++i)
        if (!(desc.spacing[i] > 0.0f) || !std::isfinite(desc.spacing[i]))
            inputError(what + ": spacing must be positive and finite");
    std::uint64_t expected = std::uint64_t(desc.dims.x) * desc.dims.y * desc.dims.z * scalarBytes(desc.type);
    if (expected > kMaxBytes)
        inputError(what + ": " + std::to_string(desc.dims.x) + "x" + std::to_string(desc.dims.y) + "x" +
                   std::to_string(desc.dims.z) + " " + scalarTypeName(desc.type) + " is " +
                   std::to_string(expected >> 20) + " MiB, above the 8 GiB limit");
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) inputError(what + ": cannot open");
    bool compressed = gzdirect(f) == 0;
    // An uncompressed file's size is known up front: reject a mismatch before allocating; a
    // compressed one bounds what it can inflate to.
    if (compressed) {
        auto size = std::filesystem::file_size(path, ec);
        try {
            if (!ec) checkInflation(what, expected, size);
        } catch (...) {
            gzclose(f);
            throw;
        }
    }
    if (!compressed) {
        auto size = std::filesystem::file_size(path, ec);
        if (!ec && size != expected) {
            gzclose(f);
            inputError(what + ": file has " + std::to_string(size) + " bytes but " +
                       std::to_string(desc.dims.x) + "x" + std::to_string(desc.dims.y) + "x" +
                       std::to_string(desc.dims.z) + " " + scalarTypeName(desc.type) + " needs " +
                       std::to_string(expected));
        }
    }
    std::vector<std::uint8_t> bytes(expected);
    std::uint64_t got = 0;
    while (got < expected) {
        unsigned chunk = unsigned(std::min<std::uint64_t>(expected - got, 1u << 30));
        int n = gzread(f, bytes.data() + got, chunk);
        if (n < 0) {
            int err = 0;
            std::string msg = gzerror(f, &err);
            gzclose(f);
            inputError(what + ": corrupt compressed data (" + msg + ")");
        }
        if (n == 0) break;
        got += std::uint64_t(n);
    }
    unsigned char extra;
    int more = got == expected ? gzread(f, &extra, 1) : 0;
    int err = 0;
    std::string gzmsg = more < 0 ? gzerror(f, &err) : "";
    gzclose(f);
    if (got < expected)
        inputError(what + ": truncated: " + std::to_string(got) + " bytes of voxels where " +
                   std::to_string(expected) + " are needed");
    if (more < 0) inputError(what + ": corrupt compressed data (" + gzmsg + ")");
    if (more > 0)
        inputError(what + ": holds more than the " + std::to_string(expected) + " bytes its dimensions need");
    return volumeFromScalars(path.filename().string(), desc.dims, desc.spacing, desc.type, false,
                             bytes.data(), bytes.size());
}

} // namespace sc
