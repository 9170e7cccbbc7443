// Radiance .hdr decoded to the pixels OpenImageIO 2.4's hdr plugin gives
// (its behaviour re-implemented, not its code):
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

// One component (r, g, b or e) of a run-length scanline, as packets: a
// count byte above 128 repeats the byte after it count - 128 times; any
// other count is followed by that many literal bytes. An empty packet, or
// one that would overrun the component's width, makes the scanline bad.
bool component(Reader& r, unsigned char* plane, size_t width) {
  size_t filled = 0;
  while (filled < width) {
    unsigned char packet[2];  // the count, and the repeated byte or the first literal
    if (!r.read(packet, 2)) return false;
    const bool repeat = packet[0] > 128;
    const size_t length = repeat ? size_t(packet[0] - 128) : size_t(packet[0]);
    if (length == 0 || length > width - filled) return false;
    if (repeat) {
      std::memset(plane + filled, packet[1], length);
    } else {
      plane[filled] = packet[1];
      if (length > 1 && !r.read(plane + filled + 1, length - 1)) return false;
    }
    filled += length;
  }
  return true;
}

// One scanline: flat RGBE texels, or (widths 8 to 32767 that start with the
// marker 2, 2 and the width) the four components run-length encoded one
// after the other.
bool scanline(Reader& r, float* data, size_t width) {
  if (width < 8 || width > 0x7fff) return flat(r, data, width);
  unsigned char first[4];
  if (!r.read(first, 4)) return false;
  if (first[0] != 2 || first[1] != 2 || (first[2] & 0x80)) {
    toFloat(data, first);  // no marker: that was the first flat texel
    return flat(r, data + 3, width - 1);
  }
  if (((size_t(first[2]) << 8) | first[3]) != width) return false;
  std::vector<unsigned char> planes(4 * width);
  for (size_t c = 0; c < 4; ++c)
    if (!component(r, planes.data() + c * width, width)) return false;
  for (size_t i = 0; i < width; ++i) {
    const unsigned char texel[4] = {planes[i], planes[width + i], planes[2 * width + i], planes[3 * width + i]};
    toFloat(data + 3 * i, texel);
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
