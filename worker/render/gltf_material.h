#pragma once
// glTF material -> the seed's Phong BRDF (CONTRACT "Materials").
//
// pbrMetallicRoughness (base colour B, metallic m, roughness r):
//   f  = 0.04 (1 - r)                       dielectric specular, 0 when fully rough
//   kd = B (1 - m) (1 - f)
//   ks = f (1 - m) + m B
//   e  = 2 / a^2 - 2 with a = r^2, clamped to [0, 1e4]   (Blinn-Phong <-> Beckmann rule)
// so m = 0, r = 1 is exactly Lambertian with albedo B, and kd + ks <= 1 for B <= 1.
// extras.phong = {"kd":[r,g,b], "ks":[r,g,b], "exponent":e} sets kd, ks, e directly;
// kd + ks > 1 is scaled down per channel with a warning.
// Emission: emissiveFactor x KHR_materials_emissive_strength (x emissiveTexture).
#include <tiny_gltf.h>

#include <string>
#include <vector>
#include "material.h"

namespace tessera {

struct PbrParameters {
  Color baseColor{1.0f};
  float metallic = 1.0f, roughness = 1.0f;
};

// The mapping above, without textures (shared by tests and the loader).
Material phongFromMetallicRoughness(const PbrParameters& pbr);
float phongExponentFromRoughness(float roughness);

// Converts one glTF material; texture indices are left to the caller.
// Unsupported features append a warning naming the material.
Material convertGltfMaterial(const tinygltf::Material& m, std::vector<std::string>& warnings);

}  // namespace tessera
