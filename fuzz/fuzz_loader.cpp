// libFuzzer target for one volume parser (chosen at build time by STEREOCAST_FUZZ_FORMAT). Parsers
// read files, so each input is written to a private temporary file first. Any sc::Error is the
// expected outcome for bad input; a crash, a sanitizer report, a hang or an allocation beyond
// libFuzzer's -rss_limit_mb is a finding.
#include "core/error.hpp"
#include "mesh/mesh.hpp"
#include "stereo/rig.hpp"
#include "volume/formats.hpp"
#include "volume/transfer_function.hpp"
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

const std::filesystem::path& scratch() {
    static const std::filesystem::path p =
        std::filesystem::temp_directory_path() /
        ("stereocast-fuzz-" + std::to_string(::getpid()) + STEREOCAST_FUZZ_SUFFIX);
    return p;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    {
        std::ofstream f(scratch(), std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    }
    try {
        [[maybe_unused]] const auto& p = scratch();
#if STEREOCAST_FUZZ_FORMAT == 0
        sc::loadNrrd(p);
#elif STEREOCAST_FUZZ_FORMAT == 1
        sc::loadNifti(p);
#elif STEREOCAST_FUZZ_FORMAT == 2
        // In process, so that libFuzzer sees GDCM's coverage; the product reads through a child
        // process (loadDicomIsolated), where GDCM's own assertions end as input errors.
        sc::loadDicom(p);
#elif STEREOCAST_FUZZ_FORMAT == 3
        sc::loadMetaImage(p);
#elif STEREOCAST_FUZZ_FORMAT == 4
        sc::loadVtk(p);
#elif STEREOCAST_FUZZ_FORMAT == 5
        sc::loadSlc(p);
#elif STEREOCAST_FUZZ_FORMAT == 6
        sc::loadRaw(p, {.dims = {16, 16, 8}, .type = sc::ScalarType::U8});
#elif STEREOCAST_FUZZ_FORMAT == 7
        sc::TransferFunction::fromJson(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
#elif STEREOCAST_FUZZ_FORMAT == 8
        sc::stereo::StereoRig(
            sc::stereo::hmdProfileFromJson(std::string(reinterpret_cast<const char*>(data), size), "fuzz"),
            {});
#elif STEREOCAST_FUZZ_FORMAT == 9
        sc::mesh::loadGltf(p);
#endif
    } catch (const sc::Error&) {
    }
    return 0;
}
