#pragma once
// An RGB(A) texture in linear colour, looked up by glTF texture coordinates
// ((0,0) = top-left of the image) with the sampler's wrap modes.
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
  // `srgb`: the texels are sRGB-encoded (baseColor, emissive) and are decoded here.
  Texture(const FloatImage& image, bool srgb, TextureSampler sampler);

  Color lookup(vec2 uv) const;
  int width() const { return width_; }
  int height() const { return height_; }
  Color average() const { return average_; }

 private:
  Color texel(int x, int y) const { return texels_[size_t(y) * width_ + x]; }
  int width_ = 0, height_ = 0;
  std::vector<Color> texels_;
  TextureSampler sampler_;
  Color average_{0.0f};
};

}  // namespace tessera
