// Format detection, the shared scalar conversion, and the small text-header formats (MetaImage, VTK
// legacy, SLC). NRRD, NIfTI and DICOM go through their libraries (formats_libs.cpp).
#include "volume/formats.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/names.hpp"
#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <zlib.h>

namespace sc {

namespace fs = std::filesystem;

namespace {
constexpr Named<VolumeFormat> kFormats[] = {
    {VolumeFormat::Raw, "raw"},     {VolumeFormat::Nrrd, "NRRD"},           {VolumeFormat::Nifti, "NIfTI"},
    {VolumeFormat::Dicom, "DICOM"}, {VolumeFormat::MetaImage, "MetaImage"}, {VolumeFormat::Vtk, "VTK"},
    {VolumeFormat::Slc, "SLC"}};
} // namespace

const char* volumeFormatName(VolumeFormat f) {
    return nameOf(kFormats, f);
}

void checkInflation(const std::string& what, std::uint64_t declared, std::uint64_t compressed) {
    constexpr std::uint64_t kDeflateMaxRatio = 1032, kSlack = 4096; // gzip's header and trailer
    if (declared > kDeflateMaxRatio * compressed + kSlack)
        inputError(what + ": declares " + std::to_string(declared) + " bytes of voxels, more than its " +
                   std::to_string(compressed) + " bytes of gzip data can hold (deflate expands at most " +
                   std::to_string(kDeflateMaxRatio) + ":1)");
}

bool isGzipFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    unsigned char magic[2] = {0, 0};
    in.read(reinterpret_cast<char*>(magic), 2);
    return in.gcount() == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
}

void checkGeometry(const std::string& what, glm::uvec3 dims, glm::vec3 spacing, std::size_t bytesPerVoxel) {
    for (int i = 0; i < 3; ++i) {
        if (dims[i] == 0 || dims[i] > kMaxImageSide)
            inputError(what + ": dimension " + std::to_string(dims[i]) + " is outside 1.." +
                       std::to_string(kMaxImageSide));
        if (!(spacing[i] > 0.0f) || !std::isfinite(spacing[i]))
            inputError(what + ": voxel spacing " + std::to_string(spacing[i]) +
                       " must be positive and finite");
    }
    std::uint64_t bytes = std::uint64_t(dims.x) * dims.y * dims.z * bytesPerVoxel;
    if (bytes > (8ull << 30))
        inputError(what + ": " + std::to_string(bytes >> 20) + " MiB of voxels is above the 8 GiB limit");
}

Volume volumeFromScalars(std::string name, glm::uvec3 dims, glm::vec3 spacing, ScalarType type,
                         bool swapBytes, const std::uint8_t* bytes, std::size_t size, double slope,
                         double intercept) {
    std::size_t n = std::size_t(dims.x) * dims.y * dims.z, b = scalarBytes(type);
    if (size < n * b) throw Error(ErrorKind::Internal, "volumeFromScalars: too few bytes");
    bool identity = slope == 1.0 && intercept == 0.0;
    if (!swapBytes && identity &&
        (type == ScalarType::U8 || type == ScalarType::U16 || type == ScalarType::I16)) {
        std::vector<std::uint8_t> v(bytes, bytes + n * b);
        return volumeFromVoxels(std::move(name), dims, spacing, type, v);
    }
    if (!std::isfinite(slope) || !std::isfinite(intercept) || slope == 0.0)
        inputError(name + ": rescale slope " + std::to_string(slope) + " / intercept " +
                   std::to_string(intercept) + " is unusable");
    std::vector<std::uint8_t> out(n * 4);
    for (std::size_t i = 0; i < n; ++i) {
        std::uint8_t raw[8];
        std::memcpy(raw, bytes + i * b, b);
        if (swapBytes) std::reverse(raw, raw + b);
        double x = 0;
        switch (type) {
        case ScalarType::I8:
            x = double(std::int8_t(raw[0]));
            break;
        case ScalarType::U8:
            x = raw[0];
            break;
        case ScalarType::I16: {
            std::int16_t v;
            std::memcpy(&v, raw, 2);
            x = v;
            break;
        }
        case ScalarType::U16: {
            std::uint16_t v;
            std::memcpy(&v, raw, 2);
            x = v;
            break;
        }
        case ScalarType::I32: {
            std::int32_t v;
            std::memcpy(&v, raw, 4);
            x = v;
            break;
        }
        case ScalarType::U32: {
            std::uint32_t v;
            std::memcpy(&v, raw, 4);
            x = v;
            break;
        }
        case ScalarType::F32: {
            float v;
            std::memcpy(&v, raw, 4);
            x = v;
            break;
        }
        case ScalarType::F64: {
            double v;
            std::memcpy(&v, raw, 8);
            x = v;
            break;
        }
        }
        float f = float(x * slope + intercept);
        std::memcpy(&out[4 * i], &f, 4);
    }
    return volumeFromVoxels(std::move(name), dims, spacing, ScalarType::F32, out);
}

VolumeFormat detectVolumeFormat(const fs::path& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) return VolumeFormat::Dicom;
    // Content first: the first bytes (decompressed when gzip) name most formats.
    unsigned char head[352] = {};
    int got = 0;
    if (gzFile f = gzopen(path.c_str(), "rb")) {
        got = gzread(f, head, sizeof head);
        gzclose(f);
    }
    auto starts = [&](const char* magic) {
        return got >= int(std::strlen(magic)) && std::memcmp(head, magic, std::strlen(magic)) == 0;
    };
    if (starts("NRRD000")) return VolumeFormat::Nrrd;
    if (starts("# vtk DataFile")) return VolumeFormat::Vtk;
    if (got >= 132 && std::memcmp(head + 128, "DICM", 4) == 0) return VolumeFormat::Dicom;
    if (got >= 348 && (std::memcmp(head + 344, "n+1", 3) == 0 || std::memcmp(head + 344, "ni1", 3) == 0))
        return VolumeFormat::Nifti;
    if (got >= 8 && (std::memcmp(head + 4, "n+2", 3) == 0 || std::memcmp(head + 4, "ni2", 3) == 0))
        return VolumeFormat::Nifti;
    std::string name = path.filename().string(), lower = name;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    auto ends = [&](const char* ext) {
        return lower.size() >= std::strlen(ext) &&
               lower.compare(lower.size() - std::strlen(ext), std::string::npos, ext) == 0;
    };
    if (ends(".nrrd") || ends(".nhdr")) return VolumeFormat::Nrrd;
    if (ends(".nii") || ends(".nii.gz") || ends(".hdr")) return VolumeFormat::Nifti;
    if (ends(".mhd") || ends(".mha") || starts("ObjectType") || starts("NDims"))
        return VolumeFormat::MetaImage;
    if (ends(".vtk")) return VolumeFormat::Vtk;
    if (ends(".slc")) return VolumeFormat::Slc;
    if (ends(".dcm")) return VolumeFormat::Dicom;
    return VolumeFormat::Raw;
}

namespace {

std::vector<std::uint8_t> readExactly(const fs::path& path, std::uint64_t offset, std::uint64_t bytes,
                                      const std::string& what) {
    std::error_code ec;
    auto size = fs::file_size(path, ec);
    if (ec) inputError(what + ": cannot read " + path.string());
    if (size < offset || size - offset < bytes)
        inputError(what + ": truncated: " + std::to_string(size - std::min<std::uint64_t>(size, offset)) +
                   " bytes of voxels where " + std::to_string(bytes) + " are needed");
    std::ifstream in(path, std::ios::binary);
    in.seekg(std::streamoff(offset));
    std::vector<std::uint8_t> out(bytes);
    in.read(reinterpret_cast<char*>(out.data()), std::streamsize(bytes));
    if (!in) inputError(what + ": read error");
    return out;
}

bool hostIsBigEndian() {
    return std::endian::native == std::endian::big;
}

} // namespace

Volume loadMetaImage(const fs::path& path) {
    const std::string what = path.string();
    std::ifstream in(path, std::ios::binary);
    if (!in) inputError(what + ": cannot open");
    std::map<std::string, std::string> h;
    std::string line;
    std::uint64_t dataOffset = 0;
    while (std::getline(in, line)) {
        if (line.size() > 4096) inputError(what + ": header line too long (not a MetaImage header?)");
        auto eq = line.find('=');
        if (eq == std::string::npos) continue;
        auto trim = [](std::string s) {
            s.erase(0, s.find_first_not_of(" \t\r"));
            s.erase(s.find_last_not_of(" \t\r") + 1);
            return s;
        };
        std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
        h[key] = value;
        if (key == "ElementDataFile") {
            dataOffset = std::uint64_t(in.tellg());
            break;
        }
        if (h.size() > 200) inputError(what + ": too many header fields");
    }
    auto need = [&](const char* k) -> const std::string& {
        if (!h.count(k)) inputError(what + ": MetaImage header lacks " + std::string(k));
        return h[k];
    };
    {
        // Checked parse: std::stoi threw out_of_range (an internal error) for 11 digits or more.
        const std::string& text = need("NDims");
        char* end = nullptr;
        errno = 0;
        long n = std::strtol(text.c_str(), &end, 10);
        bool number = end != text.c_str() && errno == 0 &&
                      std::string(end).find_first_not_of(" \t\r") == std::string::npos;
        std::string shown = text.size() > 24 ? text.substr(0, 24) + "..." : text;
        if (!number || n != 3) inputError(what + ": only NDims = 3 is supported (got '" + shown + "')");
    }
    glm::uvec3 dims;
    glm::vec3 spacing(1.0f);
    {
        std::istringstream s(need("DimSize"));
        for (int i = 0; i < 3; ++i) {
            long long v = -1;
            if (!(s >> v) || v <= 0 || v > kMaxImageSide)
                inputError(what + ": DimSize '" + h["DimSize"] + "' is not 3 sizes in 1.." +
                           std::to_string(kMaxImageSide));
            dims[i] = std::uint32_t(v);
        }
    }
    if (h.count("ElementSpacing")) {
        std::istringstream s(h["ElementSpacing"]);
        for (int i = 0; i < 3; ++i)
            if (!(s >> spacing[i]))
                inputError(what + ": ElementSpacing '" + h["ElementSpacing"] + "' is not 3 numbers");
    }
    static const std::map<std::string, ScalarType> types = {
        {"MET_CHAR", ScalarType::I8},    {"MET_UCHAR", ScalarType::U8},  {"MET_SHORT", ScalarType::I16},
        {"MET_USHORT", ScalarType::U16}, {"MET_INT", ScalarType::I32},   {"MET_UINT", ScalarType::U32},
        {"MET_FLOAT", ScalarType::F32},  {"MET_DOUBLE", ScalarType::F64}};
    auto t = types.find(need("ElementType"));
    if (t == types.end()) inputError(what + ": unsupported ElementType " + h["ElementType"]);
    if (h.count("ElementNumberOfChannels") && h["ElementNumberOfChannels"] != "1")
        inputError(what + ": only single-channel MetaImages are supported");
    if (h.count("CompressedData") && (h["CompressedData"] == "True" || h["CompressedData"] == "true"))
        inputError(what + ": compressed MetaImage data is not supported");
    checkGeometry(what, dims, spacing, scalarBytes(t->second));
    std::string bigEndianKey =
        h.count("ElementByteOrderMSB") ? h["ElementByteOrderMSB"] : h["BinaryDataByteOrderMSB"];
    bool msb = bigEndianKey == "True" || bigEndianKey == "true";
    std::uint64_t bytes = std::uint64_t(dims.x) * dims.y * dims.z * scalarBytes(t->second);
    std::string file = need("ElementDataFile");
    std::vector<std::uint8_t> data = file == "LOCAL" ? readExactly(path, dataOffset, bytes, what)
                                                     : readExactly(path.parent_path() / file, 0, bytes, what);
    Volume v = volumeFromScalars(path.filename().string(), dims, spacing, t->second, msb != hostIsBigEndian(),
                                 data.data(), data.size());
    if (h.count("Modality")) v.modalityHint = "metaimage:" + h["Modality"].substr(0, 64);
    return v;
}

Volume loadVtk(const fs::path& path) {
    const std::string what = path.string();
    std::ifstream in(path, std::ios::binary);
    if (!in) inputError(what + ": cannot open");
    std::string line;
    std::getline(in, line);
    if (line.rfind("# vtk DataFile", 0) != 0) inputError(what + ": not a VTK legacy file");
    std::getline(in, line); // title
    std::string format;
    while (std::getline(in, format) && format.find_first_not_of(" \t\r") == std::string::npos) {
    }
    if (format.rfind("BINARY", 0) != 0 && format.rfind("ASCII", 0) != 0)
        inputError(what + ": expected BINARY or ASCII");
    bool binary = format.rfind("BINARY", 0) == 0;
    glm::uvec3 dims(0);
    glm::vec3 spacing(1.0f);
    std::string scalarType;
    long long points = -1; // signed: an unsigned read takes "-1" as 2^64 - 1
    bool dataset = false;
    for (int guard = 0; guard < 64 && std::getline(in, line); ++guard) {
        std::istringstream s(line);
        std::string key;
        s >> key;
        if (key == "DATASET") {
            std::string kind;
            s >> kind;
            if (kind != "STRUCTURED_POINTS")
                inputError(what + ": only DATASET STRUCTURED_POINTS is supported (got " + kind + ")");
            dataset = true;
        } else if (key == "DIMENSIONS") {
            long long x = 0, y = 0, z = 0;
            if (!(s >> x >> y >> z) || x <= 0 || y <= 0 || z <= 0 || x > kMaxImageSide || y > kMaxImageSide ||
                z > kMaxImageSide)
                inputError(what + ": DIMENSIONS '" + line + "' are not 3 sizes in 1.." +
                           std::to_string(kMaxImageSide));
            dims = glm::uvec3(std::uint32_t(x), std::uint32_t(y), std::uint32_t(z));
        } else if (key == "SPACING" || key == "ASPECT_RATIO") {
            if (!(s >> spacing.x >> spacing.y >> spacing.z))
                inputError(what + ": " + key + " is not 3 numbers");
        } else if (key == "POINT_DATA") {
            std::string text;
            s >> text;
            char* end = nullptr;
            errno = 0;
            points = std::strtoll(text.c_str(), &end, 10);
            if (text.empty() || *end != '\0' || errno != 0 || points < 0)
                inputError(what + ": POINT_DATA '" + text.substr(0, 24) + "' is not a voxel count");
        } else if (key == "SCALARS") {
            std::string name;
            s >> name >> scalarType;
            std::string components;
            if (s >> components && components != "1")
                inputError(what + ": only 1-component scalars are supported");
        } else if (key == "LOOKUP_TABLE") {
            break;
        }
    }
    if (!dataset || dims.x == 0 || scalarType.empty())
        inputError(what + ": missing DATASET, DIMENSIONS or SCALARS");
    static const std::map<std::string, ScalarType> types = {
        {"char", ScalarType::I8},   {"unsigned_char", ScalarType::U8},
        {"short", ScalarType::I16}, {"unsigned_short", ScalarType::U16},
        {"int", ScalarType::I32},   {"unsigned_int", ScalarType::U32},
        {"float", ScalarType::F32}, {"double", ScalarType::F64}};
    auto t = types.find(scalarType);
    if (t == types.end()) inputError(what + ": unsupported scalar type " + scalarType);
    checkGeometry(what, dims, spacing, scalarBytes(t->second));
    std::uint64_t n = std::uint64_t(dims.x) * dims.y * dims.z;
    if (points < 0) inputError(what + ": no POINT_DATA section");
    if (std::uint64_t(points) != n)
        inputError(what + ": POINT_DATA " + std::to_string(points) + " does not match the dimensions (" +
                   std::to_string(n) + ")");
    std::uint64_t bytes = n * scalarBytes(t->second);
    if (!binary) inputError(what + ": ASCII VTK data is not supported");
    std::vector<std::uint8_t> data = readExactly(path, std::uint64_t(in.tellg()), bytes, what);
    // VTK legacy binary data is big-endian.
    return volumeFromScalars(path.filename().string(), dims, spacing, t->second, !hostIsBigEndian(),
                             data.data(), data.size());
}

// VolVis SLC: text header (magic 11111, x y z, bits, spacing, units/source/compression), an icon,
// then slices, each run-length encoded when compression is 1.
Volume loadSlc(const fs::path& path) {
    const std::string what = path.string();
    std::ifstream in(path, std::ios::binary);
    if (!in) inputError(what + ": cannot open");
    long long magic = 0, x = 0, y = 0, z = 0, bits = 0;
    glm::vec3 spacing(1.0f);
    int units = 0, source = 0, modification = 0, compression = 0;
    if (!(in >> magic) || magic != 11111)
        inputError(what + ": not an SLC file (magic " + std::to_string(magic) + ")");
    if (!(in >> x >> y >> z >> bits >> spacing.x >> spacing.y >> spacing.z >> units >> source >>
          modification >> compression))
        inputError(what + ": truncated SLC header");
    if (bits != 8) inputError(what + ": only 8-bit SLC data is supported (got " + std::to_string(bits) + ")");
    if (x <= 0 || y <= 0 || z <= 0 || x > kMaxImageSide || y > kMaxImageSide || z > kMaxImageSide)
        inputError(what + ": absurd SLC dimensions");
    glm::uvec3 dims{std::uint32_t(x), std::uint32_t(y), std::uint32_t(z)};
    checkGeometry(what, dims, spacing, 1);
    // "W H X" then the icon's red, green and blue planes; every compressed slice is "SIZE X" + bytes.
    auto readTagged = [&](long long& value, const char* field) {
        char tag = 0;
        if (!(in >> value) || !(in >> tag) || tag != 'X')
            inputError(what + ": bad SLC " + std::string(field));
    };
    long long iw = 0, ih = 0;
    if (!(in >> iw)) inputError(what + ": bad SLC icon size");
    readTagged(ih, "icon size");
    if (iw < 0 || ih < 0 || iw > 4096 || ih > 4096) inputError(what + ": bad SLC icon size");
    in.seekg(std::streamoff(3 * iw * ih), std::ios::cur);
    std::size_t slice = std::size_t(x) * y;
    std::vector<std::uint8_t> data(slice * std::size_t(z));
    for (long long k = 0; k < z; ++k) {
        std::uint8_t* out = data.data() + std::size_t(k) * slice;
        if (compression == 0) {
            in.read(reinterpret_cast<char*>(out), std::streamsize(slice));
            if (!in) inputError(what + ": truncated at slice " + std::to_string(k));
            continue;
        }
        if (compression != 1) inputError(what + ": unknown SLC compression " + std::to_string(compression));
        long long size = 0;
        readTagged(size, ("size of slice " + std::to_string(k)).c_str());
        if (size < 0 || size > 4 * (long long)slice + 16)
            inputError(what + ": slice " + std::to_string(k) + " claims " + std::to_string(size) + " bytes");
        std::vector<std::uint8_t> rle(std::size_t(size), 0);
        in.read(reinterpret_cast<char*>(rle.data()), std::streamsize(size));
        if (!in) inputError(what + ": truncated at slice " + std::to_string(k));
        std::size_t pos = 0, o = 0;
        while (pos < rle.size()) {
            std::uint8_t c = rle[pos++];
            std::size_t count = c & 0x7F;
            if (count == 0) break;
            if (o + count > slice)
                inputError(what + ": slice " + std::to_string(k) + " decodes past its end");
            if (c & 0x80) {
                if (pos + count > rle.size())
                    inputError(what + ": slice " + std::to_string(k) + " is cut short");
                std::memcpy(out + o, rle.data() + pos, count);
                pos += count;
            } else {
                if (pos >= rle.size()) inputError(what + ": slice " + std::to_string(k) + " is cut short");
                std::memset(out + o, rle[pos++], count);
            }
            o += count;
        }
        if (o != slice)
            inputError(what + ": slice " + std::to_string(k) + " decodes to " + std::to_string(o) + " of " +
                       std::to_string(slice) + " voxels");
    }
    return volumeFromScalars(path.filename().string(), dims, spacing, ScalarType::U8, false, data.data(),
                             data.size());
}

} // namespace sc
