// PNG decoded to the pixels OpenImageIO 2.4's png plugin gives (its
// behaviour re-implemented, not its code):
// Debian's libpng with png_set_expand (palette, low bit depths and tRNS to
// 8-bit channels) and the 16-bit samples byte-swapped; rows one at a time
// (interlaced: the whole image, then png_read_end); alpha associated in the
// integer samples (with the gAMA chunk's gamma when there is one and no
// sRGB chunk); samples to float as v * (1 / max).
#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstring>
#include <limits>
#include <vector>

#include "image_decoders.h"

namespace tessera::decode {

namespace {

struct Source {
  Bytes in;
  size_t at = 8;
  std::string error;
};

void readBytes(png_structp p, png_bytep out, png_size_t n) {
  auto* s = static_cast<Source*>(png_get_io_ptr(p));
  if (s->in.size - s->at < n) png_error(p, "Read error: unexpected end of file");
  std::memcpy(out, s->in.data + s->at, n);
  s->at += n;
}

void onError(png_structp p, png_const_charp message) {
  static_cast<Source*>(png_get_error_ptr(p))->error = message;
  png_longjmp(p, 1);
}

void onWarning(png_structp, png_const_charp) {}  // OpenImageIO ignores them too

// OpenImageIO keeps a PNG's colour premultiplied by alpha, and does it in
// the file's integer samples: with linear alpha (gamma 1), colour x alpha /
// max in integers, truncated; with the gAMA chunk's gamma g, colour times
// the float weight (alpha / max)^g, truncated to the sample type.
template <class T>
void premultiply(T* pixels, size_t count, int channels, int alphaChannel, float gamma) {
  constexpr unsigned kMax = std::numeric_limits<T>::max();
  const float toUnit = float(1.0 / kMax);
  for (size_t p = 0; p < count; ++p) {
    T* px = pixels + p * size_t(channels);
    const unsigned alpha = px[alphaChannel];
    const float weight = gamma == 1.0f ? 0.0f : std::pow(float(alpha) * toUnit, gamma);
    for (int c = 0; c < channels; ++c) {
      if (c == alphaChannel) continue;
      px[c] = gamma == 1.0f ? T(unsigned(px[c]) * alpha / kMax) : T(float(px[c]) * weight);
    }
  }
}

template <class T>
void toFloat(const T* in, float* out, size_t n) {
  const float scale = 1.0f / std::numeric_limits<T>::max();
  for (size_t i = 0; i < n; ++i) out[i] = float(in[i]) * scale;
}

struct Header {
  png_uint_32 width = 0, height = 0;
  int depth = 0, interlace = 0, channels = 0;
  float gamma = 1.0f;
};

// The two libpng phases, each behind its own setjmp with no C++ object in
// its frame (longjmp would skip their destructors).
bool readHeader(png_structp png, png_infop info, Header& h) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_swap(png);  // this host is little-endian: 16-bit samples as native integers
  png_read_update_info(png, info);
  int colour = 0;
  png_get_IHDR(png, info, &h.width, &h.height, &h.depth, &colour, &h.interlace, nullptr, nullptr);
  h.channels = png_get_channels(png, info);
  int intent = 0;
  double fileGamma = 0.0;
  if (!png_get_sRGB(png, info, &intent) && png_get_gAMA(png, info, &fileGamma) && fileGamma > 0.0) {
    // The display gamma 1 / file gamma, kept to two decimals (as OpenImageIO keeps it).
    const float displayGamma = float(1.0 / fileGamma);
    h.gamma = std::round(float(100.0 * double(displayGamma))) / 100.0f;
  }
  return true;
}

bool readRows(png_structp png, png_infop info, png_bytepp rows, png_uint_32 height, bool interlaced) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (interlaced) {
    png_read_image(png, rows);
    png_read_end(png, nullptr);
  } else {
    for (png_uint_32 y = 0; y < height; ++y) png_read_row(png, rows[y], nullptr);
  }
  return true;
}

}  // namespace

ImageReadResult png(Bytes in) {
  if (in.size < 8 || png_sig_cmp(in.data, 0, 7)) return openFailure("not a valid png file (Not a PNG file)");
  Source src{in, 8, ""};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, onError, onWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return openFailure("not a valid png file (cannot start libpng)");
  }
  png_set_read_fn(png, &src, readBytes);
  struct Destroy {
    png_structp& p;
    png_infop& i;
    ~Destroy() { png_destroy_read_struct(&p, &i, nullptr); }
  } destroy{png, info};

  Header h;
  if (!readHeader(png, info, h)) return openFailure("not a valid png file (" + src.error + ")");
  ImageReadResult r = sized(h.width, h.height, h.channels);
  if (!r.error.empty()) return r;
  const size_t samples = size_t(h.width) * h.channels, sampleBytes = h.depth == 16 ? 2 : 1;
  if (png_get_rowbytes(png, info) != samples * sampleBytes) return decodeFailure("unexpected row size");
  std::vector<unsigned char> buffer(samples * sampleBytes * h.height);
  std::vector<png_bytep> rows(h.height);
  for (png_uint_32 y = 0; y < h.height; ++y) rows[y] = buffer.data() + size_t(y) * samples * sampleBytes;
  if (!readRows(png, info, rows.data(), h.height, h.interlace != PNG_INTERLACE_NONE))
    return decodeFailure(src.error.empty() ? "PNG library error" : src.error);

  const int alpha = h.channels == 2 ? 1 : h.channels == 4 ? 3 : -1;
  for (png_uint_32 y = 0; y < h.height; ++y) {
    float* out = r.image.pixels.data() + size_t(y) * samples;
    if (h.depth == 16) {
      auto* row = reinterpret_cast<uint16_t*>(rows[y]);
      if (alpha >= 0) premultiply(row, h.width, h.channels, alpha, h.gamma);
      toFloat(row, out, samples);
    } else {
      if (alpha >= 0) premultiply(rows[y], h.width, h.channels, alpha, h.gamma);
      toFloat(rows[y], out, samples);
    }
  }
  return r;
}

}  // namespace tessera::decode
