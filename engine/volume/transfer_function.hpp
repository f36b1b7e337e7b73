// 1D transfer function: JSON control points -> a 256-entry RGBA table (half floats). Opacity is per
// reference step (half the smallest voxel extent). The GPU holds each entry's opacity as its log2
// transmittance, so that a sample's opacity correction for its step is one exp2 (docs/method.md,
// "Segments").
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
    // Colour and opacity per entry, rounded to half precision.
    const std::vector<glm::vec4>& table() const { return table_; }
    // The entries exactly as the GPU holds them: table()'s colour, and in alpha log2(1 - opacity),
    // rounded to half precision; an opaque entry holds kOpaqueLog2Transmittance.
    const std::vector<glm::vec4>& gpuTable() const { return gpuTable_; }
    std::vector<std::uint16_t> halfTable() const; // gpuTable() packed
    // The TF coordinates [x, y] at which the linearly filtered table is exactly transparent: a run of
    // transparent entries, less one entry at each end inside the table (a filter whose weights are
    // rounded still blends only entries of the run), and open (+-kUnbounded) at an end of the table,
    // which the sampler clamps to; of the runs, the one whose range covers most of [-1, 2]. x > y
    // when no entry is transparent.
    glm::vec2 clearRange() const { return clearRange_; }
    static constexpr float kUnbounded = 1e30f;
    // log2 transmittance per reference step of opacity 1: finite, so that the texture filter never
    // meets an infinity (0 * inf), and small enough that a step of 1/1000 reference steps still
    // reaches opacity 1 - 2^-65.
    static constexpr float kOpaqueLog2Transmittance = -65504.0f; // the largest half magnitude

  private:
    static TransferFunction fromParsed(const nlohmann::json& j, const std::string& source);
    void buildTable(); // points_ -> table_, gpuTable_, clearRange_
    glm::vec2 findClearRange() const;
    std::string name_;
    std::vector<TfPoint> points_;
    std::vector<glm::vec4> table_, gpuTable_;
    glm::vec2 clearRange_{1.0f, 0.0f};
    std::optional<glm::dvec2> window_;
};

} // namespace sc
