// Readers for the formats scanners and tools write. Each checks sizes before it allocates and ends
// bad input with an input error that names the file and the problem.
//   NRRD (.nrrd, .nhdr: raw/gzip, detached data, data file lists, space directions) - Teem's nrrd
//   NIfTI-1/2 (.nii, .nii.gz: scl_slope/inter, qform/sform)                        - niftilib
//   DICOM (a folder holding one series, single or multi-frame files)                 - GDCM
//   MetaImage (.mhd/.mha), VTK legacy STRUCTURED_POINTS (.vtk), VolVis SLC (.slc)   - here
#pragma once
#include "volume/volume.hpp"
#include <functional>

namespace sc {

enum class VolumeFormat { Raw, Nrrd, Nifti, Dicom, MetaImage, Vtk, Slc };
const char* volumeFormatName(VolumeFormat f);

// By content (magic numbers) first, then by extension; folders are DICOM series.
VolumeFormat detectVolumeFormat(const std::filesystem::path& path);

// Progress callback for long loads (done, total).
using LoadProgress = std::function<void(std::size_t, std::size_t)>;

Volume loadNrrd(const std::filesystem::path& path);
Volume loadNifti(const std::filesystem::path& path);
Volume loadDicom(const std::filesystem::path& pathOrFolder, const LoadProgress& progress = {});
// loadDicom in a child process (volume/isolated.cpp): a reader that aborts on bad bytes (GDCM's
// assertions) becomes an input error naming the file. loadVolume reads DICOM this way.
Volume loadDicomIsolated(const std::filesystem::path& pathOrFolder, const LoadProgress& progress = {});
Volume loadMetaImage(const std::filesystem::path& path);
Volume loadVtk(const std::filesystem::path& path);
Volume loadSlc(const std::filesystem::path& path);

// Voxels of any numeric type, with optional rescale, into a Volume (see volumeFromVoxels).
Volume volumeFromScalars(std::string name, glm::uvec3 dims, glm::vec3 spacing, ScalarType type,
                         bool swapBytes, const std::uint8_t* bytes, std::size_t size, double slope = 1.0,
                         double intercept = 0.0);

// Rejects zero, negative, NaN and absurd sizes before anything is allocated.
void checkGeometry(const std::string& what, glm::uvec3 dims, glm::vec3 spacing, std::size_t bytesPerVoxel);

// Deflate expands at most 1032:1, so `compressed` bytes of gzip data can hold at most that many
// times their size: a header declaring more is refused before anything is allocated (a 101-byte
// gzip NRRD declared 4 GiB and took 4 GB of memory before the refusal).
void checkInflation(const std::string& what, std::uint64_t declared, std::uint64_t compressed);
// True when the file starts with gzip's magic bytes.
bool isGzipFile(const std::filesystem::path& path);

} // namespace sc
