#include "gltf_material.h"

#include <algorithm>
#include <cmath>

namespace tessera {

Material phongFromMetallicRoughness(const PbrParameters& pbr) {
  const float m = std::clamp(pbr.metallic, 0.0f, 1.0f), r = std::clamp(pbr.roughness, 0.0f, 1.0f);
  const float f = 0.04f * (1.0f - r);
  Material mat;
  mat.kdFactor = glm::clamp(pbr.baseColor, 0.0f, 1.0f) * ((1.0f - m) * (1.0f - f));
  mat.ksConstant = Color(f * (1.0f - m));
  mat.ksTint = glm::clamp(pbr.baseColor, 0.0f, 1.0f) * m;
  mat.exponent = phongExponentFromRoughness(r);
  mat.pbr = {glm::clamp(pbr.baseColor, 0.0f, 1.0f), m, r};
  return mat;
}

namespace {

Color colorFrom(const tinygltf::Value& v, Color fallback) {
  if (!v.IsArray() || v.ArrayLen() < 3) return fallback;
  Color c;
  for (int k = 0; k < 3; ++k) {
    const tinygltf::Value& e = v.Get(k);
    if (!e.IsNumber()) return fallback;
    c[k] = float(e.GetNumberAsDouble());
  }
  return c;
}

// A number member of an extension object, or `fallback` when absent; a
// present value that is not a number (or not finite) is named in a warning.
float numberIn(const tinygltf::Value& ext, const char* key, float fallback, const std::string& who,
               const std::string& extName, std::vector<std::string>& warnings) {
  if (!ext.IsObject() || !ext.Has(key)) return fallback;
  const tinygltf::Value& v = ext.Get(key);
  const double x = v.IsNumber() ? v.GetNumberAsDouble() : NAN;
  if (!std::isfinite(x)) {
    warnings.push_back(who + ": " + extName + " " + key + " is not a finite number; using the default");
    return fallback;
  }
  return float(x);
}

// KHR_materials_transmission, _ior and _volume -> the dielectric part of the
// material (material.h, dielectric.h). glTF mixes metal over the dielectric
// base, and transmission replaces the dielectric's diffuse part: the
// dielectric's share is transmissionFactor (1 - metallic), its roughness the
// material's, its tint the base colour.
void convertGlass(const tinygltf::Material& m, const PbrParameters& p, const std::string& who, Material& mat,
                  std::vector<std::string>& warnings) {
  const auto find = [&](const char* name) -> const tinygltf::Value* {
    const auto it = m.extensions.find(name);
    return it == m.extensions.end() ? nullptr : &it->second;
  };
  const tinygltf::Value* transmission = find("KHR_materials_transmission");
  const tinygltf::Value* ior = find("KHR_materials_ior");
  const tinygltf::Value* volume = find("KHR_materials_volume");

  if (ior) {
    // glTF allows ior >= 1 (and 0, a legacy spelling of "infinitely reflective", not modelled).
    const float eta = numberIn(*ior, "ior", 1.5f, who, "KHR_materials_ior", warnings);
    mat.ior = eta >= 1.0f ? eta : 1.5f;
    if (eta < 1.0f) warnings.push_back(who + ": KHR_materials_ior ior below 1 is not supported; using 1.5");
  }
  if (!transmission) return;
  const float t = numberIn(*transmission, "transmissionFactor", 0.0f, who, "KHR_materials_transmission", warnings);
  if (t < 0.0f || t > 1.0f) warnings.push_back(who + ": transmissionFactor outside [0, 1] is clamped to it");
  if (transmission->Has("transmissionTexture"))
    warnings.push_back(who + ": transmissionTexture is ignored (transmissionFactor is used everywhere)");
  const float metallic = std::clamp(p.metallic, 0.0f, 1.0f);
  mat.transmissionFactor = std::clamp(t, 0.0f, 1.0f);
  mat.transmission = mat.transmissionFactor * (1.0f - metallic);
  mat.glassRoughness = std::clamp(p.roughness, 0.0f, 1.0f);
  mat.transmissionTint = glm::clamp(p.baseColor, 0.0f, 1.0f);

  if (!volume) return;
  const std::string v = "KHR_materials_volume";
  const float thickness = numberIn(*volume, "thicknessFactor", 0.0f, who, v, warnings);
  if (volume->Has("thicknessTexture"))
    warnings.push_back(who + ": thicknessTexture is ignored (only whether the thickness is 0 matters here)");
  // Thickness 0 is glTF's thin-walled surface; any other thickness is a
  // closed surface bounding the medium, rendered by tracing through it.
  mat.thinWalled = !(thickness > 0.0f);
  const float distance = numberIn(*volume, "attenuationDistance", INFINITY, who, v, warnings);
  const Color colour = volume->Has("attenuationColor") ? colorFrom(volume->Get("attenuationColor"), Color(-1.0f))
                                                       : Color(1.0f);
  if (!(distance > 0.0f)) {
    warnings.push_back(who + ": " + v + " attenuationDistance must be > 0; no attenuation");
    return;
  }
  if (!isFinite(colour) || glm::any(glm::lessThan(colour, Color(0.0f))) ||
      glm::any(glm::greaterThan(colour, Color(1.0f)))) {
    warnings.push_back(who + ": " + v + " attenuationColor must be [r, g, b] in [0, 1]; no attenuation");
    return;
  }
  // Beer-Lambert: a path of length attenuationDistance keeps attenuationColor,
  // so sigma = -ln(colour) / distance (0 at infinite distance). A black
  // channel absorbs everything: a huge but finite sigma keeps 0 * sigma at 0.
  for (int k = 0; k < 3; ++k)
    mat.attenuation[k] = std::min(-std::log(std::max(colour[k], 1e-30f)) / distance, 1e30f);
  if (!mat.thinWalled) return;
  if (maxComponent(mat.attenuation) > 0.0f)
    warnings.push_back(who + ": " + v + " attenuation needs thicknessFactor > 0; the thin-walled surface is not attenuated");
  mat.attenuation = Color(0.0f);
}

}  // namespace

Material convertGltfMaterial(const tinygltf::Material& m, std::vector<std::string>& warnings) {
  const std::string who = "material '" + m.name + "'";
  const auto& pbr = m.pbrMetallicRoughness;
  PbrParameters p;
  if (pbr.baseColorFactor.size() >= 3)
    p.baseColor = Color(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]), float(pbr.baseColorFactor[2]));
  p.metallic = float(pbr.metallicFactor);
  p.roughness = float(pbr.roughnessFactor);
  // glTF's ranges are [0, 1]; the mapping clamps to them, and says so here.
  auto inUnitRange = [](float x) { return x >= 0.0f && x <= 1.0f; };  // false for NaN
  if (!inUnitRange(p.baseColor.r) || !inUnitRange(p.baseColor.g) || !inUnitRange(p.baseColor.b)) {
    warnings.push_back(who + ": baseColorFactor outside [0, 1] is clamped to it");
    for (int k = 0; k < 3; ++k)
      if (std::isnan(p.baseColor[k])) p.baseColor[k] = 0.0f;
  }
  if (!inUnitRange(p.metallic) || !inUnitRange(p.roughness)) {
    warnings.push_back(who + ": metallicFactor or roughnessFactor outside [0, 1] is clamped to it");
    if (std::isnan(p.metallic)) p.metallic = 0.0f;
    if (std::isnan(p.roughness)) p.roughness = 0.0f;
  }
  Material mat = phongFromMetallicRoughness(p);
  mat.name = m.name;
  mat.doubleSided = m.doubleSided;

  if (m.extras.IsObject() && m.extras.Has("phong")) {
    const tinygltf::Value& ph = m.extras.Get("phong");
    PhongBrdf brdf;
    // Missing, malformed or negative parameters become 0, with a word: a
    // black lobe the author did not mean is otherwise hard to find.
    auto color = [&](const char* name) {
      if (!ph.Has(name)) return Color(0.0f);
      const Color c = colorFrom(ph.Get(name), Color(-1.0f));  // -1: not [r, g, b] of numbers
      if (isFinite(c) && c.r >= 0.0f && c.g >= 0.0f && c.b >= 0.0f) return c;
      warnings.push_back(who + ": extras.phong " + name +
                         " must be [r, g, b] of finite numbers >= 0; invalid or negative parts are 0");
      return isFinite(c) ? glm::max(c, Color(0.0f)) : Color(0.0f);
    };
    brdf.kd = color("kd");
    brdf.ks = color("ks");
    if (ph.Has("exponent") && !ph.Get("exponent").IsNumber())
      warnings.push_back(who + ": extras.phong exponent is not a number; using 0");
    brdf.exponent = ph.Has("exponent") && ph.Get("exponent").IsNumber() ? float(ph.Get("exponent").GetNumberAsDouble()) : 0.0f;
    if (!std::isfinite(brdf.exponent) || brdf.exponent < 0.0f) {
      warnings.push_back(who + ": extras.phong exponent must be >= 0; using 0");
      brdf.exponent = 0.0f;
    }
    if (brdf.enforceEnergyConservation())
      warnings.push_back(who + ": extras.phong kd + ks > 1 scaled down to conserve energy");
    mat.kdFactor = brdf.kd;
    mat.ksConstant = brdf.ks;
    mat.ksTint = Color(0.0f);
    mat.exponent = brdf.exponent;
  }

  if (m.emissiveFactor.size() >= 3)
    mat.emission = Color(float(m.emissiveFactor[0]), float(m.emissiveFactor[1]), float(m.emissiveFactor[2]));
  for (const auto& [name, value] : m.extensions) {
    if (name == "KHR_materials_emissive_strength") {
      if (value.Has("emissiveStrength") && value.Get("emissiveStrength").IsNumber())
        mat.emission *= float(value.Get("emissiveStrength").GetNumberAsDouble());
    } else if (name == "KHR_materials_transmission" || name == "KHR_materials_ior" ||
               name == "KHR_materials_volume") {
      // Read below, together: they describe one BSDF.
    } else {
      warnings.push_back(who + ": extension " + name + " is not supported and is ignored");
    }
  }
  convertGlass(m, p, who, mat, warnings);
  if (!isFinite(mat.emission) || mat.emission.r < 0 || mat.emission.g < 0 || mat.emission.b < 0) {
    warnings.push_back(who + ": emission must be finite and >= 0; set to 0");
    mat.emission = Color(0.0f);
  }
  // Ambient occlusion is what a path tracer computes; a baked map would count it twice.
  if (m.occlusionTexture.index >= 0) warnings.push_back(who + ": occlusionTexture is ignored (the path tracer computes occlusion)");
  mat.normalScale = float(m.normalTexture.scale);
  if (!std::isfinite(mat.normalScale)) {
    warnings.push_back(who + ": normalTexture scale is not finite; using 1");
    mat.normalScale = 1.0f;
  }

  mat.alpha = pbr.baseColorFactor.size() >= 4 ? float(pbr.baseColorFactor[3]) : 1.0f;
  if (!(mat.alpha >= 0.0f && mat.alpha <= 1.0f)) {
    warnings.push_back(who + ": baseColorFactor alpha outside [0, 1] is clamped to it");
    mat.alpha = std::isnan(mat.alpha) ? 1.0f : std::clamp(mat.alpha, 0.0f, 1.0f);
  }
  mat.alphaCutoff = float(m.alphaCutoff);
  if (!std::isfinite(mat.alphaCutoff)) mat.alphaCutoff = 0.5f;
  if (m.alphaMode == "MASK") {
    mat.alphaMode = AlphaMode::Mask;
  } else if (m.alphaMode == "BLEND") {
    mat.alphaMode = AlphaMode::Blend;
  } else if (m.alphaMode != "OPAQUE" && !m.alphaMode.empty()) {
    warnings.push_back(who + ": unknown alphaMode '" + m.alphaMode + "'; rendered opaque");
  }
  return mat;
}

}  // namespace tessera
