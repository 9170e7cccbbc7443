// libtessera_image_io.so: image reading through OpenImageIO (see
// image_reader_module.h for why it is a module of its own).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <memory>

#include "image_reader_module.h"

namespace tessera {

namespace {

ImageReadResult failure(std::string message) {
  ImageReadResult r;
  r.error = std::move(message);
  return r;
}

ImageReadResult readFrom(OIIO::ImageInput& in) {
  const OIIO::ImageSpec& spec = in.spec();
  const int64_t pixels = int64_t(spec.width) * spec.height;
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) return failure("image has no pixels");
  if (pixels > (int64_t(1) << 28) || spec.depth > 1)
    return failure("image too large (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) + ")");
  ImageReadResult r;
  r.image.width = spec.width;
  r.image.height = spec.height;
  r.image.channels = spec.nchannels;
  r.image.pixels.resize(size_t(pixels) * spec.nchannels);
  if (!in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, r.image.pixels.data())) {
    const std::string err = in.geterror();
    return failure("cannot decode image: " + (err.empty() ? std::string("truncated or corrupt") : err));
  }
  return r;
}

ImageReadResult openFailure() {
  const std::string err = OIIO::geterror();
  return failure("cannot open image: " + (err.empty() ? std::string("unknown format") : err));
}

ImageReadResult readFile(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  return in ? readFrom(*in) : openFailure();
}

ImageReadResult readMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint) {
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  auto in = OIIO::ImageInput::open(nameHint, nullptr, &reader);
  return in ? readFrom(*in) : openFailure();
}

const ImageReaderModule kModule{sizeof(ImageReadResult), sizeof(FloatImage), sizeof(std::string), readFile, readMemory};

}  // namespace

}  // namespace tessera

extern "C" __attribute__((visibility("default"))) const tessera::ImageReaderModule* tessera_image_reader_module_v1() {
  return &tessera::kModule;
}
