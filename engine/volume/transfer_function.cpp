#include "volume/transfer_function.hpp"
#include "core/error.hpp"
#include "io/config.hpp"
#include <cmath>
#include <glm/gtc/packing.hpp>
#include <nlohmann/json.hpp>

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
    return config::presetNames("tf");
}

TransferFunction TransferFunction::load(const std::string& presetOrPath) {
    return fromJson(config::loadText("tf", presetOrPath, "transfer-function"), presetOrPath);
}

TransferFunction TransferFunction::fromJson(const std::string& text, const std::string& source) {
    nlohmann::json j = config::parseObject(text, source, "transfer function");
    return config::interpret(source, [&] { return fromParsed(j, source); });
}

TransferFunction TransferFunction::fromParsed(const nlohmann::json& j, const std::string& source) {
    if (!j.contains("points") || !j["points"].is_array())
        inputError(source + ": missing \"points\" (an array of {value, color, alpha})");
    TransferFunction tf;
    tf.name_ = j.value("name", source);
    if (j.contains("window")) {
        const auto& w = j["window"];
        if (!w.is_object() || !w.contains("level") || !w.contains("width") || !w["level"].is_number() ||
            !w["width"].is_number() || !(w["width"].get<double>() > 0) ||
            !std::isfinite(w["width"].get<double>()) || !std::isfinite(w["level"].get<double>()))
            inputError(source + ": \"window\" must be {\"level\": number, \"width\": positive number}");
        tf.window_ = glm::dvec2(w["level"].get<double>(), w["width"].get<double>());
    }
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
        for (int c = 0; c < 3; ++c)
            tp.color[c] = number(p["color"][c], source, where + ".color");
        tp.alpha = number(p["alpha"], source, where + ".alpha");
        if (!tf.points_.empty() && tp.value < tf.points_.back().value)
            inputError(source + ": " + where +
                       ".value is smaller than the previous point's (points must be sorted)");
        tf.points_.push_back(tp);
    }
    tf.buildTable();
    return tf;
}

TransferFunction TransferFunction::fromPoints(std::string name, std::vector<TfPoint> points,
                                              std::optional<glm::dvec2> window) {
    if (points.size() < 2 || points.size() > 4096)
        inputError(name + ": a transfer function needs 2 to 4096 control points");
    for (std::size_t i = 0; i < points.size(); ++i) {
        const TfPoint& p = points[i];
        bool finite = std::isfinite(p.value) && std::isfinite(p.alpha) && std::isfinite(p.color.r) &&
                      std::isfinite(p.color.g) && std::isfinite(p.color.b);
        auto inUnit = [](float v) { return v >= 0.0f && v <= 1.0f; };
        if (!finite || !inUnit(p.value) || !inUnit(p.alpha) || !inUnit(p.color.r) || !inUnit(p.color.g) ||
            !inUnit(p.color.b))
            inputError(name + ": point " + std::to_string(i) + " lies outside [0, 1]");
        if (i > 0 && p.value < points[i - 1].value)
            inputError(name + ": point " + std::to_string(i) + " is left of the previous one");
    }
    if (window && !(window->y > 0.0 && std::isfinite(window->x) && std::isfinite(window->y)))
        inputError(name + ": the window needs a finite level and a positive width");
    TransferFunction tf;
    tf.name_ = std::move(name);
    tf.points_ = std::move(points);
    tf.window_ = window;
    tf.buildTable();
    return tf;
}

void TransferFunction::buildTable() {
    // Piecewise linear between points, constant beyond the ends; sampled at texel centres so that a
    // linear texture fetch at value v reproduces the curve.
    table_.resize(kTableSize);
    for (std::uint32_t i = 0; i < kTableSize; ++i) {
        float x = (float(i) + 0.5f) / float(kTableSize);
        glm::vec4 c;
        const auto& P = points_;
        if (x <= P.front().value) {
            c = glm::vec4(P.front().color, P.front().alpha);
        } else if (x >= P.back().value) {
            c = glm::vec4(P.back().color, P.back().alpha);
        } else {
            std::size_t k = 1;
            while (P[k].value < x)
                ++k;
            float span = P[k].value - P[k - 1].value;
            float w = span > 0.0f ? (x - P[k - 1].value) / span : 1.0f;
            c = glm::mix(glm::vec4(P[k - 1].color, P[k - 1].alpha), glm::vec4(P[k].color, P[k].alpha), w);
        }
        table_[i] = glm::unpackHalf4x16(glm::packHalf4x16(c));
    }
    // Opacity 0 gives exactly 0 (transparent entries stay transparent: skipping relies on it), and
    // any other half opacity a gives a nonzero half: |log2(1 - a)| > a >= 2^-24, the smallest half.
    gpuTable_.resize(kTableSize);
    for (std::uint32_t i = 0; i < kTableSize; ++i) {
        float a = table_[i].a;
        float log2T = a >= 1.0f ? kOpaqueLog2Transmittance : std::log2(1.0f - a);
        gpuTable_[i] = glm::unpackHalf4x16(glm::packHalf4x16(glm::vec4(glm::vec3(table_[i]), log2T)));
    }
    clearRange_ = findClearRange();
}

glm::vec2 TransferFunction::findClearRange() const {
    const int n = int(table_.size());
    // A lookup at u blends entries floor(u n - 0.5) and the next: from u = (first + 1.5) / n on,
    // both lie at first + 1 or above, and up to u = (last - 1.5) / n at last - 1 or below.
    auto rangeOf = [n](int first, int last) {
        return glm::vec2(first == 0 ? -kUnbounded : (float(first) + 1.5f) / float(n),
                         last == n - 1 ? kUnbounded : (float(last) - 1.5f) / float(n));
    };
    // Of the transparent runs, the one whose range covers most of [-1, 2]: a window maps values past
    // the table's ends (a CT's air far below a bone window), which the open ends cover.
    glm::vec2 best(1.0f, 0.0f);
    float bestWidth = -1.0f;
    for (int i = 0; i < n;) {
        if (table_[std::size_t(i)].a > 0.0f) {
            ++i;
            continue;
        }
        int last = i;
        while (last + 1 < n && !(table_[std::size_t(last + 1)].a > 0.0f))
            ++last;
        glm::vec2 r = rangeOf(i, last);
        float width = std::min(r.y, 2.0f) - std::max(r.x, -1.0f);
        if (r.x <= r.y && width > bestWidth) {
            best = r;
            bestWidth = width;
        }
        i = last + 1;
    }
    return best;
}

std::vector<std::uint16_t> TransferFunction::halfTable() const {
    std::vector<std::uint16_t> out;
    out.reserve(table_.size() * 4);
    for (const auto& c : gpuTable_)
        for (int k = 0; k < 4; ++k)
            out.push_back(glm::packHalf1x16(c[k]));
    return out;
}

} // namespace sc
