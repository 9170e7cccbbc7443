#pragma once
// glTF material -> the seed's Phong BRDF (CONTRACT "Materials"), by the
// mapping of pbr_mapping.h.
// extras.phong = {"kd":[r,g,b], "ks":[r,g,b], "exponent":e} sets kd, ks, e directly;
// kd + ks > 1 is scaled down per channel with a warning.
// Emission: emissiveFactor x KHR_materials_emissive_strength (x emissiveTexture).
#include <tiny_gltf.h>

#include <string>
#include <vector>
#include "material.h"
#include "pbr_mapping.h"

namespace tessera {

struct PbrParameters {
  Color baseColor{1.0f};
  float metallic = 1.0f, roughness = 1.0f;
};

// The mapping above, without textures (shared by tests and the loader).
Material phongFromMetallicRoughness(const PbrParameters& pbr);

// Converts one glTF material; texture indices are left to the caller.
// Unsupported features append a warning naming the material.
Material convertGltfMaterial(const tinygltf::Material& m, std::vector<std::string>& warnings);

}  // namespace tessera
