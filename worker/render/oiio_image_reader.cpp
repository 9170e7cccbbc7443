// libtessera_image_io.so: image reading through OpenImageIO (see
// image_reader_module.h for why it is a module of its own).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "image_magic.h"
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
  if (std::string problem = imageSizeProblem(spec.width, spec.height, spec.nchannels, spec.depth); !problem.empty())
    return failure(problem);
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

// The OpenImageIO name of a format the magic bytes name; "" for none of the five.
std::string oiioFormat(ImageFormat f) {
  switch (f) {
    case ImageFormat::Png: return "png";
    case ImageFormat::Jpeg: return "jpeg";
    case ImageFormat::Radiance: return "hdr";
    case ImageFormat::Pfm: return "pnm";
    case ImageFormat::OpenExr: return "openexr";
    default: return "";
  }
}

// OpenImageIO, when the plugin of a name's extension cannot open the bytes,
// tries every other plugin on them. The server sized the file by the header
// its magic names: a PFM header of 8 pixels over a Radiance body that the
// HDR reader finds would slip past that limit. So a file whose magic names
// one of those formats is read in that format or not at all (a texture
// whose extension lies about its format still reads, by its magic).
ImageReadResult readChecked(std::unique_ptr<OIIO::ImageInput> in, const std::string& magicFormat) {
  if (!in) return openFailure();
  if (!magicFormat.empty() && magicFormat != in->format_name())
    return failure("cannot open image: not a valid " + magicFormat + " file (it reads as " + in->format_name() + ")");
  return readFrom(*in);
}

ImageReadResult readFile(const std::string& path) {
  unsigned char head[8] = {};
  size_t n = 0;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    n = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
  }
  return readChecked(OIIO::ImageInput::open(path), oiioFormat(imageFormatByMagic(head, n)));
}

ImageReadResult readMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint) {
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  return readChecked(OIIO::ImageInput::open(nameHint, nullptr, &reader),
                     oiioFormat(imageFormatByMagic(bytes.data(), bytes.size())));
}

const ImageReaderModule kModule{sizeof(ImageReadResult), sizeof(FloatImage), sizeof(std::string), readFile, readMemory};

}  // namespace

}  // namespace tessera

extern "C" __attribute__((visibility("default"))) const tessera::ImageReaderModule* tessera_image_reader_module_v1() {
  return &tessera::kModule;
}
