#include "builtin_image_reader.h"

#include <cstdio>
#include <memory>

#include "decode/image_decoders.h"
#include "image_magic.h"

namespace tessera {

namespace {

// The five formats the server sizes; anything else is refused. (The worker's
// OpenImageIO would try its other plugins on it, but the server cannot size
// such a file before decoding it, and glTF textures are PNG or JPEG.)
ImageReadResult decodeBytes(const unsigned char* data, size_t size) {
  const decode::Bytes in{data, size};
  switch (imageFormatByMagic(data, size)) {
    case ImageFormat::Png: return decode::png(in);
    case ImageFormat::Jpeg: return decode::jpeg(in);
    case ImageFormat::Radiance: return decode::radiance(in);
    case ImageFormat::Pfm: return decode::pfm(in);
    case ImageFormat::OpenExr: return decode::openExr(in);
    default: return decode::openFailure("unknown format (the validator reads PNG, JPEG, Radiance .hdr, PFM and OpenEXR)");
  }
}

ImageReadResult readFile(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return decode::openFailure("cannot read \"" + path + "\"");
  std::vector<unsigned char> bytes;
  unsigned char buf[1 << 16];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, f.get())) > 0;) bytes.insert(bytes.end(), buf, buf + n);
  return decodeBytes(bytes.data(), bytes.size());
}

ImageReadResult readMemory(const std::vector<unsigned char>& bytes, const std::string&) {
  return decodeBytes(bytes.data(), bytes.size());
}

const ImageReaderModule kBuiltin{sizeof(ImageReadResult), sizeof(FloatImage), sizeof(std::string), readFile, readMemory};

}  // namespace

const ImageReaderModule& builtinImageReader() { return kBuiltin; }

}  // namespace tessera
