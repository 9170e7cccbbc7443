// Radiance .hdr as OpenImageIO 2.4's hdr plugin reads it (hdrinput.cpp):
// header lines of at most 128 bytes up to a blank one, a FORMAT line that
// must be there, the size line in any of the eight orientations (pixels kept
// in file order: OpenImageIO only records the orientation), then scanlines,
// run-length encoded or flat, each texel m * 2^(e - 136) with no rounding
// offset.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "image_decoders.h"
#include "text_fields.h"

namespace tessera::decode {

namespace {

struct Reader {
  Bytes in;
  size_t at = 0;
  // OpenImageIO's fgets: up to 128 bytes, cut after the first newline.
  std::string_view line() {
    const size_t n = std::min<size_t>(128, in.size - at);
    std::string_view sv(reinterpret_cast<const char*>(in.data) + at, n);
    sv = text::line(sv);
    at += sv.size();
    return sv;
  }
  bool read(unsigned char* out, size_t n) {
    if (in.size - at < n) {
      std::memcpy(out, in.data + at, in.size - at);
      at = in.size;
      return false;
    }
    std::memcpy(out, in.data + at, n);
    at += n;
    return true;
  }
};

// OpenImageIO's exponent_table: 2^(e - 136) as printed with 8 significant
// digits and read back as a float, which for the largest exponents is a few
// ulps away from the power of two (2^119 reads as 6.64614e+35f).
const float* exponentTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(256);
    char buf[64];
    for (int e = 0; e < 256; ++e) {
      std::snprintf(buf, sizeof buf, "%.8g", std::ldexp(1.0, e - (128 + 8)));
      t[size_t(e)] = std::strtof(buf, nullptr);
    }
    return t;
  }();
  return table.data();
}

void toFloat(float* out, const unsigned char rgbe[4]) {
  if (rgbe[3]) {
    const float f = exponentTable()[rgbe[3]];
    out[0] = rgbe[0] * f;
    out[1] = rgbe[1] * f;
    out[2] = rgbe[2] * f;
  } else {
    out[0] = out[1] = out[2] = 0.0f;
  }
}

bool flat(Reader& r, float* data, size_t pixels) {
  std::vector<unsigned char> rgbe(4 * pixels);
  if (!r.read(rgbe.data(), rgbe.size())) return false;
  for (size_t i = 0; i < pixels; ++i) toFloat(data + 3 * i, &rgbe[4 * i]);
  return true;
}

// One scanline (RGBE_ReadPixels_RLE with num_scanlines 1).
bool scanline(Reader& r, float* data, size_t width) {
  if (width < 8 || width > 0x7fff) return flat(r, data, width);
  unsigned char rgbe[4];
  if (!r.read(rgbe, 4)) return false;
  if (rgbe[0] != 2 || rgbe[1] != 2 || (rgbe[2] & 0x80)) {
    toFloat(data, rgbe);
    return flat(r, data + 3, width - 1);
  }
  if (((size_t(rgbe[2]) << 8) | rgbe[3]) != width) return false;
  std::vector<unsigned char> buffer(4 * width);
  unsigned char* ptr = buffer.data();
  for (int i = 0; i < 4; ++i) {
    unsigned char* end = buffer.data() + (i + 1) * width;
    while (ptr < end) {
      unsigned char b[2];
      if (!r.read(b, 2)) return false;
      if (b[0] > 128) {
        int count = b[0] - 128;
        if (count == 0 || count > end - ptr) return false;
        while (count-- > 0) *ptr++ = b[1];
      } else {
        int count = b[0];
        if (count == 0 || count > end - ptr) return false;
        *ptr++ = b[1];
        if (--count > 0) {
          if (!r.read(ptr, size_t(count))) return false;
          ptr += count;
        }
      }
    }
  }
  for (size_t i = 0; i < width; ++i) {
    const unsigned char t[4] = {buffer[i], buffer[i + width], buffer[i + 2 * width], buffer[i + 3 * width]};
    toFloat(data + 3 * i, t);
  }
  return true;
}

}  // namespace

ImageReadResult radiance(Bytes in) {
  Reader r{in};
  const auto notHdr = [](const char* why) { return openFailure(std::string("not a valid hdr file (") + why + ")"); };
  if (r.line().empty()) return notHdr("early end of file");
  std::string_view line = r.line();
  if (line.empty()) return notHdr("early end of file");
  bool format = false;
  for (int n = 0; n < 100; ++n) {
    if (line.empty() || line[0] == '\n') break;
    if (line == "FORMAT=32-bit_rle_rgbe\n") format = true;
    line = r.line();
    if (line.empty()) return notHdr("early end of file");
  }
  if (!format) return notHdr("no FORMAT specifier found");
  if (line != "\n") return notHdr("missing blank line after FORMAT specifier");
  line = r.line();
  if (line.empty()) return notHdr("early end of file");
  static const char* const kOrientations[8][2] = {{"-Y", "+X"}, {"-Y", "-X"}, {"+Y", "-X"}, {"+Y", "+X"},
                                                  {"+X", "-Y"}, {"+X", "+Y"}, {"-X", "+Y"}, {"-X", "-Y"}};
  int hw[2] = {0, 0};
  bool sized_ = false;
  for (const auto& o : kOrientations) {
    // Strutil::parse_values(line, first, hw, second): first, a number, second, a number.
    std::string_view p = line;
    if (text::prefix(p, o[0]) && text::integer(p, hw[0]) && text::prefix(p, o[1]) && text::integer(p, hw[1])) {
      sized_ = true;
      break;
    }
  }
  if (!sized_) return notHdr("missing image size specifier");
  ImageReadResult out = sized(hw[1], hw[0], 3);
  if (!out.error.empty()) return out;
  const size_t width = size_t(hw[1]);
  for (int y = 0; y < hw[0]; ++y)
    if (!scanline(r, out.image.pixels.data() + size_t(y) * width * 3, width))
      return decodeFailure("read error on scanline " + std::to_string(y));
  return out;
}

}  // namespace tessera::decode
