#include "render/clipping.hpp"
#include "core/error.hpp"
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat3x3.hpp>

namespace sc::render {
namespace {

std::vector<double> parseNumbers(const std::string& text, std::size_t count, const char* option,
                                 const char* form) {
    std::vector<double> values;
    const char* p = text.c_str();
    for (std::size_t n = 0; n < count; ++n) {
        char* end = nullptr;
        double v = std::strtod(p, &end);
        if (end == p) break;
        values.push_back(v);
        p = end;
        if (n + 1 < count) {
            if (*p != ',') break;
            ++p;
        }
    }
    if (values.size() != count || *p != '\0')
        inputError(std::string(option) + " '" + text + "' is not of the form " + form);
    for (double v : values)
        if (!std::isfinite(v))
            inputError(std::string(option) + " '" + text + "': every number must be finite");
    return values;
}

} // namespace

ClipBox parseClipBox(const std::string& text) {
    auto v = parseNumbers(text, 6, "--clip-box", "X0,Y0,Z0,X1,Y1,Z1");
    ClipBox box{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    for (int a = 0; a < 3; ++a)
        if (!(box.lo[a] < box.hi[a]))
            inputError("--clip-box '" + text + "': each lower corner coordinate must be below the upper one");
    return box;
}

glm::dvec4 parseClipPlane(const std::string& text) {
    auto v = parseNumbers(text, 4, "--clip-plane", "A,B,C,D (keeps A x + B y + C z + D >= 0)");
    glm::dvec4 plane(v[0], v[1], v[2], v[3]);
    if (!(glm::length(glm::dvec3(plane)) > 1e-12))
        inputError("--clip-plane '" + text + "': the normal (A, B, C) must not be zero");
    return plane;
}

void validateClip(const ClipOptions& clip) {
    if (clip.planes.size() > kMaxClipPlanes)
        inputError(std::to_string(clip.planes.size()) + " clip planes given; at most " +
                   std::to_string(kMaxClipPlanes) + " (--clip-plane)");
}

std::vector<glm::vec4> clipPlanesInTexture(const Volume& volume, const ClipOptions& clip) {
    validateClip(clip);
    std::vector<glm::vec4> out;
    if (!clip.enabled) return out;
    std::vector<glm::dvec4> physical;
    if (clip.box)
        for (int a = 0; a < 3; ++a) {
            glm::dvec4 lo(0.0), hi(0.0);
            lo[a] = 1.0, lo.w = -clip.box->lo[a]; // x_a >= lo
            hi[a] = -1.0, hi.w = clip.box->hi[a]; // x_a <= hi
            physical.push_back(lo);
            physical.push_back(hi);
        }
    physical.insert(physical.end(), clip.planes.begin(), clip.planes.end());
    // n . (M u + t) + d = (M^T n) . u + (n . t + d) for texture position u.
    glm::dmat4 m = textureToPhysical(volume);
    glm::dmat3 linear(m);
    glm::dvec3 t(m[3]);
    for (const auto& p : physical) {
        glm::dvec3 n(p);
        glm::dvec3 nt = glm::transpose(linear) * n;
        double len = glm::length(nt);
        if (!(len > 0.0) || !std::isfinite(len))
            inputError("a clip plane cannot be mapped into the volume (its frame is degenerate)");
        out.emplace_back(glm::vec3(nt / len), float((glm::dot(n, t) + p.w) / len));
    }
    return out;
}

glm::dvec4 movedPlane(glm::dvec4 plane, double offset, glm::dvec2 tiltDeg) {
    glm::dvec3 n = glm::normalize(glm::dvec3(plane));
    double d = plane.w / glm::length(glm::dvec3(plane)) - offset;
    glm::dvec3 point = -d * n; // a point of the moved plane
    // Two axes perpendicular to n, for the tilt.
    glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    glm::dvec3 u = glm::normalize(glm::cross(n, helper)), w = glm::cross(n, u);
    glm::dmat4 tilt = glm::rotate(glm::dmat4(1.0), glm::radians(tiltDeg.x), w);
    tilt = glm::rotate(tilt, glm::radians(tiltDeg.y), u);
    glm::dvec3 tilted = glm::normalize(glm::dvec3(tilt * glm::dvec4(n, 0.0)));
    return glm::dvec4(tilted, -glm::dot(tilted, point));
}

} // namespace sc::render
