#pragma once
// The validator's own image decoders (tessera-validate links neither
// OpenImageIO nor the 260 libraries it drags in): one per format that
// imageFormatByMagic names, each re-implementing (not copying) what
// OpenImageIO 2.4's plugin for that format does to the pixels (same Debian
// libpng, libjpeg-turbo and OpenEXR underneath, the same conversions to
// float), so that a file decodes
// to the same bits either way. image_reader_parity_test decodes every test
// image both ways and compares them bit for bit.
#include <cstddef>
#include <string>

#include "image_reader_module.h"

namespace tessera::decode {

struct Bytes {
  const unsigned char* data;
  size_t size;
};

ImageReadResult png(Bytes in);
ImageReadResult jpeg(Bytes in);
ImageReadResult radiance(Bytes in);  // Radiance .hdr (RGBE)
ImageReadResult pfm(Bytes in);
ImageReadResult openExr(Bytes in);

// A failure with OpenImageIO's wording ("cannot open image: ..." while the
// header is read, "cannot decode image: ..." after), which the server passes on.
ImageReadResult openFailure(const std::string& why);
ImageReadResult decodeFailure(const std::string& why);
// An image of the size a header declared, pixels allocated, or the size
// check's failure (imageSizeProblem, shared with the OpenImageIO module).
ImageReadResult sized(long long width, long long height, int channels);

}  // namespace tessera::decode
