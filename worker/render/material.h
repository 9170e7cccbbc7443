#pragma once
// A surface's material: the seed's Phong BRDF, possibly textured, and emission.
// At a surface point with base colour B = baseColorTexture(uv) (1 without a texture):
//   kd = kdFactor * B,  ks = ksConstant + ksTint * B,
// which expresses both the glTF metallic-roughness mapping (gltf_loader.h) and
// extras.phong (kdFactor = kd, ksConstant = ks, ksTint = 0).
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

  bool isEmissive() const { return maxComponent(emission) > 0.0f; }
};

}  // namespace tessera
