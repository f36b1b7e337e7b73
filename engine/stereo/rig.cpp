#include "stereo/rig.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "io/config.hpp"
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

namespace sc::stereo {

namespace eq {
double pixelScale(double w, double h, double tanAlpha) {
    return w / (2.0 * h * tanAlpha);
}
double pixelRange(double d, double s) {
    return d * s;
}
double dInfinity(double e) {
    return e;
}
double dDepth(double e, double h, double z) {
    return e - e * h / z;
}
double dRadius(double e, double h, double r) {
    return e - e * h / (h + 2.0 * r);
}
double nearPlane(double e, double w, double tanAlpha, double r, double dp) {
    double d = 2.0 * r;
    return -r + std::sqrt(r * r + e * d * w / (2.0 * dp * tanAlpha));
}
std::uint64_t layerBytes(std::uint32_t w, std::uint32_t h, std::uint32_t layers) {
    return std::uint64_t(w) * h * layers * 8u;
}
} // namespace eq

namespace {

double positive(const nlohmann::json& j, const char* key, const std::string& source, double lo, double hi) {
    if (!j.contains(key) || !j[key].is_number()) inputError(source + ": missing number \"" + key + "\"");
    double v = j[key].get<double>();
    if (!std::isfinite(v) || v < lo || v > hi)
        inputError(source + ": \"" + key + "\" = " + std::to_string(v) + " is outside [" +
                   std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
}

// OpenVR/OpenXR style (y up: up > 0 > down) -> eye space (y down).
Tangents tangentsFromJson(const nlohmann::json& j, const std::string& source, const std::string& key) {
    if (!j.is_object()) inputError(source + ": \"" + key + "\" must be an object {left, right, up, down}");
    Tangents t;
    std::string s = source + " " + key;
    t.left = positive(j, "left", s, -20, 20);
    t.right = positive(j, "right", s, -20, 20);
    t.top = -positive(j, "up", s, -20, 20);
    t.bottom = -positive(j, "down", s, -20, 20);
    if (!(t.left < t.right)) inputError(s + ": left tangent must be below right");
    if (!(t.top < t.bottom)) inputError(s + ": down tangent must be below up");
    return t;
}

// OpenXR style: XrFovf angles in radians (left and down negative) -> eye space tangents.
Tangents anglesFromJson(const nlohmann::json& j, const std::string& source, const std::string& key) {
    if (!j.is_object())
        inputError(source + ": \"" + key + "\" must be an object {left, right, up, down} in radians");
    std::string s = source + " " + key;
    const double lim = 1.55; // just under 90 degrees
    nlohmann::json t = {{"left", std::tan(positive(j, "left", s, -lim, lim))},
                        {"right", std::tan(positive(j, "right", s, -lim, lim))},
                        {"up", std::tan(positive(j, "up", s, -lim, lim))},
                        {"down", std::tan(positive(j, "down", s, -lim, lim))}};
    return tangentsFromJson(t, source, key);
}

} // namespace

std::vector<std::string> hmdProfileNames() {
    return config::presetNames("hmd");
}

static HmdProfile hmdProfileFromParsed(const nlohmann::json& j, const std::string& source);

HmdProfile hmdProfileFromJson(const std::string& text, const std::string& source) {
    nlohmann::json j = config::parseObject(text, source, "HMD profile");
    return config::interpret(source, [&] { return hmdProfileFromParsed(j, source); });
}

static HmdProfile hmdProfileFromParsed(const nlohmann::json& j, const std::string& source) {
    HmdProfile p;
    p.name = j.value("name", source);
    p.description = j.value("description", "");
    p.width = std::uint32_t(positive(j, "width", source, 1, kMaxImageSide));
    p.height = std::uint32_t(positive(j, "height", source, 1, kMaxImageSide));
    p.refreshHz = j.contains("refresh_hz") ? positive(j, "refresh_hz", source, 1, 1000) : 90.0;
    p.eyeDistance = positive(j, "eye_distance_m", source, 1e-4, 10.0);
    if (j.contains("fov_deg")) {
        double fov = positive(j, "fov_deg", source, 1, 170);
        double t = std::tan(fov * M_PI / 360.0);
        double tv = t * double(p.height) / double(p.width); // square pixels
        p.eyes[0] = p.eyes[1] = Tangents{-t, t, -tv, tv};
    } else if (j.contains("left_eye")) {
        p.eyes[0] = tangentsFromJson(j["left_eye"], source, "left_eye");
        if (j.contains("right_eye")) {
            p.eyes[1] = tangentsFromJson(j["right_eye"], source, "right_eye");
        } else { // mirror image in x
            p.eyes[1] = p.eyes[0];
            p.eyes[1].left = -p.eyes[0].right;
            p.eyes[1].right = -p.eyes[0].left;
        }
    } else if (j.contains("left_eye_angles_rad")) {
        p.eyes[0] = anglesFromJson(j["left_eye_angles_rad"], source, "left_eye_angles_rad");
        if (j.contains("right_eye_angles_rad")) {
            p.eyes[1] = anglesFromJson(j["right_eye_angles_rad"], source, "right_eye_angles_rad");
        } else {
            p.eyes[1] = p.eyes[0];
            p.eyes[1].left = -p.eyes[0].right;
            p.eyes[1].right = -p.eyes[0].left;
        }
    } else {
        inputError(source +
                   ": needs \"fov_deg\", \"left_eye\" tangents (OpenVR) or \"left_eye_angles_rad\" (OpenXR)");
    }
    // The method needs one image plane: equal pixel pitch and the same rows in both eyes.
    const auto &a = p.eyes[0], &b = p.eyes[1];
    if (std::abs((a.right - a.left) - (b.right - b.left)) > 1e-9 || std::abs(a.top - b.top) > 1e-9 ||
        std::abs(a.bottom - b.bottom) > 1e-9)
        inputError(source +
                   ": both eyes need the same horizontal tangent span and the same vertical tangents "
                   "(coplanar image planes with parallel views)");
    return p;
}

HmdProfile loadHmdProfile(const std::string& nameOrPath) {
    return hmdProfileFromJson(config::loadText("hmd", nameOrPath, "HMD profile"), nameOrPath);
}

static double kOf(const HmdProfile& p) {
    return double(p.width) / (p.eyes[0].right - p.eyes[0].left);
}

double StereoRig::nearPlaneForLayers(const HmdProfile& p, double r, std::uint32_t layers) {
    if (layers < 2) inputError("the layer count must be at least 2");
    // eq. 9 with w / (2 tan a) replaced by k, which also covers off-axis frusta.
    double dp = double(layers) - 1.0;
    return -r + std::sqrt(r * r + 2.0 * r * p.eyeDistance * kOf(p) / dp);
}

double StereoRig::paperNearPlane(const HmdProfile& p, double r, std::uint32_t layers) {
    double tanAlpha = 0.5 * (p.eyes[0].right - p.eyes[0].left);
    return eq::nearPlane(p.eyeDistance, p.width, tanAlpha, r, double(layers) + 1.0);
}

StereoRig::StereoRig(HmdProfile profile, const RigOptions& o) : profile_(std::move(profile)) {
    if (o.width) profile_.width = *o.width;
    if (o.height) profile_.height = *o.height;
    if (profile_.width < 1 || profile_.width > kMaxImageSide || profile_.height < 1 ||
        profile_.height > kMaxImageSide)
        inputError("image size " + std::to_string(profile_.width) + "x" + std::to_string(profile_.height) +
                   " is outside 1.." + std::to_string(kMaxImageSide) + " per side");
    if (o.eyeDistance) {
        if (!(*o.eyeDistance > 0.0 && *o.eyeDistance < 10.0))
            inputError("eye distance must lie in (0, 10) m");
        profile_.eyeDistance = *o.eyeDistance;
    }
    if (!(o.radius > 0.0 && std::isfinite(o.radius))) inputError("--radius must be positive");
    r_ = o.radius;
    if (o.layers && (*o.layers < 2 || *o.layers > 2048)) inputError("--layers must lie in 2..2048");
    if (o.nearPlane) {
        if (!(*o.nearPlane > 0.0 && std::isfinite(*o.nearPlane))) inputError("--near must be positive");
        h_ = *o.nearPlane;
    } else {
        h_ = nearPlaneForLayers(profile_, r_, o.layers.value_or(kDefaultLayers));
    }
    distance_ = o.distance.value_or(h_ + r_);
    if (!(distance_ > 0.0 && std::isfinite(distance_))) inputError("--distance must be positive");
    if (distance_ + r_ <= h_)
        inputError("the volume lies entirely in front of the near plane (distance + radius <= h)");
    layersAuto_ = !o.layers.has_value();
    layers_ = o.layers.value_or(std::uint32_t(std::max(2, boundingWindow().count())));
}

double StereoRig::pixelsPerTangent() const {
    return kOf(profile_);
}
double StereoRig::principalShift() const {
    return profile_.eyes[1].left - profile_.eyes[0].left;
}
double StereoRig::shiftPixels(double z) const {
    return pixelsPerTangent() * (eyeDistance() / z + principalShift());
}

ReprojectionWindow StereoRig::window(double zNear, double zFar) const {
    ReprojectionWindow w;
    w.zNear = std::max(zNear, h_);
    w.zFar = std::max(zFar, w.zNear);
    // Right column of left column i at depth z: floor(i + 0.5 - shift(z)); shift falls with z.
    w.lo = int(std::floor(0.5 - shiftPixels(w.zNear)));
    w.hi = int(std::floor(0.5 - shiftPixels(w.zFar)));
    int W = int(width());
    w.castBegin = std::min(0, -w.hi);
    w.castEnd = std::max(W, W - w.lo);
    return w;
}

ReprojectionWindow StereoRig::boundingWindow() const {
    return window(distance_ - r_, distance_ + r_);
}

double StereoRig::pixelRange() const {
    auto w = boundingWindow();
    return pixelsPerTangent() * eyeDistance() * (1.0 / w.zNear - 1.0 / w.zFar);
}

std::string StereoRig::explain() const {
    std::ostringstream o;
    auto w = boundingWindow();
    double k = pixelsPerTangent(), e = eyeDistance();
    double tanAlpha = 0.5 * (tangents(0).right - tangents(0).left);
    o.setf(std::ios::fixed);
    o.precision(4);
    o << "stereo rig (" << profile_.name << ")\n"
      << "  per eye           " << width() << " x " << height() << " px\n"
      << "  left tangents     L " << tangents(0).left << "  R " << tangents(0).right << "  T "
      << tangents(0).top << "  B " << tangents(0).bottom << "\n"
      << "  right tangents    L " << tangents(1).left << "  R " << tangents(1).right << "\n"
      << "  eye distance e    " << e << " m\n"
      << "  near plane h      " << h_ << " m"
      << "\n"
      << "  volume            radius r " << r_ << " m, centre at depth " << distance_
      << " m (on the view axis)\n"
      << "  k = w/(tR - tL)   " << k << " px per unit tangent (symmetric: w / (2 tan a))\n"
      << "  c (off-axis)      " << principalShift() << " (tangent shift between the frusta; "
      << k * principalShift() << " px at infinity)\n"
      << "  eq. 4  s          " << eq::pixelScale(width(), h_, tanAlpha) << " px per m on the image plane\n"
      << "  eq. 6  d_inf      " << eq::dInfinity(e) << " m -> "
      << eq::dInfinity(e) * eq::pixelScale(width(), h_, tanAlpha) << " px\n"
      << "  eq. 8  d_r        " << eq::dRadius(e, h_, r_) << " m -> "
      << eq::pixelRange(eq::dRadius(e, h_, r_), eq::pixelScale(width(), h_, tanAlpha))
      << " px (sphere touching h)\n"
      << "  ray depths        " << w.zNear << " .. " << w.zFar << " m\n"
      << "  d^p (eq. 5, 7)    " << pixelRange() << " px: a ray can touch up to ceil(d^p) + 1 right pixels\n"
      << "  window            ray i feeds right columns i" << w.lo << " .. i" << w.hi << " (" << w.count()
      << " columns)\n"
      << "  layers L          " << layers_ << (layersAuto_ ? " (estimate)" : " (given)")
      << "; estimate for this h: " << w.count()
      << (layers_ < std::uint32_t(w.count()) ? "  -- BELOW: rays will overwrite each other" : "") << "\n"
      << "  h for L (ours)    " << nearPlaneForLayers(profile_, r_, layers_)
      << " m (eq. 9 with d^p = L - 1)\n"
      << "  h for L (paper)   " << paperNearPlane(profile_, r_, layers_) << " m (eq. 9 with d^p = L + 1)\n"
      << "  guard band        left columns " << w.castBegin << " .. " << w.castEnd - 1 << " are cast ("
      << (w.castEnd - int(width())) + (-w.castBegin) << " for the right eye only)\n"
      << "  layer memory      " << double(layerMemoryBytes()) / (1024.0 * 1024.0) << " MiB (" << width()
      << " x " << height() << " x " << layers_ << " x RGBA16F)\n";
    return o.str();
}

} // namespace sc::stereo
