#include "render/frame_setup.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/packing.hpp>

namespace sc::render {

double volumeScale(const Volume& volume, double radius) {
    glm::dvec3 extent = glm::dvec3(volume.extent());
    return radius / (0.5 * glm::length(extent));
}

// Radius in metres of a framed content's bounding sphere at the rig's default distance D = h + r
// (the preview's zoom moves the rig, not this): the front face of the cube inscribed in it, half
// side a = radius / sqrt(3) at depth D - a, reaches kContentViewShare of the narrowest half field of
// view of either eye, a / (D - a) = share * tan(alpha); and it stays inside the rig's sphere (the
// re-projection window and L assume every sample lies there).
double contentRadius(const stereo::StereoRig& rig) {
    double tangent = 1e9;
    for (int eye = 0; eye < 2; ++eye) {
        const auto& t = rig.tangents(eye);
        tangent = std::min({tangent, -t.left, t.right, -t.top, t.bottom});
    }
    // A frustum that does not contain the view axis (a custom profile) has no such cube: the rig's.
    if (!(tangent > 0.0)) return rig.radius();
    double distance = rig.nearPlane() + rig.radius(), k = kContentViewShare * tangent;
    return std::min(rig.radius(), std::sqrt(3.0) * distance * k / (1.0 + k));
}

namespace {

// The surface pass's transforms: physical frame -> texture -> head -> each eye, and each eye's
// projection, which puts pixel (i, j)'s centre where the ray caster's ray (i, j) goes (frame.h):
// x_ndc = (2 x / z - (l + r)) / (r - l), y likewise with top and bottom (y down), and depth in [0, 1]
// over [n, f].
void meshView(FrameSetup& f, const stereo::StereoRig& rig, const Volume& volume,
              const glm::dmat4& textureToHead, const FrameOptions& o) {
    glm::dmat4 physicalToTexture = glm::inverse(textureToPhysical(volume));
    double n = 0.25 * rig.nearPlane(), far = 16.0 * (rig.distance() + rig.radius());
    for (int eye = 0; eye < 2; ++eye) {
        glm::dmat4 headToEye = glm::translate(glm::dmat4(1.0), -rig.eyePosition(eye));
        glm::dmat4 physicalToEye = headToEye * textureToHead * physicalToTexture;
        const auto& t = rig.tangents(eye);
        glm::dmat4 eyeToClip(0.0);
        eyeToClip[0][0] = 2.0 / (t.right - t.left);
        eyeToClip[2][0] = -(t.left + t.right) / (t.right - t.left);
        eyeToClip[1][1] = 2.0 / (t.bottom - t.top);
        eyeToClip[2][1] = -(t.top + t.bottom) / (t.bottom - t.top);
        eyeToClip[2][2] = far / (far - n);
        eyeToClip[3][2] = -far * n / (far - n);
        eyeToClip[2][3] = 1.0;
        f.mesh.physicalToEye[eye] = glm::mat4(physicalToEye);
        f.mesh.physicalToClip[eye] = glm::mat4(eyeToClip * physicalToEye);
    }
    f.mesh.physicalToTexture = glm::mat4(physicalToTexture);
    if (o.clip.meshes && o.clip.any()) {
        auto planes = clipPlanesInTexture(volume, o.clip);
        for (std::size_t c = 0; c < planes.size(); ++c)
            f.mesh.clipPlanes[c] = planes[c];
        f.mesh.clip = glm::ivec4(int(planes.size()), 0, 0, 0);
    }
}

// The background exact in float16: the eye images' texels outside the box are cleared to it
// (renderer) and the others stored by shaders, and Vulkan leaves each conversion's rounding open.
glm::vec3 exactInHalf(glm::vec3 v) {
    return glm::unpackHalf(glm::packHalf(v));
}

// Corner c (its bits: x, y, z) of the sampled box, in texture space.
glm::dvec4 boxCorner(glm::dvec3 lo, glm::dvec3 hi, int c) {
    return glm::dvec4(lo + glm::dvec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * (hi - lo), 1.0);
}

// FrameSetup::eyeRects. A convex box wholly in front of the eye projects into the hull of its
// corners' projections, and a ray meets it only inside that hull. A left sample re-projects into the
// right pixel whose column holds its projection, on its own row (ray.glsl); the hybrid composite also
// reads the neighbours' columns: the margin of two pixels covers them and the rounding.
glm::ivec4 eyeRect(const stereo::StereoRig& rig, const glm::dmat4& textureToHead, glm::dvec3 boxLo,
                   glm::dvec3 boxHi, bool surfaces, int eye) {
    int width = int(rig.width()), height = int(rig.height());
    // Columns past the sides stay (the left eye's guard-band rays), within a bound that keeps them
    // integers: the image of any ray that can meet the box, and all of it where the hull is not.
    const int side = 1 << 24;
    glm::ivec4 whole(-side, 0, side, height);
    if (surfaces) return whole;
    const auto& t = rig.tangents(eye);
    glm::dvec2 lo(1e30), hi(-1e30);
    for (int c = 0; c < 8; ++c) {
        glm::dvec3 q = glm::dvec3(textureToHead * boxCorner(boxLo, boxHi, c)) - rig.eyePosition(eye);
        if (!(q.z > 0.5 * rig.nearPlane())) return whole;
        glm::dvec2 px((q.x / q.z - t.left) / (t.right - t.left) * double(width),
                      (q.y / q.z - t.top) / (t.bottom - t.top) * double(height));
        lo = glm::min(lo, px);
        hi = glm::max(hi, px);
    }
    auto column = [&](double v) { return int(std::clamp(v, -double(side), double(side))); };
    auto row = [&](double v) { return int(std::clamp(v, 0.0, double(height))); };
    glm::ivec4 r(column(std::floor(lo.x) - 2.0), row(std::floor(lo.y) - 2.0), column(std::ceil(hi.x) + 2.0),
                 row(std::ceil(hi.y) + 2.0));
    return r.x < r.z && r.y < r.w ? r : glm::ivec4(0);
}

} // namespace

FrameSetup makeFrame(const stereo::StereoRig& rig, const Volume& volume, const FrameOptions& o) {
    if (!(o.stepFactor > 0.0 && o.stepFactor <= 64.0)) inputError("step factor must lie in (0, 64]");
    if (!std::isfinite(o.angleDeg) || !std::isfinite(o.pitchDeg))
        inputError("the volume's angle must be a finite number of degrees (--angle)");
    for (int c = 0; c < 3; ++c)
        if (!(o.background[c] >= 0.0f && o.background[c] <= 1.0f))
            inputError("background colour components must lie in [0, 1] (--background)");
    if (!(o.terminationOpacity > 0.0 && o.terminationOpacity <= 1.0))
        inputError("termination opacity must lie in (0, 1]");
    FrameSetup f;
    glm::dvec3 extent = glm::dvec3(volume.extent());
    glm::dvec3 boxLo(0.0), boxHi(1.0);
    if (o.content) {
        boxLo = glm::clamp(glm::dvec3(o.content->lo), 0.0, 1.0);
        boxHi = glm::clamp(glm::dvec3(o.content->hi), 0.0, 1.0);
        if (!glm::all(glm::lessThan(boxLo, boxHi)))
            throw Error(ErrorKind::Internal, "makeFrame: an empty content box");
    }
    double scale = o.content ? contentRadius(rig) / (0.5 * glm::length((boxHi - boxLo) * extent))
                             : volumeScale(volume, rig.radius());
    glm::dmat4 m(1.0);
    m = glm::translate(m, glm::dvec3(0.0, 0.0, rig.distance()));
    m = glm::rotate(m, glm::radians(o.pitchDeg), glm::dvec3(1.0, 0.0, 0.0));
    m = glm::rotate(m, glm::radians(o.angleDeg), glm::dvec3(0.0, 1.0, 0.0));
    m = glm::scale(m, glm::dvec3(scale));
    if (volume.oriented) {
        // LPS patient space -> eye space (x right, y down, z forward): the patient faces the viewer,
        // left on the viewer's right (radiological convention), superior up.
        const glm::dmat3 lpsToView(1, 0, 0, 0, 0, 1, 0, -1, 0); // columns: images of L, P, S
        m = m * glm::dmat4(lpsToView * glm::dmat3(volume.axes));
    }
    m = glm::translate(m, -0.5 * (boxLo + boxHi) * extent); // the sampled box's centre on the view axis
    m = glm::scale(m, extent);
    f.textureToHead = m;
    glm::dmat4 headToTexture = glm::inverse(m);

    auto& u = f.uniforms;
    for (int eye = 0; eye < 2; ++eye) {
        glm::dmat4 eyeToHead = glm::translate(glm::dmat4(1.0), rig.eyePosition(eye));
        u.eyes[eye].eyeToTexture = glm::mat4(headToTexture * eyeToHead);
        const auto& t = rig.tangents(eye);
        u.eyes[eye].tangents = glm::vec4(float(t.left), float(t.right), float(t.top), float(t.bottom));
    }
    f.stepMetres = 0.5 * double(volume.smallestVoxel()) * scale * o.stepFactor;
    u.background = glm::vec4(exactInHalf(o.background), 1.0f);
    u.classifyMap = glm::vec4(1.0f, 0.0f, 0.0f, 0.0f);
    if (o.window) {
        double level = (*o.window)[0], width = (*o.window)[1];
        if (!(width > 0) || !std::isfinite(width) || !std::isfinite(level))
            inputError("window width must be positive and the level finite");
        double range = volume.valueMax - volume.valueMin, lo = level - 0.5 * width;
        u.classifyMap = glm::vec4(float(range / width), float((volume.valueMin - lo) / width), 0.0f, 0.0f);
    }
    u.classifyMap.z = float(volume.dims.z); // shaders/volume.glsl: the packed volume's z coordinate
    u.march = glm::vec4(float(rig.nearPlane()), float(f.stepMetres), float(o.terminationOpacity),
                        float(o.stepFactor));

    meshView(f, rig, volume, m, o);
    u.surfaces = glm::ivec4(o.surfaces ? 1 : 0, 0, 0, 0);
    u.boxMin = glm::vec4(glm::vec3(boxLo), 0.0f);
    u.boxMax = glm::vec4(glm::vec3(boxHi), 0.0f);
    auto planes = clipPlanesInTexture(volume, o.clip);
    static_assert(SC_MAX_CLIP_PLANES == 2 * 3 + kMaxClipPlanes);
    for (std::size_t c = 0; c < planes.size(); ++c)
        u.clipPlanes[c] = planes[c];

    // Depth range of this pose: the rotated sampled box's corners (always inside the bounding sphere).
    double zMin = 1e30, zMax = -1e30;
    for (int c = 0; c < 8; ++c) {
        double z = (m * boxCorner(boxLo, boxHi, c)).z;
        zMin = std::min(zMin, z);
        zMax = std::max(zMax, z);
    }
    auto bound = rig.boundingWindow();
    f.window = rig.window(std::max(zMin, bound.zNear), std::min(zMax, bound.zFar));
    double k = rig.pixelsPerTangent();
    u.reproject = glm::vec4(float(k * rig.eyeDistance()), float(k * rig.principalShift()), 0.0f, 0.0f);
    u.size = glm::ivec4(int(rig.width()), int(rig.height()), int(rig.layers()), int(planes.size()));
    u.window = glm::ivec4(f.window.lo, f.window.hi, f.window.castBegin, f.window.castEnd);
    f.shading = makeShading(o.shading, f.textureToHead, f.stepMetres, volume);
    f.variant = castVariant(o.shading, o.skipEmpty);
    // The steepest ray: the frustum's corner, widened by the guard band (re-projection window).
    double longest = 1.0;
    for (int eye = 0; eye < 2; ++eye) {
        const auto& t = rig.tangents(eye);
        double perColumn = (t.right - t.left) / double(rig.width());
        double guard = perColumn * double(f.window.hi - f.window.lo + 1);
        double tx = std::max(std::abs(t.left), std::abs(t.right)) + guard;
        double ty = std::max(std::abs(t.top), std::abs(t.bottom));
        longest = std::max(longest, std::sqrt(1.0 + tx * tx + ty * ty));
    }
    for (int eye = 0; eye < 2; ++eye)
        f.eyeRects[eye] = eyeRect(rig, m, boxLo, boxHi, o.surfaces, eye);
    double depth = std::max(0.0, zMax - std::max(zMin, rig.nearPlane()));
    // Plus the clip-plane loop of each ray's set-up, which llvmpipe's loop budget counts too.
    f.maxSamplesPerRay =
        std::uint32_t(std::min(1e9, std::ceil(depth * longest / f.stepMetres) + 2.0 + double(planes.size())));
    return f;
}

} // namespace sc::render
