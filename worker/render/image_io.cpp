#include "image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "errors.h"

namespace tessera {

namespace {

FloatImage readFrom(OIIO::ImageInput& in, const std::string& source) {
  const OIIO::ImageSpec& spec = in.spec();
  const int64_t pixels = int64_t(spec.width) * spec.height;
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw InputError(source, "image has no pixels");
  if (pixels > (int64_t(1) << 28) || spec.depth > 1)
    throw InputError(source, "image too large (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) + ")");
  FloatImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = spec.nchannels;
  img.pixels.resize(size_t(pixels) * spec.nchannels);
  if (!in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data())) {
    std::string err = in.geterror();
    throw InputError(source, "cannot decode image: " + (err.empty() ? std::string("truncated or corrupt") : err));
  }
  return img;
}

}  // namespace

FloatImage readImageFile(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    std::string err = OIIO::geterror();
    throw InputError(path, "cannot open image: " + (err.empty() ? std::string("unknown format") : err));
  }
  return readFrom(*in, path);
}

FloatImage readImageMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint,
                           const std::string& source) {
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  auto in = OIIO::ImageInput::open(nameHint, nullptr, &reader);
  if (!in) {
    std::string err = OIIO::geterror();
    throw InputError(source, "cannot open image: " + (err.empty() ? std::string("unknown format") : err));
  }
  return readFrom(*in, source);
}

bool isEightBitFormat(const std::string& nameHint) {
  std::string ext = OIIO::Filesystem::extension(nameHint);
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

float linearToSrgb(float v) {
  v = std::min(std::max(v, 0.0f), 1.0f);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

float srgbToLinear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

void writeExr(const std::string& path, const ExrLayers& layers) {
  std::vector<std::string> names = {"R", "G", "B"};
  if (!layers.variance.empty()) names.insert(names.end(), {"variance.R", "variance.G", "variance.B"});
  if (!layers.sampleCount.empty()) names.push_back("samples");
  const int nch = int(names.size());
  OIIO::ImageSpec spec(layers.width, layers.height, nch, OIIO::TypeDesc::FLOAT);
  spec.channelnames = names;
  spec.attribute("compression", "zip");
  for (const auto& [key, value] : layers.metadata) spec.attribute("tessera:" + key, value);

  const size_t n = size_t(layers.width) * layers.height;
  std::vector<float> data(n * nch);
  for (size_t i = 0; i < n; ++i) {
    float* px = &data[i * nch];
    int c = 0;
    for (int k = 0; k < 3; ++k) px[c++] = layers.rgb[i * 3 + k];
    if (!layers.variance.empty())
      for (int k = 0; k < 3; ++k) px[c++] = layers.variance[i * 3 + k];
    if (!layers.sampleCount.empty()) px[c++] = layers.sampleCount[i];
  }
  auto out = OIIO::ImageOutput::create(path);
  if (!out || !out->open(path, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, data.data()) || !out->close())
    throw InputError(path, "cannot write EXR: " + (out ? out->geterror() : OIIO::geterror()));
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
}  // namespace

void writePng(const std::string& path, int width, int height, const std::vector<float>& rgb, float exposure) {
  const std::vector<unsigned char> px = toSrgb8(width, height, rgb, exposure);
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  auto out = OIIO::ImageOutput::create(path);
  if (!out || !out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, px.data()) || !out->close())
    throw InputError(path, "cannot write PNG: " + (out ? out->geterror() : OIIO::geterror()));
}

std::vector<unsigned char> encodePng(int width, int height, const std::vector<float>& rgb, float exposure) {
  const std::vector<unsigned char> px = toSrgb8(width, height, rgb, exposure);
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput writer(bytes);
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  auto out = OIIO::ImageOutput::create("preview.png", &writer);
  if (!out || !out->open("preview.png", spec) || !out->write_image(OIIO::TypeDesc::UINT8, px.data()) || !out->close())
    throw std::runtime_error("cannot encode PNG");
  return bytes;
}

}  // namespace tessera
