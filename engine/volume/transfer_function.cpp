#include "volume/transfer_function.hpp"
#include "core/error.hpp"
#include "io/embedded.hpp"
#include <cmath>
#include <fstream>
#include <glm/gtc/packing.hpp>
#include <nlohmann/json.hpp>
#include <sstream>

namespace sc {
namespace {

float number(const nlohmann::json& j, const std::string& source, const std::string& where) {
    if (!j.is_number()) inputError(source + ": " + where + " must be a number");
    double v = j.get<double>();
    if (!std::isfinite(v) || v < 0.0 || v > 1.0) inputError(source + ": " + where + " must lie in [0, 1]");
    return float(v);
}

} // namespace

std::vector<std::string> TransferFunction::presetNames() {
    std::vector<std::string> names;
    for (const auto& f : embedded::configFiles()) {
        std::string p = f.path;
        if (p.rfind("tf/", 0) == 0 && p.size() > 8) names.push_back(p.substr(3, p.size() - 3 - 5));
    }
    return names;
}

TransferFunction TransferFunction::load(const std::string& presetOrPath) {
    if (const auto* f = embedded::findConfig("tf/" + presetOrPath + ".json")) return fromJson(f->text, presetOrPath);
    std::filesystem::path path(presetOrPath);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        std::string names;
        for (const auto& n : presetNames()) names += (names.empty() ? "" : ", ") + n;
        inputError(presetOrPath + ": neither a transfer-function file nor a preset (presets: " + names + ")");
    }
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    if (!in.good() && !in.eof()) inputError(presetOrPath + ": cannot read");
    return fromJson(ss.str(), presetOrPath);
}

TransferFunction TransferFunction::fromJson(const std::string& text, const std::string& source) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        inputError(source + ": not valid JSON (" + e.what() + ")");
    }
    if (!j.is_object()) inputError(source + ": a transfer function must be a JSON object");
    if (!j.contains("points") || !j["points"].is_array())
        inputError(source + ": missing \"points\" (an array of {value, color, alpha})");
    TransferFunction tf;
    tf.name_ = j.value("name", source);
    const auto& pts = j["points"];
    if (pts.size() < 2) inputError(source + ": needs at least 2 control points");
    if (pts.size() > 4096) inputError(source + ": more than 4096 control points");
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const auto& p = pts[i];
        std::string where = "points[" + std::to_string(i) + "]";
        if (!p.is_object() || !p.contains("value") || !p.contains("color") || !p.contains("alpha"))
            inputError(source + ": " + where + " needs \"value\", \"color\" and \"alpha\"");
        if (!p["color"].is_array() || p["color"].size() != 3)
            inputError(source + ": " + where + ".color must be [r, g, b]");
        TfPoint tp;
        tp.value = number(p["value"], source, where + ".value");
        for (int c = 0; c < 3; ++c) tp.color[c] = number(p["color"][c], source, where + ".color");
        tp.alpha = number(p["alpha"], source, where + ".alpha");
        if (!tf.points_.empty() && tp.value < tf.points_.back().value)
            inputError(source + ": " + where + ".value is smaller than the previous point's (points must be sorted)");
        tf.points_.push_back(tp);
    }
    // Piecewise linear between points, constant beyond the ends; sampled at texel centres so that a
    // linear texture fetch at value v reproduces the curve.
    tf.table_.resize(kTableSize);
    for (std::uint32_t i = 0; i < kTableSize; ++i) {
        float x = (float(i) + 0.5f) / float(kTableSize);
        glm::vec4 c;
        const auto& P = tf.points_;
        if (x <= P.front().value) {
            c = glm::vec4(P.front().color, P.front().alpha);
        } else if (x >= P.back().value) {
            c = glm::vec4(P.back().color, P.back().alpha);
        } else {
            std::size_t k = 1;
            while (P[k].value < x) ++k;
            float span = P[k].value - P[k - 1].value;
            float w = span > 0.0f ? (x - P[k - 1].value) / span : 1.0f;
            c = glm::mix(glm::vec4(P[k - 1].color, P[k - 1].alpha), glm::vec4(P[k].color, P[k].alpha), w);
        }
        tf.table_[i] = glm::unpackHalf4x16(glm::packHalf4x16(c));
    }
    return tf;
}

std::vector<std::uint16_t> TransferFunction::halfTable() const {
    std::vector<std::uint16_t> out;
    out.reserve(table_.size() * 4);
    for (const auto& c : table_)
        for (int k = 0; k < 4; ++k) out.push_back(glm::packHalf1x16(c[k]));
    return out;
}

} // namespace sc
