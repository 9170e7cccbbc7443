#include "pbr_mapping.h"

#include <algorithm>
#include <cmath>

namespace tessera {

float phongExponentFromRoughness(float roughness) {
  const float a = std::max(roughness * roughness, 1e-4f);
  return std::clamp(2.0f / (a * a) - 2.0f, 0.0f, 1e4f);
}

PhongBrdf phongFromMetallicRoughness(const Color& baseColor, float metallic, float roughness) {
  // NaN (a NaN texel cannot reach here, textures clamp them) becomes 0 through the clamps' order.
  const float m = std::clamp(metallic, 0.0f, 1.0f), r = std::clamp(roughness, 0.0f, 1.0f);
  const Color b = glm::clamp(baseColor, 0.0f, 1.0f);
  const float f = 0.04f * (1.0f - r);
  PhongBrdf brdf;
  brdf.kd = b * ((1.0f - m) * (1.0f - f));
  brdf.ks = Color(f * (1.0f - m)) + b * m;
  brdf.exponent = phongExponentFromRoughness(r);
  return brdf;
}

}  // namespace tessera
