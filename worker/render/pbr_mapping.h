#pragma once
// glTF's pbrMetallicRoughness (base colour B, metallic m, roughness r) as the
// seed's Phong BRDF (CONTRACT "Materials"):
//   f  = 0.04 (1 - r)                       dielectric specular, 0 when fully rough
//   kd = B (1 - m) (1 - f)
//   ks = f (1 - m) + m B
//   e  = 2 / a^2 - 2 with a = r^2, clamped to [0, 1e4]   (Blinn-Phong <-> Beckmann rule)
// so m = 0, r = 1 is exactly Lambertian with albedo B, and kd + ks <= 1 for B <= 1.
// The loader applies it once per material; a metallicRoughnessTexture makes
// m and r vary over the surface, and then it is applied per hit.
#include "math.h"
#include "phong.h"

namespace tessera {

float phongExponentFromRoughness(float roughness);
// B, m, r are clamped to [0, 1].
PhongBrdf phongFromMetallicRoughness(const Color& baseColor, float metallic, float roughness);

}  // namespace tessera
