// JPEG as OpenImageIO 2.4's jpeg plugin reads it (jpeginput.cpp): Debian's
// libjpeg-turbo with its default decoding (islow DCT, fancy upsampling),
// YCbCr to RGB by the library, CMYK and YCCK as CMYK converted here to RGB
// as OpenImageIO does (C*K in float, back to 8 bits); warnings such as a
// premature end of data are not errors; samples to float as v * (1 / 255).
#include <cstdio>  // jpeglib.h needs FILE

#include <jpeglib.h>

#include <algorithm>
#include <csetjmp>
#include <vector>

#include "image_decoders.h"

namespace tessera::decode {

namespace {

struct ErrorManager {
  jpeg_error_mgr pub;
  jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
};

void onError(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<ErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  longjmp(e->jump, 1);
}

void onMessage(j_common_ptr) {}  // warnings: OpenImageIO reads on

struct Header {
  int width = 0, height = 0, channels = 0;
  bool cmyk = false;
};

// libjpeg's phases behind setjmp, with no C++ object in their frames.
bool readHeader(jpeg_decompress_struct& c, ErrorManager& e, Header& h) {
  if (setjmp(e.jump)) return false;
  jpeg_read_header(&c, FALSE);
  h.channels = c.num_components;
  if (c.jpeg_color_space == JCS_CMYK || c.jpeg_color_space == JCS_YCCK) {
    c.out_color_space = JCS_CMYK;
    h.channels = 3;
    h.cmyk = true;
  }
  jpeg_start_decompress(&c);
  h.width = int(c.output_width);
  h.height = int(c.output_height);
  return true;
}

bool readRows(jpeg_decompress_struct& c, ErrorManager& e, unsigned char* rows, size_t rowBytes) {
  if (setjmp(e.jump)) return false;
  while (c.output_scanline < c.output_height) {
    JSAMPROW row = rows + size_t(c.output_scanline) * rowBytes;
    if (jpeg_read_scanlines(&c, &row, 1) != 1) return false;
  }
  return true;
}

// OpenImageIO's convert_type<float, unsigned char>: scaled, rounded, clamped.
unsigned char toByte(float v) {
  float s = v * 255.0f;
  s += s < 0 ? -0.5f : 0.5f;
  return (unsigned char)std::clamp(s, 0.0f, 255.0f);
}

}  // namespace

ImageReadResult jpeg(Bytes in) {
  jpeg_decompress_struct c;
  ErrorManager e;
  c.err = jpeg_std_error(&e.pub);
  e.pub.error_exit = onError;
  e.pub.output_message = onMessage;
  jpeg_create_decompress(&c);
  struct Destroy {
    jpeg_decompress_struct& c;
    ~Destroy() { jpeg_destroy_decompress(&c); }
  } destroy{c};
  // jpeg_mem_src fails (longjmp, outside any setjmp here) only on empty
  // input, which the magic check before this decoder already refused.
  if (in.size == 0) return openFailure("not a valid jpeg file (empty)");
  jpeg_mem_src(&c, in.data, (unsigned long)in.size);
  Header h;
  if (!readHeader(c, e, h)) return openFailure(std::string("not a valid jpeg file (") + e.message + ")");
  if (!h.cmyk && int(c.output_components) != h.channels) return openFailure("not a valid jpeg file (unsupported colour space)");
  ImageReadResult r = sized(h.width, h.height, h.channels);
  if (!r.error.empty()) return r;
  const int stored = h.cmyk ? 4 : h.channels;
  const size_t rowBytes = size_t(h.width) * stored;
  std::vector<unsigned char> rows(rowBytes * size_t(h.height));
  if (!readRows(c, e, rows.data(), rowBytes)) return decodeFailure(std::string("JPEG error: ") + e.message);
  const float scale = 1.0f / 255.0f;
  float* out = r.image.pixels.data();
  if (!h.cmyk) {
    for (size_t i = 0; i < rows.size(); ++i) out[i] = float(rows[i]) * scale;
  } else {
    for (size_t p = 0; p < size_t(h.width) * h.height; ++p) {
      const unsigned char* k = &rows[4 * p];
      const float K = k[3] * scale;
      for (int ch = 0; ch < 3; ++ch) out[3 * p + ch] = float(toByte((k[ch] * scale) * K)) * scale;
    }
  }
  return r;
}

}  // namespace tessera::decode
