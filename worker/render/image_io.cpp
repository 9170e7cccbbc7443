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

}  // namespace tessera
