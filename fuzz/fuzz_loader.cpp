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
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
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

#if STEREOCAST_FUZZ_FORMAT == 2
// GDCM allocates what a file declares. The product reads DICOM in a child whose address space is
// capped (volume/isolated.cpp), so there such an allocation throws std::bad_alloc and ends as an
// input error. Under ASan a failed throwing `new` is a fatal report instead, and in fork mode each
// one restarts the job (5-27 executions a second before). Replacing the global new with one that
// refuses what the child's cap would refuse keeps the fuzzer on the product's path.
namespace {
constexpr std::size_t kLargestAllocation = std::size_t(512) << 20;
void* cappedAlloc(std::size_t n) {
    void* p = n <= kLargestAllocation ? std::malloc(n ? n : 1) : nullptr;
    if (!p) throw std::bad_alloc();
    return p;
}
} // namespace
void* operator new(std::size_t n) {
    return cappedAlloc(n);
}
void* operator new[](std::size_t n) {
    return cappedAlloc(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    return n <= kLargestAllocation ? std::malloc(n ? n : 1) : nullptr;
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
    return n <= kLargestAllocation ? std::malloc(n ? n : 1) : nullptr;
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete[](void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
    std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
    std::free(p);
}
#endif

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
#if STEREOCAST_FUZZ_FORMAT == 2
    } catch (const std::bad_alloc&) { // the product's capped child reports these as input errors
#endif
    }
    return 0;
}
