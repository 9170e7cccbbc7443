#pragma once
// A surface's material: the seed's Phong BRDF, possibly textured, and emission.
// At a surface point with base colour B = baseColorTexture(uv) (1 without a texture):
//   kd = kdFactor * B,  ks = ksConstant + ksTint * B,
// which expresses both the glTF metallic-roughness mapping (gltf_loader.h) and
// extras.phong (kdFactor = kd, ksConstant = ks, ksTint = 0).
// Glass (dielectric.h): with transmission t > 0 the surface is the mixture
// (1 - t) * that Phong BRDF + t * a dielectric of index `ior`, GGX alpha =
// glassRoughness^2, transmitting transmissionTint * B.
#include <string>
#include "math.h"
#include "phong.h"

namespace tessera {

struct Material {
  std::string name;
  Color kdFactor{0.8f};
  Color ksConstant{0.0f};
  Color ksTint{0.0f};
  float exponent = 0.0f;
  int baseColorTexture = -1;  // index into Scene::textures

  Color emission{0.0f};  // emitted radiance (emissiveFactor x strength)
  int emissionTexture = -1;
  bool doubleSided = false;  // emits from both sides

  float transmission = 0.0f;      // the dielectric's share in [0, 1]; 0: Phong only
  float ior = 1.5f;               // of the inside, the outside being vacuum (1)
  float glassRoughness = 0.0f;    // glTF roughness of the dielectric lobe
  Color transmissionTint{1.0f};   // times B
  // Thin-walled (glTF without KHR_materials_volume): a sheet with the same
  // medium on both sides. Otherwise the surface bounds a volume on the back
  // of its geometric normal, absorbing with Beer-Lambert's coefficient:
  // transmittance exp(-attenuation * distance) per channel.
  bool thinWalled = true;
  Color attenuation{0.0f};  // per unit length, finite, >= 0

  bool isEmissive() const { return maxComponent(emission) > 0.0f; }
  bool isGlass() const { return transmission > 0.0f; }
};

}  // namespace tessera
