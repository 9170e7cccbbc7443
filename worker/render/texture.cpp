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

Texture::Texture(const FloatImage& image, bool srgb, TextureSampler sampler, bool keepAlpha)
    : width_(image.width), height_(image.height), sampler_(sampler) {
  texels_.resize(size_t(width_) * height_);
  // Grey images carry one channel (grey + alpha: two); colour, three (RGBA: four).
  const int alphaChannel = image.channels == 2 ? 1 : image.channels == 4 ? 3 : -1;
  if (keepAlpha && alphaChannel >= 0) alpha_.resize(texels_.size());
  double sum[3] = {0, 0, 0};
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      Color c;
      for (int k = 0; k < 3; ++k) {
        float v = image.at(x, y, image.channels >= 3 ? k : 0);
        if (!std::isfinite(v) || v < 0.0f) v = 0.0f;
        c[k] = srgb ? srgbToLinear(v) : v;
        sum[k] += c[k];
      }
      texels_[size_t(y) * width_ + x] = c;
      if (!alpha_.empty()) {
        const float a = image.at(x, y, alphaChannel);
        alpha_[size_t(y) * width_ + x] = std::isfinite(a) ? std::clamp(a, 0.0f, 1.0f) : 0.0f;
      }
    }
  const double n = double(width_) * height_;
  average_ = Color(float(sum[0] / n), float(sum[1] / n), float(sum[2] / n));
}

// A texel coordinate far outside the image, brought back to where it wraps
// to (fmod is exact): past 2^24 floats no longer resolve texels, and past
// 2^31 the integer conversion is undefined. Non-finite: 0.
static float reduceCoordinate(float v, int n, Wrap mode) {
  if (std::abs(v) < 1e7f) return v;
  if (!std::isfinite(v)) return 0.0f;
  if (mode == Wrap::ClampToEdge) return v < 0.0f ? -1.0f : float(n);
  return std::fmod(v, float(2 * n));  // a whole number of periods of both repeat and mirrored repeat
}

Texture::Taps Texture::taps(vec2 uv) const {
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = vec2(0.0f);
  const float x = reduceCoordinate(uv.x * width_ - 0.5f, width_, sampler_.wrapS);
  const float y = reduceCoordinate(uv.y * height_ - 0.5f, height_, sampler_.wrapT);
  Taps t;
  t.nearest = sampler_.nearest;
  if (t.nearest) {
    t.x0 = t.x1 = wrapIndex(int(std::floor(x + 0.5f)), width_, sampler_.wrapS);
    t.y0 = t.y1 = wrapIndex(int(std::floor(y + 0.5f)), height_, sampler_.wrapT);
    t.tx = t.ty = 0.0f;
    return t;
  }
  const float fx = std::floor(x), fy = std::floor(y);
  t.tx = x - fx;
  t.ty = y - fy;
  t.x0 = wrapIndex(int(fx), width_, sampler_.wrapS);
  t.x1 = wrapIndex(int(fx) + 1, width_, sampler_.wrapS);
  t.y0 = wrapIndex(int(fy), height_, sampler_.wrapT);
  t.y1 = wrapIndex(int(fy) + 1, height_, sampler_.wrapT);
  return t;
}

Color Texture::lookup(vec2 uv) const {
  if (width_ == 0) return Color(1.0f);
  const Taps t = taps(uv);
  if (t.nearest) return texel(t.x0, t.y0);
  return (texel(t.x0, t.y0) * (1 - t.tx) + texel(t.x1, t.y0) * t.tx) * (1 - t.ty) +
         (texel(t.x0, t.y1) * (1 - t.tx) + texel(t.x1, t.y1) * t.tx) * t.ty;
}

float Texture::alpha(vec2 uv) const {
  if (alpha_.empty()) return 1.0f;
  const Taps t = taps(uv);
  const auto a = [&](int x, int y) { return alpha_[size_t(y) * width_ + x]; };
  if (t.nearest) return a(t.x0, t.y0);
  return (a(t.x0, t.y0) * (1 - t.tx) + a(t.x1, t.y0) * t.tx) * (1 - t.ty) +
         (a(t.x0, t.y1) * (1 - t.tx) + a(t.x1, t.y1) * t.tx) * t.ty;
}

}  // namespace tessera
