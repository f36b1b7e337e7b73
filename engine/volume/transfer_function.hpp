// 1D transfer function: JSON control points -> a 256-entry RGBA table (half floats, as the GPU
// stores it). Opacity is per reference step (half the smallest voxel extent).
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sc {

struct TfPoint {
    float value; // position in the volume's normalised [0,1] domain
    glm::vec3 color;
    float alpha;
};

class TransferFunction {
  public:
    static constexpr std::uint32_t kTableSize = 256;

    // `source` names the file or preset in error messages.
    static TransferFunction fromJson(const std::string& text, const std::string& source);
    // A preset name (grayscale, ct-bone, ct-soft-tissue, mri, phantom) or a JSON file path.
    static TransferFunction load(const std::string& presetOrPath);
    static std::vector<std::string> presetNames();
    // Edited points (the preview's TF editor): sorted by value, every number in [0, 1].
    static TransferFunction fromPoints(std::string name, std::vector<TfPoint> points,
                                       std::optional<glm::dvec2> window);

    const std::string& name() const { return name_; }
    const std::vector<TfPoint>& points() const { return points_; }
    // A TF made for data units (HU for CT presets) names the window its [0,1] domain spans.
    const std::optional<glm::dvec2>& window() const { return window_; }
    // Table entries exactly as the GPU holds them (already rounded to half precision).
    const std::vector<glm::vec4>& table() const { return table_; }
    std::vector<std::uint16_t> halfTable() const;

  private:
    static TransferFunction fromParsed(const nlohmann::json& j, const std::string& source);
    void buildTable(); // points_ -> table_
    std::string name_;
    std::vector<TfPoint> points_;
    std::vector<glm::vec4> table_;
    std::optional<glm::dvec2> window_;
};

} // namespace sc
