#pragma once
// Which image format a file's first bytes name, for the five formats the
// server sizes from their headers before anything is decoded
// (server/storage/declared_size.cpp) and the image reader then decodes in
// that format only (oiio_image_reader.cpp): one definition, so that what is
// sized and what is decoded cannot disagree.
#include <cstddef>
#include <cstring>
#include <string>

namespace tessera {

enum class ImageFormat { Unknown, Png, Jpeg, Radiance, Pfm, OpenExr };

inline ImageFormat imageFormatByMagic(const unsigned char* b, size_t n) {
  auto starts = [&](const char* magic, size_t len) { return n >= len && std::memcmp(b, magic, len) == 0; };
  if (starts("\x89PNG\r\n\x1a\n", 8)) return ImageFormat::Png;
  if (starts("\xff\xd8", 2)) return ImageFormat::Jpeg;
  if (starts("#?", 2)) return ImageFormat::Radiance;
  if (starts("PF", 2) || starts("Pf", 2)) return ImageFormat::Pfm;
  if (starts("\x76\x2f\x31\x01", 4)) return ImageFormat::OpenExr;
  return ImageFormat::Unknown;
}

inline ImageFormat imageFormatByMagic(const std::string& bytes) {
  return imageFormatByMagic(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}

}  // namespace tessera
