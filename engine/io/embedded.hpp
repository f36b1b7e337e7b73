// Text files embedded into the binaries at build time (config/: transfer functions, HMD profiles,
// benchmark sweeps), so the apps work from any directory.
#pragma once
#include <span>
#include <string_view>

namespace sc::embedded {

struct EmbeddedFile {
    const char* path; // relative to config/, e.g. "tf/ct-bone.json"
    const char* text;
};

std::span<const EmbeddedFile> configFiles();

inline const EmbeddedFile* findConfig(std::string_view path) {
    for (const auto& f : configFiles())
        if (path == f.path) return &f;
    return nullptr;
}

} // namespace sc::embedded
