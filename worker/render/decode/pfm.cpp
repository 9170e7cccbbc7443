// PFM as OpenImageIO 2.4's pnm plugin reads it: "PF" (RGB) or "Pf" (grey),
// width, height and scale as Strutil parses them (comments allowed), one
// white-space byte, then float rows bottom to top, little-endian when the
// scale is negative, each sample multiplied by |scale|.
#include <cmath>
#include <cstring>

#include "image_decoders.h"
#include "text_fields.h"

namespace tessera::decode {

namespace {

void skipComments(std::string_view& s) {
  while (!s.empty() && text::character(s, '#')) text::line(s);
}

}  // namespace

ImageReadResult pfm(Bytes in) {
  std::string_view s(reinterpret_cast<const char*>(in.data), in.size);
  const ImageReadResult notPfm = openFailure("not a valid pnm file (its header does not parse)");
  if (!text::character(s, 'P') || s.empty() || (s.front() != 'F' && s.front() != 'f')) return notPfm;
  const int channels = s.front() == 'F' ? 3 : 1;
  s.remove_prefix(1);
  int width = 0, height = 0;
  float scale = 0;
  skipComments(s);
  if (!text::integer(s, width)) return notPfm;
  skipComments(s);
  if (!text::integer(s, height)) return notPfm;
  skipComments(s);
  if (!text::real(s, scale)) return notPfm;
  if (s.empty() || !text::isSpace(s.front())) return notPfm;
  s.remove_prefix(1);

  if (std::string problem = imageSizeProblem(width, height, channels); !problem.empty()) {
    ImageReadResult refused;
    refused.error = problem;
    return refused;
  }
  const size_t rowFloats = size_t(width) * channels, rowBytes = rowFloats * 4;
  // Every row must be in the file before the image is allocated, so that a
  // header of a few bytes cannot make the validator zero gigabytes. (The
  // loop below would refuse the same file, the same way, at its first row:
  // the last in the file.)
  if (size_t(height) * rowBytes > s.size()) return decodeFailure("");
  ImageReadResult r = sized(width, height, channels);
  if (!r.error.empty()) return r;
  const bool bigEndian = !(scale < 0);
  const float factor = std::fabs(scale);
  for (int y = 0; y < height; ++y) {
    const size_t offset = size_t(height - 1 - y) * rowBytes;  // the file's rows run bottom to top
    if (offset > s.size() || rowBytes > s.size() - offset) return decodeFailure("");
    const unsigned char* row = reinterpret_cast<const unsigned char*>(s.data()) + offset;
    float* out = r.image.pixels.data() + size_t(y) * rowFloats;
    for (size_t i = 0; i < rowFloats; ++i) {
      unsigned char b[4];
      std::memcpy(b, row + 4 * i, 4);
      if (bigEndian) {
        std::swap(b[0], b[3]);
        std::swap(b[1], b[2]);
      }
      float v;
      std::memcpy(&v, b, 4);
      out[i] = factor * v;
    }
  }
  return r;
}

}  // namespace tessera::decode
