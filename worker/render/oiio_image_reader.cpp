// libtessera_image_io.so: image reading through OpenImageIO (see
// image_reader_module.h for why it is a module of its own).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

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

// The OpenImageIO format that the first bytes of a file name by their
// magic, for the five formats the server sizes from their headers before
// anything is decoded (server/storage/declared_size.cpp: PNG, JPEG,
// Radiance, PFM, OpenEXR); "" for any other.
std::string formatByMagic(const unsigned char* b, size_t n) {
  auto starts = [&](const char* magic, size_t len) { return n >= len && std::memcmp(b, magic, len) == 0; };
  if (starts("\x89PNG\r\n\x1a\n", 8)) return "png";
  if (starts("\xff\xd8", 2)) return "jpeg";
  if (starts("#?", 2)) return "hdr";
  if (starts("PF", 2) || starts("Pf", 2)) return "pnm";
  if (starts("\x76\x2f\x31\x01", 4)) return "openexr";
  return "";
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
  return readChecked(OIIO::ImageInput::open(path), formatByMagic(head, n));
}

ImageReadResult readMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint) {
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  return readChecked(OIIO::ImageInput::open(nameHint, nullptr, &reader), formatByMagic(bytes.data(), bytes.size()));
}

const ImageReaderModule kModule{sizeof(ImageReadResult), sizeof(FloatImage), sizeof(std::string), readFile, readMemory};

}  // namespace

}  // namespace tessera

extern "C" __attribute__((visibility("default"))) const tessera::ImageReaderModule* tessera_image_reader_module_v1() {
  return &tessera::kModule;
}
