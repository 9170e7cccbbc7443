#pragma once
// A surface's material: the seed's Phong BRDF, possibly textured, and emission.
// At a surface point with base colour B = baseColorFactor-free texture value
// (1 without a texture) times the vertex colour (1 without COLOR_0):
//   kd = kdFactor * B,  ks = ksConstant + ksTint * B,
// which expresses both the glTF metallic-roughness mapping (gltf_material.h) and
// extras.phong (kdFactor = kd, ksConstant = ks, ksTint = 0). A
// metallicRoughnessTexture makes metallic and roughness vary per hit, so the
// mapping is then made per hit from the factors kept in `pbr`.
// Glass (dielectric.h): with transmission t > 0 the surface is the mixture
// (1 - t) * that Phong BRDF + t * a dielectric of index `ior`, GGX alpha =
// glassRoughness^2, transmitting transmissionTint * B.
#include <string>
#include "math.h"
#include "phong.h"

namespace tessera {

// A material's use of a texture: which image, which set of texture
// coordinates, and KHR_texture_transform's affine map of them:
//   uv' = T R S uv = column0 * u + column1 * v + offset.
struct TextureRef {
  int index = -1;     // into Scene::textures; -1: none
  int texCoord = 0;   // TEXCOORD_0 or TEXCOORD_1
  bool transformed = false;
  vec2 column0{1.0f, 0.0f}, column1{0.0f, 1.0f}, offset{0.0f};

  bool used() const { return index >= 0; }
  vec2 apply(vec2 uv) const { return transformed ? column0 * uv.x + column1 * uv.y + offset : uv; }
};

enum class AlphaMode { Opaque, Mask, Blend };

struct Material {
  std::string name;
  Color kdFactor{0.8f};
  Color ksConstant{0.0f};
  Color ksTint{0.0f};
  float exponent = 0.0f;
  TextureRef baseColorTexture;

  // glTF's factors, for the per-hit mapping under a metallicRoughnessTexture
  // (G = roughness, B = metallic, linear; multiplied by the factors).
  struct Pbr {
    Color baseColor{1.0f};
    float metallic = 1.0f, roughness = 1.0f;
  } pbr;
  TextureRef metallicRoughnessTexture;

  // Tangent-space normal map (linear RGB in [0,1] -> [-1,1]); xy scaled by normalScale.
  TextureRef normalTexture;
  float normalScale = 1.0f;

  // Coverage: baseColorFactor.a x baseColorTexture.a x COLOR_0.a. MASK cuts
  // out where it is below alphaCutoff; BLEND lets a ray through with
  // probability 1 - alpha (stochastic transparency).
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alpha = 1.0f;
  float alphaCutoff = 0.5f;

  Color emission{0.0f};  // emitted radiance (emissiveFactor x strength)
  TextureRef emissionTexture;
  bool doubleSided = false;  // emits from both sides

  float transmission = 0.0f;      // the dielectric's share in [0, 1]: transmissionFactor (1 - metallic)
  float transmissionFactor = 0.0f;  // glTF's, for the share per hit under a metallicRoughnessTexture
  float ior = 1.5f;               // of the inside, the outside being vacuum (1)
  float glassRoughness = 0.0f;    // glTF roughness of the dielectric lobe
  Color transmissionTint{1.0f};   // times B
  // Thin-walled (glTF without KHR_materials_volume): a sheet with the same
  // medium on both sides. Otherwise the surface bounds a volume on the back
  // of its geometric normal, absorbing with Beer-Lambert's coefficient:
  // transmittance exp(-attenuation * distance) per channel.
  bool thinWalled = true;
  Color attenuation{0.0f};  // per unit length, finite, >= 0

  // Set by Scene::commit: the surface needs more than the base colour at
  // TEXCOORD_0 (vertex colours, a second set, a transform, a
  // metallic-roughness or normal texture), so hits keep their barycentrics
  // and brdfAt takes its longer path.
  bool surfaceDetail = false;

  bool isEmissive() const { return maxComponent(emission) > 0.0f; }
  // Per hit, a metallic-roughness texture can uncover the dielectric under a metal factor of 1.
  bool isGlass() const { return transmission > 0.0f || (transmissionFactor > 0.0f && metallicRoughnessTexture.used()); }
  bool hasCoverage() const { return alphaMode != AlphaMode::Opaque; }
};

}  // namespace tessera
