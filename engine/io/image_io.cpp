#include "io/image_io.hpp"
#include "core/error.hpp"
#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfRgbaFile.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

namespace sc::io {
namespace {

std::vector<Imf::Rgba> toRgba(const ImageRGBA& image) {
    std::vector<Imf::Rgba> px(image.pixels.size());
    for (std::size_t i = 0; i < px.size(); ++i) {
        const auto& p = image.pixels[i];
        px[i] = Imf::Rgba(p.r, p.g, p.b, p.a);
    }
    return px;
}

// EXR files are encoded in memory and staged like any other output: OpenEXR's file destructors write
// the offset table and close the stream inside catch (...), so a write error at the end of a file
// (full disk) would pass silently.
class MemoryStream : public Imf::OStream {
  public:
    MemoryStream() : Imf::OStream("memory") {}
    void write(const char c[], int n) override {
        if (pos_ + std::size_t(n) > bytes_.size()) bytes_.resize(pos_ + std::size_t(n));
        std::copy(c, c + n, bytes_.begin() + std::ptrdiff_t(pos_));
        pos_ += std::size_t(n);
    }
    std::uint64_t tellp() override { return pos_; }
    void seekp(std::uint64_t pos) override { pos_ = std::size_t(pos); }
    const std::string& bytes() const { return bytes_; }

  private:
    std::string bytes_;
    std::size_t pos_ = 0;
};

} // namespace

void writeMultiPart(Imf::OStream& stream, const std::filesystem::path& path,
                    const std::vector<ImageRGBA>& images);

std::string encodePng(const ImageRGBA& image) {
    std::vector<unsigned char> rgb(image.pixels.size() * 3);
    for (std::size_t i = 0; i < image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c)
            rgb[3 * i + c] =
                static_cast<unsigned char>(std::lround(std::clamp(image.pixels[i][c], 0.0f, 1.0f) * 255.0f));
    std::string out;
    auto append = [](void* context, void* data, int size) {
        static_cast<std::string*>(context)->append(static_cast<const char*>(data), std::size_t(size));
    };
    if (!stbi_write_png_to_func(append, &out, int(image.width), int(image.height), 3, rgb.data(),
                                int(image.width) * 3))
        throw Error(ErrorKind::Internal, "stb_image_write could not encode a PNG");
    return out;
}

void addPng(OutputBatch& batch, const std::filesystem::path& path, const ImageRGBA& image) {
    batch.add(path, encodePng(image));
}

void addExr(OutputBatch& batch, const std::filesystem::path& path, const ImageRGBA& image) {
    MemoryStream stream;
    try {
        auto px = toRgba(image);
        Imf::RgbaOutputFile out(stream, Imf::Header(int(image.width), int(image.height)), Imf::WRITE_RGBA);
        out.setFrameBuffer(px.data(), 1, image.width);
        out.writePixels(int(image.height));
    } catch (const std::exception& e) {
        writeFailed(path, e.what());
    }
    batch.add(path, stream.bytes()); // the file object is gone: its offset table is in the stream
}

void writePng(const std::filesystem::path& path, const ImageRGBA& image) {
    writeFileAtomically(path, encodePng(image));
}

void addMultiPartExr(OutputBatch& batch, const std::filesystem::path& path,
                     const std::vector<ImageRGBA>& images) {
    if (images.empty()) return;
    MemoryStream stream;
    writeMultiPart(stream, path, images);
    batch.add(path, stream.bytes());
}

void writeMultiPart(Imf::OStream& stream, const std::filesystem::path& path,
                    const std::vector<ImageRGBA>& images) {
    try {
        std::vector<Imf::Header> headers;
        for (std::size_t i = 0; i < images.size(); ++i) {
            Imf::Header h(int(images[i].width), int(images[i].height));
            char name[32];
            std::snprintf(name, sizeof name, "layer%02zu", i);
            h.setName(name);
            h.setType(Imf::SCANLINEIMAGE);
            for (const char* c : {"R", "G", "B", "A"})
                h.channels().insert(c, Imf::Channel(Imf::HALF));
            headers.push_back(h);
        }
        Imf::MultiPartOutputFile file(stream, headers.data(), int(headers.size()));
        for (std::size_t i = 0; i < images.size(); ++i) {
            auto px = toRgba(images[i]);
            Imf::OutputPart part(file, int(i));
            Imf::FrameBuffer fb;
            std::size_t stride = sizeof(Imf::Rgba);
            char* base = reinterpret_cast<char*>(px.data());
            fb.insert("R",
                      Imf::Slice(Imf::HALF, base + offsetof(Imf::Rgba, r), stride, stride * images[i].width));
            fb.insert("G",
                      Imf::Slice(Imf::HALF, base + offsetof(Imf::Rgba, g), stride, stride * images[i].width));
            fb.insert("B",
                      Imf::Slice(Imf::HALF, base + offsetof(Imf::Rgba, b), stride, stride * images[i].width));
            fb.insert("A",
                      Imf::Slice(Imf::HALF, base + offsetof(Imf::Rgba, a), stride, stride * images[i].width));
            part.setFrameBuffer(fb);
            part.writePixels(int(images[i].height));
        }
    } catch (const std::exception& e) {
        writeFailed(path, e.what());
    }
}

ImageRGBA sideBySide(const ImageRGBA& left, const ImageRGBA& right) {
    ImageRGBA out(left.width + right.width, std::max(left.height, right.height));
    for (std::uint32_t y = 0; y < left.height; ++y)
        for (std::uint32_t x = 0; x < left.width; ++x)
            out.at(x, y) = left.at(x, y);
    for (std::uint32_t y = 0; y < right.height; ++y)
        for (std::uint32_t x = 0; x < right.width; ++x)
            out.at(left.width + x, y) = right.at(x, y);
    return out;
}

ImageRGBA readPng(const std::filesystem::path& path) {
    int w = 0, h = 0, n = 0;
    unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 3);
    if (!data) inputError(path.string() + ": cannot read PNG (" + stbi_failure_reason() + ")");
    ImageRGBA img{std::uint32_t(w), std::uint32_t(h)};
    for (std::size_t i = 0; i < img.pixels.size(); ++i)
        img.pixels[i] =
            glm::vec4(data[3 * i] / 255.0f, data[3 * i + 1] / 255.0f, data[3 * i + 2] / 255.0f, 1.0f);
    stbi_image_free(data);
    return img;
}

} // namespace sc::io
