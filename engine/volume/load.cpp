#include "volume/load.hpp"
#include "core/error.hpp"
#include "volume/formats.hpp"

namespace sc {

Volume loadVolume(const VolumeSource& s) {
    if (isBuiltinVolume(s.spec)) return makeBuiltinVolume(s.spec, s.builtinSize);
    std::filesystem::path path(s.spec);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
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
        return loadDicom(path, s.progress);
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
