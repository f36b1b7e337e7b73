// NRRD through Teem's nrrd, NIfTI through niftilib, DICOM through GDCM. Headers are read and their
// sizes checked before any voxel is allocated; the libraries' own messages end up in ours.
#include "core/error.hpp"
#include "core/limits.hpp"
#include "volume/formats.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <glm/glm.hpp>
#include <iostream>
#include <memory>
#include <optional>
#include <set>

#include <gdcmDirectory.h>
#include <gdcmIPPSorter.h>
#include <gdcmImageReader.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>
#include <nifti2_io.h>
#include <sstream>
#include <teem/nrrd.h>

namespace sc {

namespace fs = std::filesystem;

namespace {

std::string biffMessage() {
    char* err = biffGetDone(NRRD);
    std::string msg = err ? err : "unknown error";
    free(err);
    for (auto& c : msg)
        if (c == '\n') c = ' ';
    while (!msg.empty() && msg.back() == ' ')
        msg.pop_back();
    return msg;
}

struct NrrdDeleter {
    void operator()(Nrrd* n) const { nrrdNuke(n); }
};
struct NrrdIoDeleter {
    void operator()(NrrdIoState* n) const { nrrdIoStateNix(n); }
};

ScalarType nrrdScalar(int type, const std::string& what) {
    switch (type) {
    case nrrdTypeChar:
        return ScalarType::I8;
    case nrrdTypeUChar:
        return ScalarType::U8;
    case nrrdTypeShort:
        return ScalarType::I16;
    case nrrdTypeUShort:
        return ScalarType::U16;
    case nrrdTypeInt:
        return ScalarType::I32;
    case nrrdTypeUInt:
        return ScalarType::U32;
    case nrrdTypeFloat:
        return ScalarType::F32;
    case nrrdTypeDouble:
        return ScalarType::F64;
    default:
        inputError(what + ": unsupported NRRD type " + std::string(airEnumStr(nrrdType, type)));
    }
}

// Teem reads an explicit "nan" spacing as unset: look for it in the header text.
void rejectNanSpacing(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    for (int n = 0; n < 256 && std::getline(in, line) && !line.empty(); ++n) {
        std::string lower = line;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        if ((lower.rfind("spacings:", 0) == 0 || lower.rfind("space directions:", 0) == 0) &&
            lower.find("nan") != std::string::npos && lower.find("none") == std::string::npos)
            inputError(path.string() + ": NaN voxel spacing (" + line + ")");
    }
}

} // namespace

Volume loadNrrd(const fs::path& path) {
    const std::string what = path.string();
    rejectNanSpacing(path);
    std::unique_ptr<Nrrd, NrrdDeleter> nrrd(nrrdNew());
    // Header first (skipData), so absurd sizes are refused before Teem allocates them; gzip data also
    // bounds what it can inflate to (the header file itself, or its detached data files).
    bool gzip = false;
    std::uint64_t compressed = 0;
    {
        std::unique_ptr<NrrdIoState, NrrdIoDeleter> nio(nrrdIoStateNew());
        nio->skipData = AIR_TRUE;
        if (nrrdLoad(nrrd.get(), path.c_str(), nio.get())) inputError(what + ": " + biffMessage());
        gzip = nio->encoding == nrrdEncodingGzip;
        std::error_code ec;
        if (nio->dataFNArr->len == 0) compressed = fs::file_size(path, ec);
        for (unsigned i = 0; i < nio->dataFNArr->len; ++i) {
            fs::path data(nio->dataFN[i]);
            if (data.is_relative()) data = path.parent_path() / data;
            std::uint64_t size = fs::file_size(data, ec);
            compressed += ec ? 0 : size;
        }
    }
    if (nrrd->dim != 3)
        inputError(what + ": only 3-dimensional NRRDs are supported (dimension " + std::to_string(nrrd->dim) +
                   ")");
    glm::uvec3 dims;
    glm::vec3 spacing(1.0f);
    for (int i = 0; i < 3; ++i) {
        std::size_t s = nrrd->axis[i].size;
        if (s == 0 || s > kMaxImageSide)
            inputError(what + ": size " + std::to_string(s) + " of axis " + std::to_string(i) +
                       " is outside 1.." + std::to_string(kMaxImageSide));
        dims[i] = std::uint32_t(s);
        double sp = nrrd->axis[i].spacing;
        if (nrrd->spaceDim > 0 && !std::isnan(nrrd->axis[i].spaceDirection[0])) {
            // Space directions: the voxel extent is the direction's length.
            double len = 0;
            for (unsigned k = 0; k < nrrd->spaceDim; ++k)
                len += nrrd->axis[i].spaceDirection[k] * nrrd->axis[i].spaceDirection[k];
            sp = std::sqrt(len);
        }
        if (std::isnan(sp)) sp = 1.0;
        spacing[i] = float(sp);
    }
    ScalarType type = nrrdScalar(nrrd->type, what);
    checkGeometry(what, dims, spacing, scalarBytes(type));
    if (gzip) checkInflation(what, std::uint64_t(dims.x) * dims.y * dims.z * scalarBytes(type), compressed);
    // Orientation from space directions (3-D spaces only), converted to LPS.
    glm::mat3 axes(1.0f);
    bool oriented = nrrd->spaceDim == 3 && !std::isnan(nrrd->axis[0].spaceDirection[0]);
    if (oriented) {
        bool ras = nrrd->space == nrrdSpaceRightAnteriorSuperior ||
                   nrrd->space == nrrdSpaceRightAnteriorSuperiorTime;
        for (int i = 0; i < 3; ++i) {
            glm::vec3 d(float(nrrd->axis[i].spaceDirection[0]), float(nrrd->axis[i].spaceDirection[1]),
                        float(nrrd->axis[i].spaceDirection[2]));
            if (ras) d.x = -d.x, d.y = -d.y;
            axes[i] = glm::normalize(d);
        }
    }
    nrrd.reset(nrrdNew());
    if (nrrdLoad(nrrd.get(), path.c_str(), nullptr)) inputError(what + ": " + biffMessage());
    std::size_t bytes = std::size_t(dims.x) * dims.y * dims.z * scalarBytes(type);
    if (nrrdElementNumber(nrrd.get()) * nrrdElementSize(nrrd.get()) < bytes)
        inputError(what + ": fewer voxels than its header says");
    // Teem has already converted to host byte order.
    Volume v = volumeFromScalars(path.filename().string(), dims, spacing, type, false,
                                 static_cast<const std::uint8_t*>(nrrd->data), bytes);
    v.oriented = oriented;
    v.axes = axes;
    if (oriented) { // the file's own space: directions (with their lengths) and origin, unconverted
        for (int i = 0; i < 3; ++i)
            for (int r = 0; r < 3; ++r)
                v.indexToPhysical[i][r] = nrrd->axis[i].spaceDirection[r];
        for (int r = 0; r < 3; ++r)
            v.indexToPhysical[3][r] = std::isnan(nrrd->spaceOrigin[r]) ? 0.0 : nrrd->spaceOrigin[r];
        const char* space = airEnumStr(nrrdSpace, nrrd->space);
        v.physicalFrame = nrrd->space != nrrdSpaceUnknown && space ? space : "NRRD space";
    }
    if (nrrd->content) v.modalityHint = "nrrd-content:" + std::string(nrrd->content).substr(0, 200);
    return v;
}

ScalarType niftiScalarType(int datatype, const std::string& what) {
    switch (datatype) {
    case NIFTI_TYPE_INT8:
        return ScalarType::I8;
    case NIFTI_TYPE_UINT8:
        return ScalarType::U8;
    case NIFTI_TYPE_INT16:
        return ScalarType::I16;
    case NIFTI_TYPE_UINT16:
        return ScalarType::U16;
    case NIFTI_TYPE_INT32:
        return ScalarType::I32;
    case NIFTI_TYPE_UINT32:
        return ScalarType::U32;
    case NIFTI_TYPE_FLOAT32:
        return ScalarType::F32;
    case NIFTI_TYPE_FLOAT64:
        return ScalarType::F64;
    default:
        inputError(what + ": unsupported NIfTI datatype " + std::to_string(datatype));
    }
}

Volume loadNifti(const fs::path& path) {
    const std::string what = path.string();
    nifti_set_debug_level(0);
    struct Free {
        void operator()(nifti_image* n) const { nifti_image_free(n); }
    };
    std::unique_ptr<nifti_image, Free> header(nifti_image_read(path.c_str(), 0));
    if (!header) inputError(what + ": not a readable NIfTI-1/2 file");
    if (header->ndim < 3 || header->nx < 1 || header->ny < 1 || header->nz < 1)
        inputError(what + ": a NIfTI volume needs 3 dimensions (ndim " + std::to_string(header->ndim) + ")");
    // More than one volume (4th to 7th dimension): a vector or tensor field (DTI eigenvectors, say) is
    // rendered as the magnitude over its components; time series are refused.
    // Each factor is bounded before it is multiplied: a header's nu of 3e18 made the 64-bit product
    // wrap to a small count (and the loader read past its buffer).
    std::int64_t components = 1;
    for (std::int64_t n : {std::int64_t(header->nt), std::int64_t(header->nu), std::int64_t(header->nv),
                           std::int64_t(header->nw)}) {
        if (n > 64)
            inputError(what + ": " + std::to_string(n) +
                       " volumes or components along one axis (at most 64)");
        components *= std::max<std::int64_t>(1, n);
        if (components > 64)
            inputError(what + ": " + std::to_string(components) + "+ components per voxel (at most 64)");
    }
    bool vector = header->nu > 1 || (header->nt > 1 && header->intent_code == NIFTI_INTENT_VECTOR) ||
                  (header->nt > 1 && header->nt <= 9);
    if (components > 1 && !vector)
        inputError(what + ": has " + std::to_string(components) +
                   " volumes; stereocast renders one scalar volume");
    if (components > 64) inputError(what + ": " + std::to_string(components) + " components per voxel");
    for (auto n : {header->nx, header->ny, header->nz})
        if (n > kMaxImageSide)
            inputError(what + ": dimension " + std::to_string(n) + " is outside 1.." +
                       std::to_string(kMaxImageSide));
    glm::uvec3 dims(std::uint32_t(header->nx), std::uint32_t(header->ny), std::uint32_t(header->nz));
    glm::vec3 spacing(float(std::abs(header->dx)), float(std::abs(header->dy)), float(std::abs(header->dz)));
    ScalarType type = niftiScalarType(header->datatype, what);
    checkGeometry(what, dims, spacing, scalarBytes(type) * std::size_t(components));
    if (isGzipFile(path))
        checkInflation(
            what, std::uint64_t(dims.x) * dims.y * dims.z * scalarBytes(type) * std::uint64_t(components),
            fs::file_size(path));
    std::unique_ptr<nifti_image, Free> image(nifti_image_read(path.c_str(), 1));
    if (!image || !image->data) inputError(what + ": truncated or corrupt NIfTI data");
    double slope = image->scl_slope, inter = image->scl_inter;
    if (slope == 0.0 || !std::isfinite(slope)) slope = 1.0, inter = 0.0; // NIfTI: 0 means unscaled
    std::size_t n = std::size_t(dims.x) * dims.y * dims.z, bytes = n * scalarBytes(type);
    // Orientation: sform, else qform (both RAS), converted to LPS.
    auto orient = [&](Volume v) {
        v.modalityHint = "nifti";
        const nifti_dmat44* m = image->sform_code > 0   ? &image->sto_xyz
                                : image->qform_code > 0 ? &image->qto_xyz
                                                        : nullptr;
        if (!m) return v;
        for (int i = 0; i < 3; ++i) {
            glm::vec3 d(-float(m->m[0][i]), -float(m->m[1][i]), float(m->m[2][i]));
            if (glm::length(d) > 0) v.axes[i] = glm::normalize(d);
        }
        v.oriented = true;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r)
                v.indexToPhysical[c][r] = m->m[r][c];
        v.physicalFrame = "RAS";
        return v;
    };
    // niftilib swaps to host byte order while reading.
    if (components == 1)
        return orient(volumeFromScalars(path.filename().string(), dims, spacing, type, false,
                                        static_cast<const std::uint8_t*>(image->data), bytes, slope, inter));
    std::vector<float> magnitude(n, 0.0f);
    for (std::int64_t c = 0; c < components; ++c) {
        Volume part = volumeFromScalars(
            "component", dims, spacing, type, false,
            static_cast<const std::uint8_t*>(image->data) + std::size_t(c) * bytes, bytes, slope, inter);
        double lo = part.valueMin, range = part.valueMax - part.valueMin;
        for (std::size_t i = 0; i < n; ++i) {
            double v =
                part.format == TexelFormat::R8 ? part.texels8[i] : lo + part.texels16[i] / 65535.0 * range;
            magnitude[i] += float(v * v);
        }
    }
    for (auto& m : magnitude)
        m = std::sqrt(m);
    return orient(volumeFromScalars(
        path.filename().string() + " (|" + std::to_string(components) + " components|)", dims, spacing,
        ScalarType::F32, false, reinterpret_cast<const std::uint8_t*>(magnitude.data()), n * 4));
}

namespace {

// GDCM reports problems (a file cut short inside its pixel data, say) only as warnings on a stream:
// capture them, so they become our errors instead of stderr noise.
struct GdcmTraceGuard {
    explicit GdcmTraceGuard(std::ostream& s) {
        gdcm::Trace::SetWarningStream(s);
        gdcm::Trace::SetErrorStream(s);
    }
    ~GdcmTraceGuard() {
        gdcm::Trace::SetWarningStream(std::cerr);
        gdcm::Trace::SetErrorStream(std::cerr);
    }
};

// The DICOM files of a folder holding one series (or the one file given).
std::vector<std::string> dicomFiles(const fs::path& input) {
    const std::string what = input.string();
    std::error_code ec;
    if (!fs::is_directory(input, ec)) return {input.string()};
    gdcm::Directory dir;
    dir.Load(input.string(), false);
    std::vector<std::string> files = dir.GetFilenames();
    if (files.empty()) inputError(what + ": an empty folder (no DICOM files)");
    if (files.size() > kMaxImageSide)
        inputError(what + ": " + std::to_string(files.size()) + " files; at most " +
                   std::to_string(kMaxImageSide) + " slices");
    gdcm::Scanner scanner;
    const gdcm::Tag seriesUid(0x0020, 0x000e);
    scanner.AddTag(seriesUid);
    if (!scanner.Scan(files)) inputError(what + ": cannot scan the folder's DICOM files");
    std::set<std::string> series;
    std::vector<std::string> dicom;
    for (const auto& f : files) {
        const char* uid = scanner.GetValue(f.c_str(), seriesUid);
        if (!scanner.IsKey(f.c_str())) continue; // not DICOM
        dicom.push_back(f);
        series.insert(uid ? uid : "(none)");
    }
    if (dicom.empty()) inputError(what + ": holds no DICOM files");
    if (series.size() > 1) {
        std::string list;
        for (const auto& s : series)
            list += "\n  " + s + " (" +
                    std::to_string(scanner.GetAllFilenamesFromTagToValue(seriesUid, s.c_str()).size()) +
                    " files)";
        inputError(what + ": holds " + std::to_string(series.size()) +
                   " series; pass a folder with one:" + list);
    }
    return dicom;
}

// Orders the slices along their normal; returns the uniform slice spacing (0 for a single file).
double sortSlices(std::vector<std::string>& files, const std::string& what) {
    if (files.size() < 2) return 0;
    gdcm::IPPSorter sorter;
    sorter.SetComputeZSpacing(true);
    sorter.SetZSpacingTolerance(1e-3);
    if (!sorter.Sort(files))
        inputError(what + ": the slices cannot be ordered along one normal with uniform spacing "
                          "(missing or inconsistent ImagePositionPatient/ImageOrientationPatient)");
    files = sorter.GetFilenames();
    double zSpacing = sorter.GetZSpacing();
    if (!(zSpacing > 0)) inputError(what + ": the slice positions are not uniformly spaced");
    return zSpacing;
}

ScalarType dicomScalarType(const gdcm::Image& img, const std::string& file) {
    if (img.GetPixelFormat().GetSamplesPerPixel() != 1)
        inputError(file + ": colour DICOM images are not supported");
    switch (img.GetPixelFormat().GetScalarType()) {
    case gdcm::PixelFormat::UINT8:
        return ScalarType::U8;
    case gdcm::PixelFormat::INT8:
        return ScalarType::I8;
    case gdcm::PixelFormat::UINT12:
    case gdcm::PixelFormat::UINT16:
        return ScalarType::U16;
    case gdcm::PixelFormat::INT12:
    case gdcm::PixelFormat::INT16:
        return ScalarType::I16;
    case gdcm::PixelFormat::UINT32:
        return ScalarType::U32;
    case gdcm::PixelFormat::INT32:
        return ScalarType::I32;
    case gdcm::PixelFormat::FLOAT32:
        return ScalarType::F32;
    case gdcm::PixelFormat::FLOAT64:
        return ScalarType::F64;
    default:
        inputError(file + ": unsupported DICOM pixel format");
    }
}

// The value bytes of a tag; nullptr when it is absent or empty.
const gdcm::ByteValue* tagBytes(const gdcm::DataSet& header, std::uint16_t g, std::uint16_t e) {
    const gdcm::Tag tag(g, e);
    if (!header.FindDataElement(tag) || header.GetDataElement(tag).IsEmpty()) return nullptr;
    return header.GetDataElement(tag).GetByteValue();
}

// A decimal string tag's first value ("c1\\c2"), when present and finite.
std::optional<double> numberTag(const gdcm::DataSet& header, std::uint16_t g, std::uint16_t e) {
    const gdcm::ByteValue* bv = tagBytes(header, g, e);
    if (!bv) return std::nullopt;
    double x = std::atof(std::string(bv->GetPointer(), bv->GetLength()).c_str());
    return std::isfinite(x) ? std::optional<double>(x) : std::nullopt;
}

// A string tag without its padding; empty when absent.
std::string stringTag(const gdcm::DataSet& header, std::uint16_t g, std::uint16_t e) {
    const gdcm::ByteValue* bv = tagBytes(header, g, e);
    if (!bv) return {};
    std::string s(bv->GetPointer(), std::min<std::size_t>(bv->GetLength(), 64));
    s = s.substr(0, s.find('\0')); // the value ends at its padding
    std::size_t first = s.find_first_not_of(' '), last = s.find_last_not_of(' ');
    return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

// What the first slice says about the whole volume.
struct DicomGeometry {
    glm::uvec3 dims{0};
    glm::vec3 spacing{1.0f};
    ScalarType type = ScalarType::U16;
    double slope = 1, intercept = 0;
    std::size_t sliceBytes = 0;
    glm::mat3 axes{1.0f};
    bool oriented = false;
    glm::dvec3 position{0.0}; // of the first slice's first voxel, patient LPS
    std::optional<glm::dvec2> window;
    std::string modalityHint; // Volume::modalityHint
};

DicomGeometry firstSlice(const gdcm::ImageReader& reader, std::size_t fileCount, double zSpacing,
                         const std::string& what) {
    const gdcm::Image& img = reader.GetImage();
    const gdcm::DataSet& header = reader.GetFile().GetDataSet();
    const unsigned* d = img.GetDimensions();
    glm::uvec3 fd(d[0], d[1], img.GetNumberOfDimensions() > 2 ? d[2] : 1);
    if (fileCount > 1 && fd.z != 1) inputError(what + ": a multi-frame file inside a series folder");
    DicomGeometry g;
    g.dims = glm::uvec3(fd.x, fd.y, fileCount > 1 ? std::uint32_t(fileCount) : fd.z);
    double z = fileCount > 1 ? zSpacing : img.GetSpacing(2);
    if (fileCount == 1 && fd.z == 1) // one slice: its thickness is its extent
        if (auto t = numberTag(header, 0x0018, 0x0050); t && *t > 0) z = *t;
    g.spacing = glm::vec3(float(img.GetSpacing(0)), float(img.GetSpacing(1)), float(z));
    const double* dc = img.GetDirectionCosines();
    glm::vec3 row{float(dc[0]), float(dc[1]), float(dc[2])}, col{float(dc[3]), float(dc[4]), float(dc[5])};
    if (glm::length(row) > 0.5f && glm::length(col) > 0.5f) {
        g.axes = glm::mat3(glm::normalize(row), glm::normalize(col), glm::normalize(glm::cross(row, col)));
        g.oriented = true;
        const double* o = img.GetOrigin();
        g.position = glm::dvec3(o[0], o[1], o[2]);
    }
    auto center = numberTag(header, 0x0028, 0x1050), width = numberTag(header, 0x0028, 0x1051);
    if (center && width && *width > 0) g.window = glm::dvec2(*center, *width);
    std::string modality = stringTag(header, 0x0008, 0x0060);
    if (modality == "CT" || modality == "MR")
        g.modalityHint = "dicom-tag:" + modality;
    else if (img.GetSlope() == 1.0 && img.GetIntercept() <= -1000.0 && img.GetIntercept() >= -1024.0)
        g.modalityHint = "dicom-rescale-hu:intercept " + std::to_string(int(img.GetIntercept()));
    g.type = dicomScalarType(img, what);
    g.slope = img.GetSlope();
    g.intercept = img.GetIntercept();
    g.sliceBytes = std::size_t(fd.x) * fd.y * fd.z * scalarBytes(g.type);
    return g;
}

} // namespace

Volume loadDicom(const fs::path& input, const LoadProgress& progress) {
    const std::string what = input.string();
    std::ostringstream gdcmLog;
    GdcmTraceGuard traceGuard(gdcmLog);
    std::vector<std::string> files = dicomFiles(input);
    double zSpacing = sortSlices(files, what);
    DicomGeometry g;
    std::vector<std::uint8_t> data;
    for (std::size_t k = 0; k < files.size(); ++k) {
        gdcm::ImageReader reader;
        reader.SetFileName(files[k].c_str());
        gdcmLog.str("");
        if (!reader.Read()) inputError(files[k] + ": not a readable DICOM image");
        if (gdcmLog.str().find("Incomplete Pixel Data") != std::string::npos)
            inputError(files[k] + ": truncated: its pixel data ends early");
        const gdcm::Image& img = reader.GetImage();
        if (k == 0) {
            g = firstSlice(reader, files.size(), zSpacing, files[k]);
            checkGeometry(what, g.dims, g.spacing, scalarBytes(g.type));
            data.resize(g.sliceBytes * (files.size() > 1 ? files.size() : 1));
        } else {
            const unsigned* d = img.GetDimensions();
            if (d[0] != g.dims.x || d[1] != g.dims.y || dicomScalarType(img, files[k]) != g.type ||
                img.GetSlope() != g.slope || img.GetIntercept() != g.intercept)
                inputError(files[k] + ": differs from the first slice in size, pixel format or rescale");
        }
        if (img.GetBufferLength() != g.sliceBytes)
            inputError(files[k] + ": pixel data has an unexpected length");
        if (!reader.GetFile().GetDataSet().FindDataElement(gdcm::Tag(0x7fe0, 0x0010)))
            inputError(files[k] + ": has no pixel data");
        if (!img.GetBuffer(reinterpret_cast<char*>(data.data() + k * g.sliceBytes)))
            inputError(files[k] + ": cannot decode pixel data");
        if (progress) progress(k + 1, files.size());
    }
    Volume v = volumeFromScalars(input.filename().string(), g.dims, g.spacing, g.type, false, data.data(),
                                 data.size(), g.slope, g.intercept);
    v.oriented = g.oriented;
    v.axes = g.axes;
    if (g.oriented) {
        for (int i = 0; i < 3; ++i)
            v.indexToPhysical[i] = glm::dvec4(glm::dvec3(g.axes[i]) * double(g.spacing[i]), 0.0);
        v.indexToPhysical[3] = glm::dvec4(g.position, 1.0);
        v.physicalFrame = "LPS";
    }
    v.window = g.window;
    v.modalityHint = g.modalityHint;
    return v;
}

} // namespace sc
