#include "volume/modality.hpp"
#include "core/names.hpp"
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <vector>

namespace sc {
namespace {

// Lower-case words of a name: letters and digits, split at everything else, at a lower-to-upper
// change and before the last capital of a run that a lower-case letter follows
// (HeadMRVolume -> head, mr, volume).
std::vector<std::string> words(const std::string& text) {
    std::vector<std::string> out;
    std::string cur;
    auto at = [&](std::size_t i) { return i < text.size() ? static_cast<unsigned char>(text[i]) : 0; };
    for (std::size_t i = 0; i < text.size(); ++i) {
        unsigned char c = at(i), prev = i ? at(i - 1) : 0;
        bool alnum = std::isalnum(c) != 0;
        bool camel =
            std::isupper(c) && (std::islower(prev) || (std::isupper(prev) && std::islower(at(i + 1))));
        if ((!alnum || camel) && !cur.empty()) out.push_back(cur), cur.clear();
        if (alnum) cur += char(std::tolower(c));
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
}

// The MR sequence word of `text`, if any.
std::optional<std::string> mrWord(const std::string& text) {
    static const std::array<const char*, 11> kWords = {"mr",  "mri", "flair", "t1",  "t2",    "t1w",
                                                       "t2w", "dwi", "bold",  "pdw", "mprage"};
    for (const auto& w : words(text))
        for (const char* k : kWords)
            if (w == k) return w;
    return std::nullopt;
}

bool hintIs(const Volume& v, const std::string& prefix) {
    return v.modalityHint.rfind(prefix, 0) == 0;
}

std::string hintValue(const Volume& v) {
    auto colon = v.modalityHint.find(':');
    return colon == std::string::npos ? std::string() : v.modalityHint.substr(colon + 1);
}

std::string number(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", x);
    return buf;
}

} // namespace

const char* modalityName(Modality m) {
    static constexpr Named<Modality> kNames[] = {
        {Modality::Unknown, "unknown"}, {Modality::CT, "CT"}, {Modality::MR, "MR"}};
    return nameOf(kNames, m);
}

ModalityGuess detectModality(const Volume& v) {
    if (hintIs(v, "dicom-tag:")) {
        std::string tag = hintValue(v);
        Modality m = tag == "CT" ? Modality::CT : tag == "MR" ? Modality::MR : Modality::Unknown;
        if (m != Modality::Unknown) return {m, "DICOM Modality (0008,0060) is " + tag};
        // Other modalities (OT, SC: secondary captures of a CT, say) fall through to the values.
    }
    if (hintIs(v, "dicom-rescale-hu"))
        return {Modality::CT, "DICOM rescale to Hounsfield units (" + hintValue(v) + ")"};
    if (hintIs(v, "metaimage:")) {
        std::string tag = hintValue(v);
        Modality m = tag == "MET_MOD_CT"   ? Modality::CT
                     : tag == "MET_MOD_MR" ? Modality::MR
                                           : Modality::Unknown;
        if (m != Modality::Unknown) return {m, "MetaImage Modality is " + tag};
    }
    // Air near -1000 HU and bone above +300 HU: a range no MR or unsigned CT export has.
    if (v.valueMin <= -900.0 && v.valueMin >= -3100.0 && v.valueMax >= 300.0 && v.valueMax <= 32767.0)
        return {Modality::CT, "values " + number(v.valueMin) + ".." + number(v.valueMax) +
                                  " span CT's Hounsfield range (air near -1000 HU)"};
    if (hintIs(v, "nifti")) return {Modality::MR, "a NIfTI file (neuroimaging) whose values are not CT's"};
    if (hintIs(v, "nrrd-content:"))
        if (auto w = mrWord(hintValue(v))) return {Modality::MR, "the NRRD content field names " + *w};
    if (auto w = mrWord(v.name)) return {Modality::MR, "the file name names " + *w};
    return {Modality::Unknown, "nothing in the file says CT or MR"};
}

std::optional<glm::dvec2> quantileWindow(const Volume& v, double lo, double hi) {
    // A histogram of the texels in 4096 bins: the quantiles to 1/4096 of the range.
    constexpr std::size_t kBins = 4096;
    std::vector<std::uint64_t> hist(kBins, 0);
    std::size_t n = v.voxelCount();
    for (std::size_t i = 0; i < n; ++i) {
        double t = v.format == TexelFormat::R8 ? v.texels8[i] / 255.0 : v.texels16[i] / 65535.0;
        hist[std::min(kBins - 1, std::size_t(t * double(kBins)))]++;
    }
    std::uint64_t above = n - hist[0];
    if (above < 64) return std::nullopt;
    auto quantile = [&](double q) {
        std::uint64_t want = std::uint64_t(q * double(above)), seen = 0;
        for (std::size_t b = 1; b < kBins; ++b)
            if ((seen += hist[b]) > want) return (double(b) + 0.5) / double(kBins);
        return 1.0;
    };
    double range = v.valueMax - v.valueMin;
    double a = v.valueMin + quantile(lo) * range, b = v.valueMin + quantile(hi) * range;
    if (!(b > a)) return std::nullopt;
    return glm::dvec2(0.5 * (a + b), b - a);
}

} // namespace sc
