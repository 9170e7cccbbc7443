#include "image_write.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace tessera {

float linearToSrgb(float v) {
  v = std::min(std::max(v, 0.0f), 1.0f);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

float srgbToLinear(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

namespace {
// Every byte written and the file closed without error, or an exception
// naming the path: a full disk must not leave a short image that looks fine.
void writeBytes(const std::string& path, const char* data, size_t size, const char* kind) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error(path + ": cannot write " + kind + ": " + std::strerror(errno));
  const bool written = std::fwrite(data, 1, size, f) == size;
  const int error = errno;
  if (std::fclose(f) != 0 || !written)
    throw std::runtime_error(path + ": cannot write " + kind + ": " + std::strerror(written ? errno : error));
}

// OpenEXR writes through this into memory. Writing a file directly, it
// flushes its last bytes when the file object is destroyed and swallows an
// error there: on a nearly full disk a small image came out truncated with
// no error. In memory nothing can fail late, and the caller writes the bytes
// with its own checks.
class MemoryStream : public Imf::OStream {
 public:
  explicit MemoryStream(std::string& out) : Imf::OStream("memory"), out_(out) {}
  void write(const char c[], int n) override {
    if (at_ + size_t(n) > out_.size()) out_.resize(at_ + size_t(n));
    std::copy(c, c + n, out_.begin() + std::ptrdiff_t(at_));
    at_ += size_t(n);
  }
  uint64_t tellp() override { return at_; }
  void seekp(uint64_t pos) override { at_ = size_t(pos); }

 private:
  std::string& out_;
  size_t at_ = 0;
};

}  // namespace

std::string encodeExr(const ExrLayers& layers) {
  const size_t n = size_t(layers.width) * layers.height;
  if (layers.rgb.size() != n * 3) throw std::runtime_error("EXR layer size mismatch");
  std::string bytes;
  try {
    Imf::Header header(layers.width, layers.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const auto& [key, value] : layers.metadata) header.insert("tessera:" + key, Imf::StringAttribute(value));
    Imf::FrameBuffer fb;
    auto addChannel = [&](const char* name, const float* base, size_t stride) {
      header.channels().insert(name, Imf::Channel(Imf::FLOAT));
      fb.insert(name, Imf::Slice(Imf::FLOAT, (char*)base, sizeof(float) * stride, sizeof(float) * stride * layers.width));
    };
    const char* rgbNames[] = {"R", "G", "B"};
    const char* varNames[] = {"variance.R", "variance.G", "variance.B"};
    for (int c = 0; c < 3; ++c) addChannel(rgbNames[c], layers.rgb.data() + c, 3);
    if (!layers.variance.empty())
      for (int c = 0; c < 3; ++c) addChannel(varNames[c], layers.variance.data() + c, 3);
    if (!layers.sampleCount.empty()) addChannel("samples", layers.sampleCount.data(), 1);
    MemoryStream stream(bytes);
    {
      Imf::OutputFile file(stream, header);
      file.setFrameBuffer(fb);
      file.writePixels(layers.height);
    }  // the line offset table is written here
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("cannot encode EXR: ") + e.what());
  }
  return bytes;
}

void writeExr(const std::string& path, const ExrLayers& layers) {
  std::string bytes;
  try {
    bytes = encodeExr(layers);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  writeBytes(path, bytes.data(), bytes.size(), "EXR");
}

namespace {

std::vector<unsigned char> toSrgb8(int width, int height, const std::vector<float>& rgb, float exposure) {
  const float scale = std::exp2(exposure);
  std::vector<unsigned char> px(size_t(width) * height * 3);
  for (size_t i = 0; i < px.size(); ++i) {
    const float v = rgb[i] * scale;
    px[i] = (unsigned char)std::lround(255.0f * linearToSrgb(std::isfinite(v) ? v : 0.0f));
  }
  return px;
}

void pngToVector(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

}  // namespace

std::vector<unsigned char> encodePng(int width, int height, const std::vector<float>& rgb, float exposure) {
  const std::vector<unsigned char> px = toSrgb8(width, height, rgb, exposure);
  std::vector<unsigned char> bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error("cannot create a PNG encoder");
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("PNG encoding failed");
  }
  png_set_write_fn(png, &bytes, &pngToVector, nullptr);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_compression_level(png, 3);  // previews: fast beats small
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) png_write_row(png, px.data() + size_t(y) * width * 3);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

void writePng(const std::string& path, int width, int height, const std::vector<float>& rgb, float exposure) {
  const std::vector<unsigned char> bytes = encodePng(width, height, rgb, exposure);
  writeBytes(path, reinterpret_cast<const char*>(bytes.data()), bytes.size(), "PNG");
}

}  // namespace tessera
