#include "io/config.hpp"
#include "core/error.hpp"
#include "io/embedded.hpp"
#include <filesystem>
#include <fstream>
#include <sstream>

namespace sc::config {

void throwInputError(const std::string& message) {
    inputError(message);
}

std::vector<std::string> presetNames(const std::string& folder) {
    std::vector<std::string> names;
    std::string prefix = folder + "/", suffix = ".json";
    for (const auto& f : embedded::configFiles()) {
        std::string p = f.path;
        if (p.rfind(prefix, 0) == 0 && p.size() > prefix.size() + suffix.size())
            names.push_back(p.substr(prefix.size(), p.size() - prefix.size() - suffix.size()));
    }
    return names;
}

std::string loadText(const std::string& folder, const std::string& nameOrPath, const std::string& kind) {
    if (const auto* f = embedded::findConfig(folder + "/" + nameOrPath + ".json")) return f->text;
    std::error_code ec;
    std::ifstream in;
    if (std::filesystem::is_regular_file(nameOrPath, ec)) in.open(nameOrPath);
    if (!in.is_open() || !in) {
        std::string names;
        for (const auto& n : presetNames(folder))
            names += (names.empty() ? "" : ", ") + n;
        inputError(nameOrPath + ": neither a " + kind + " file nor a preset (presets: " + names + ")");
    }
    std::stringstream ss;
    ss << in.rdbuf();
    if (in.bad()) inputError(nameOrPath + ": cannot read");
    return ss.str();
}

nlohmann::json parseObject(const std::string& text, const std::string& source, const std::string& kind) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) { // parse_error, and out_of_range for huge numbers
        inputError(source + ": not valid JSON (" + e.what() + ")");
    }
    if (!j.is_object()) inputError(source + ": a " + kind + " must be a JSON object");
    return j;
}

} // namespace sc::config
