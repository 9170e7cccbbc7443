#pragma once
// An RGB(A) texture in linear colour, looked up by glTF texture coordinates
// ((0,0) = top-left of the image) with the sampler's wrap modes and filter.
#include <string>
#include <vector>
#include "image_io.h"
#include "math.h"

namespace tessera {

enum class Wrap { Repeat, ClampToEdge, MirroredRepeat };

struct TextureSampler {
  Wrap wrapS = Wrap::Repeat, wrapT = Wrap::Repeat;
  bool nearest = false;  // magFilter NEAREST; otherwise bilinear
};

class Texture {
 public:
  Texture() = default;
  // `srgb`: the texels are sRGB-encoded (baseColor, emissive) and are decoded
  // here. `keepAlpha`: keep the alpha channel (coverage of a MASK or BLEND
  // material); alpha is linear, and 1 where the image has none.
  Texture(const FloatImage& image, bool srgb, TextureSampler sampler, bool keepAlpha = false);

  Color lookup(vec2 uv) const;
  // Alpha at uv, filtered as lookup() filters colour; 1 without an alpha channel.
  float alpha(vec2 uv) const;
  int width() const { return width_; }
  int height() const { return height_; }
  Color average() const { return average_; }
  bool hasAlpha() const { return !alpha_.empty(); }

 private:
  // What a lookup at uv blends: one texel (nearest), or four with the
  // fractions tx, ty (bilinear).
  struct Taps {
    int x0, x1, y0, y1;
    float tx, ty;
    bool nearest;
  };
  Taps taps(vec2 uv) const;
  Color texel(int x, int y) const { return texels_[size_t(y) * width_ + x]; }
  int width_ = 0, height_ = 0;
  std::vector<Color> texels_;
  std::vector<float> alpha_;  // empty unless kept
  TextureSampler sampler_;
  Color average_{0.0f};
};

}  // namespace tessera
