// The stereo rig of the paper (§2.2, §3.3): two eyes on one image plane with parallel view directions,
// offset by the eye distance e along x, and the layer estimation of eq. 4-9. Pure math: no device.
//
// Eye space: metres, x right, y down, z forward. The head sits between the eyes; the left eye is at
// x = -e/2, the right at x = +e/2. A left-eye point at depth z shows up in the right image shifted left
// by shift(z) = k (e / z + c) pixels, k = width / (tan_right - tan_left) pixels per unit tangent and
// c = tan_left(right eye) - tan_left(left eye) the principal-point shift of off-axis frusta.
#pragma once
#include <array>
#include <cstdint>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sc::stereo {

// Frustum tangents of one eye in eye space (y down): left < right, top < bottom.
struct Tangents {
    double left = -1.0, right = 1.0, top = -1.0, bottom = 1.0;
};

struct HmdProfile {
    std::string name;
    std::string description;
    std::uint32_t width = 0, height = 0; // per eye
    double refreshHz = 90.0;
    double eyeDistance = 0.065;   // metres
    std::array<Tangents, 2> eyes; // 0 left, 1 right
};

HmdProfile hmdProfileFromJson(const std::string& text, const std::string& source);
// A built-in profile name (vive, paper) or a JSON file path.
HmdProfile loadHmdProfile(const std::string& nameOrPath);
std::vector<std::string> hmdProfileNames();

// The paper's equations, as printed (symmetric frustum of half-angle alpha).
namespace eq {
double pixelScale(double w, double h, double tanAlpha);                     // (4) s = w / (2 h tan a)
double pixelRange(double d, double s);                                      // (5) d^p = d s
double dInfinity(double e);                                                 // (6) d = e
double dDepth(double e, double h, double z);                                // (7) d = e - e h / z
double dRadius(double e, double h, double r);                               // (8) d = e - e h / (h + 2r)
double nearPlane(double e, double w, double tanAlpha, double r, double dp); // (9), object size d = 2r
std::uint64_t layerBytes(std::uint32_t w, std::uint32_t h, std::uint32_t layers); // RGBA16F: 8 B/texel
} // namespace eq

// Which right columns a left ray can reach, for rays between depths zNear and zFar.
struct ReprojectionWindow {
    int lo = 0, hi = 0;             // ray i reaches right columns [i + lo, i + hi]
    int castBegin = 0, castEnd = 0; // left columns to cast so every right column is fed (guard bands)
    double zNear = 0, zFar = 0;
    int count() const { return hi - lo + 1; } // layers needed for overlap-free writes
};

struct RigOptions {
    std::optional<std::uint32_t> width, height; // override the profile's per-eye size (FOV kept)
    std::optional<double> eyeDistance;
    std::optional<double> nearPlane;     // h; default: eq. 9 for the layer count
    std::optional<double> distance;      // volume centre depth; default h + r (sphere touches the near plane)
    double radius = 1.0;                 // bounding radius r the volume is scaled to
    std::optional<std::uint32_t> layers; // L; default: the estimate for h
};

class StereoRig {
  public:
    static constexpr std::uint32_t kDefaultLayers = 32;

    StereoRig(HmdProfile profile, const RigOptions& options);

    const HmdProfile& profile() const { return profile_; }
    std::uint32_t width() const { return profile_.width; }
    std::uint32_t height() const { return profile_.height; }
    const Tangents& tangents(int eye) const { return profile_.eyes[eye]; }
    double eyeDistance() const { return profile_.eyeDistance; }
    double nearPlane() const { return h_; }
    double radius() const { return r_; }
    double distance() const { return distance_; }
    std::uint32_t layers() const { return layers_; }
    bool layersFromEstimate() const { return layersAuto_; }
    glm::dvec3 eyePosition(int eye) const {
        return {eye == 0 ? -0.5 * eyeDistance() : 0.5 * eyeDistance(), 0, 0};
    }

    double pixelsPerTangent() const;    // k
    double principalShift() const;      // c
    double shiftPixels(double z) const; // k (e / z + c)

    ReprojectionWindow window(double zNear, double zFar) const;
    ReprojectionWindow boundingWindow() const; // rays within the bounding sphere, starting at h
    std::uint32_t estimatedLayers() const { return std::uint32_t(boundingWindow().count()); }
    double pixelRange() const; // d^p for the bounding sphere (eq. 5 with eq. 7/8)
    std::uint64_t layerMemoryBytes() const { return eq::layerBytes(width(), height(), layers_); }

    // Near plane for L layers with the sphere touching it: eq. 9 with d^p = L - 1 (overlap-free for
    // any sub-pixel phase), generalised to off-axis frusta through k.
    static double nearPlaneForLayers(const HmdProfile& p, double radius, std::uint32_t layers);
    // The paper's reading of eq. 9, d^p = L + 1 (reproduces its h = 0.435 m for 768^2, L = 32).
    static double paperNearPlane(const HmdProfile& p, double radius, std::uint32_t layers);

    std::string explain() const;

  private:
    HmdProfile profile_;
    double h_ = 0, r_ = 1, distance_ = 0;
    std::uint32_t layers_ = kDefaultLayers;
    bool layersAuto_ = true;
};

} // namespace sc::stereo
