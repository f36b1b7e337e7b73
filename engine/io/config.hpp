// Config files (transfer functions, HMD profiles, benchmark sweeps): a preset embedded at build time
// under config/FOLDER/NAME.json, or a JSON file the user names.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sc::config {

// Names of the presets in config/FOLDER/ ("tf", "hmd", "bench").
std::vector<std::string> presetNames(const std::string& folder);

// The text of preset FOLDER/NAME.json, else of the file NAME; an input error naming `kind` and the
// presets otherwise.
std::string loadText(const std::string& folder, const std::string& nameOrPath, const std::string& kind);

// Parses `text` as a JSON object; input errors name `source` and `kind`.
nlohmann::json parseObject(const std::string& text, const std::string& source, const std::string& kind);

[[noreturn]] void throwInputError(const std::string& message);

// Runs `read` (which interprets a parsed config) and turns the JSON library's exceptions (a field of
// the wrong type, a number out of range) into input errors naming `source`.
template <class F> auto interpret(const std::string& source, F&& read) -> decltype(read()) {
    try {
        return read();
    } catch (const nlohmann::json::exception& e) {
        throwInputError(source + ": " + e.what());
    }
}

} // namespace sc::config
