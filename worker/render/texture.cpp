#include "texture.h"

#include <algorithm>
#include <cmath>

namespace tessera {

namespace {

int wrapIndex(int i, int n, Wrap mode) {
  switch (mode) {
    case Wrap::ClampToEdge:
      return std::min(std::max(i, 0), n - 1);
    case Wrap::MirroredRepeat: {
      const int period = 2 * n;
      int m = ((i % period) + period) % period;
      return m < n ? m : period - 1 - m;
    }
    case Wrap::Repeat:
    default:
      return ((i % n) + n) % n;
  }
}

}  // namespace

Texture::Texture(const FloatImage& image, bool srgb, TextureSampler sampler)
    : width_(image.width), height_(image.height), sampler_(sampler) {
  texels_.resize(size_t(width_) * height_);
  double sum[3] = {0, 0, 0};
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      Color c;
      for (int k = 0; k < 3; ++k) {
        // Grey images carry one channel (or grey + alpha).
        float v = image.at(x, y, image.channels >= 3 ? k : 0);
        if (!std::isfinite(v) || v < 0.0f) v = 0.0f;
        c[k] = srgb ? srgbToLinear(v) : v;
        sum[k] += c[k];
      }
      texels_[size_t(y) * width_ + x] = c;
    }
  const double n = double(width_) * height_;
  average_ = Color(float(sum[0] / n), float(sum[1] / n), float(sum[2] / n));
}

Color Texture::lookup(vec2 uv) const {
  if (width_ == 0) return Color(1.0f);
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = vec2(0.0f);
  const float x = uv.x * width_ - 0.5f, y = uv.y * height_ - 0.5f;
  if (sampler_.nearest) {
    const int ix = wrapIndex(int(std::floor(x + 0.5f)), width_, sampler_.wrapS);
    const int iy = wrapIndex(int(std::floor(y + 0.5f)), height_, sampler_.wrapT);
    return texel(ix, iy);
  }
  const float fx = std::floor(x), fy = std::floor(y);
  const float tx = x - fx, ty = y - fy;
  const int x0 = wrapIndex(int(fx), width_, sampler_.wrapS), x1 = wrapIndex(int(fx) + 1, width_, sampler_.wrapS);
  const int y0 = wrapIndex(int(fy), height_, sampler_.wrapT), y1 = wrapIndex(int(fy) + 1, height_, sampler_.wrapT);
  return (texel(x0, y0) * (1 - tx) + texel(x1, y0) * tx) * (1 - ty) +
         (texel(x0, y1) * (1 - tx) + texel(x1, y1) * tx) * ty;
}

}  // namespace tessera
