#include "volume/load.hpp"
#include "core/error.hpp"
#include "volume/formats.hpp"

namespace sc {

Volume loadVolume(const VolumeSource& s) {
    if (isBuiltinVolume(s.spec)) return makeBuiltinVolume(s.spec, s.builtinSize);
    std::filesystem::path path(s.spec);
    std::error_code ec;
    auto status = std::filesystem::status(path, ec);
    // A symlink loop or an unreadable folder is not "no such file": say what the system says.
    if (ec && ec != std::errc::no_such_file_or_directory)
        inputError(s.spec + ": cannot be opened (" + ec.message() + ")");
    // FIFOs, sockets and devices are refused by type: opening a FIFO blocks until a writer comes,
    // and a device (/dev/zero) has no size to check a header against.
    using T = std::filesystem::file_type;
    if (status.type() == T::fifo || status.type() == T::socket || status.type() == T::character ||
        status.type() == T::block)
        inputError(s.spec + ": not a regular file or folder (" +
                   (status.type() == T::fifo     ? "a FIFO"
                    : status.type() == T::socket ? "a socket"
                                                 : "a device") +
                   "); pass a volume file or a DICOM folder");
    if (!std::filesystem::exists(status)) {
        std::string names;
        for (const auto& n : builtinVolumeNames())
            names += (names.empty() ? "" : ", ") + n;
        inputError(s.spec + ": no such file, and not a built-in volume (" + names + ")");
    }
    switch (detectVolumeFormat(path)) {
    case VolumeFormat::Nrrd:
        return loadNrrd(path);
    case VolumeFormat::Nifti:
        return loadNifti(path);
    case VolumeFormat::Dicom:
        return loadDicomIsolated(path, s.progress);
    case VolumeFormat::MetaImage:
        return loadMetaImage(path);
    case VolumeFormat::Vtk:
        return loadVtk(path);
    case VolumeFormat::Slc:
        return loadSlc(path);
    case VolumeFormat::Raw:
        break;
    }
    RawDesc desc;
    bool named = rawDescFromName(path, desc);
    if (s.dims) desc.dims = parseDims(*s.dims, s.spec);
    if (s.type) desc.type = parseScalarType(*s.type);
    if (s.spacing) desc.spacing = *s.spacing;
    if (!s.dims && !named)
        inputError(s.spec +
                   ": not a known format (NRRD, NIfTI, DICOM, MetaImage, VTK, SLC) and a raw volume without "
                   "dimensions: pass --dims XxYxZ and --type u8|u16|i16|f32");
    return loadRaw(path, desc);
}

} // namespace sc
