// glTF pbrMetallicRoughness -> the seed's Phong BRDF (CONTRACT "Materials"):
// the extremes of the mapping, energy conservation over a grid of
// parameters, and the roughness -> exponent rule.
#include "render/gltf_material.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include <string>
#include <vector>

namespace tessera {
namespace {

// The BRDF a material gives where its base colour texture reads `texture`
// (material.h: kd = kdFactor B, ks = ksConstant + ksTint B).
PhongBrdf brdfOf(const Material& m, Color texture = Color(1.0f)) {
  PhongBrdf b;
  b.kd = m.kdFactor * texture;
  b.ks = m.ksConstant + m.ksTint * texture;
  b.exponent = m.exponent;
  return b;
}

Material fromPbr(Color base, float metallic, float roughness) {
  PbrParameters p;
  p.baseColor = base;
  p.metallic = metallic;
  p.roughness = roughness;
  return phongFromMetallicRoughness(p);
}

const Color kBaseColors[] = {Color(0.8f, 0.5f, 0.2f), Color(1.0f), Color(0.0f), Color(0.123f, 0.999f, 0.5f)};

TEST(PbrToPhong, MetallicZeroRoughnessOneIsExactlyLambertianWithKdBaseColor) {
  for (const Color& b : kBaseColors) {
    const Material m = fromPbr(b, 0.0f, 1.0f);
    EXPECT_EQ(m.kdFactor, b);
    EXPECT_EQ(m.ksConstant, Color(0.0f));
    EXPECT_EQ(m.ksTint, Color(0.0f));
    EXPECT_EQ(m.exponent, 0.0f);
    // With a base colour texture too: kd = factor x texture, ks = 0.
    const Color tex(0.5f, 0.25f, 1.0f);
    const PhongBrdf brdf = brdfOf(m, tex);
    EXPECT_EQ(brdf.kd, b * tex);
    EXPECT_EQ(brdf.ks, Color(0.0f));
  }
}

TEST(PbrToPhong, MetallicOneGivesKdZeroAndKsBaseColor) {
  for (const Color& b : kBaseColors)
    for (float r : {0.0f, 0.3f, 0.7f, 1.0f}) {
      const PhongBrdf brdf = brdfOf(fromPbr(b, 1.0f, r));
      EXPECT_EQ(brdf.kd, Color(0.0f)) << "roughness " << r;
      EXPECT_EQ(brdf.ks, b) << "roughness " << r;
      EXPECT_EQ(brdf.exponent, phongExponentFromRoughness(r));
    }
}

TEST(PbrToPhong, SmoothDielectricHasFourPercentSpecular) {
  // f = 0.04 (1 - r): a polished dielectric reflects 4%, keeps 96% diffuse.
  const Color b(0.5f, 0.6f, 0.7f);
  const PhongBrdf brdf = brdfOf(fromPbr(b, 0.0f, 0.0f));
  for (int c = 0; c < 3; ++c) {
    EXPECT_FLOAT_EQ(brdf.ks[c], 0.04f);
    EXPECT_FLOAT_EQ(brdf.kd[c], b[c] * 0.96f);
  }
  EXPECT_EQ(brdf.exponent, 1e4f);
}

TEST(PbrToPhong, KdPlusKsIsAtMostOneForBaseColorsUpToOne) {
  // Every channel over a grid of base colour, metallic and roughness (and
  // texture values, which multiply the base colour). kd + ks =
  // (1-m)(B + f - B f) + m B <= 1 exactly; in float it may round one ulp
  // above 1 at B = 1, never more (three products and two sums: 4 ulps).
  for (int bi = 0; bi <= 20; ++bi)
    for (int mi = 0; mi <= 20; ++mi)
      for (int ri = 0; ri <= 20; ++ri) {
        const float b = bi / 20.0f, m = mi / 20.0f, r = ri / 20.0f;
        const Material mat = fromPbr(Color(b, 1.0f - b, 1.0f), m, r);
        for (float tex : {1.0f, 0.5f}) {
          const PhongBrdf brdf = brdfOf(mat, Color(tex));
          for (int c = 0; c < 3; ++c) {
            ASSERT_GE(brdf.kd[c], 0.0f);
            ASSERT_GE(brdf.ks[c], 0.0f);
            ASSERT_LE(brdf.kd[c] + brdf.ks[c], 1.0f + 4.0f * 0x1p-24f)
                << "B " << b << " m " << m << " r " << r << " channel " << c;
          }
        }
      }
}

TEST(PbrToPhong, ExponentGrowsMonotonicallyAsRoughnessFallsAndIsClampedAt1e4) {
  EXPECT_EQ(phongExponentFromRoughness(1.0f), 0.0f);
  // e = 2 / a^2 - 2, a = r^2: r = 0.5 gives a = 1/4, e = 30.
  EXPECT_FLOAT_EQ(phongExponentFromRoughness(0.5f), 30.0f);
  EXPECT_EQ(phongExponentFromRoughness(0.0f), 1e4f);
  float previous = phongExponentFromRoughness(1.0f);
  for (int i = 999; i >= 0; --i) {
    const float r = i / 1000.0f;
    const float e = phongExponentFromRoughness(r);
    ASSERT_LE(e, 1e4f) << "r " << r;
    ASSERT_GE(e, 0.0f);
    if (previous < 1e4f) {
      ASSERT_GT(e, previous) << "r " << r << ": the exponent must grow as roughness falls";
    } else {
      ASSERT_EQ(e, 1e4f) << "r " << r << ": once clamped, it stays at 1e4";
    }
    EXPECT_EQ(fromPbr(Color(0.5f), 0.3f, r).exponent, e);
    previous = e;
  }
  // The clamp sets in where 2 / r^4 - 2 = 1e4, r = (2 / 10002)^(1/4) = 0.1189.
  EXPECT_LT(phongExponentFromRoughness(0.125f), 1e4f);
  EXPECT_EQ(phongExponentFromRoughness(0.115f), 1e4f);
}

TEST(GltfMaterial, MetallicZeroRoughnessOneConvertsToLambertianWithoutWarnings) {
  tinygltf::Material g;
  g.name = "matte";
  g.pbrMetallicRoughness.baseColorFactor = {0.8, 0.5, 0.2, 1.0};
  g.pbrMetallicRoughness.metallicFactor = 0.0;
  g.pbrMetallicRoughness.roughnessFactor = 1.0;
  std::vector<std::string> warnings;
  const Material m = convertGltfMaterial(g, warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(m.kdFactor, Color(0.8f, 0.5f, 0.2f));
  EXPECT_EQ(brdfOf(m).ks, Color(0.0f));
  EXPECT_EQ(m.exponent, 0.0f);
}

TEST(GltfMaterial, DefaultPbrIsARoughMetalOfBaseColorOne) {
  // glTF defaults: baseColorFactor 1, metallicFactor 1, roughnessFactor 1.
  tinygltf::Material g;
  std::vector<std::string> warnings;
  const PhongBrdf brdf = brdfOf(convertGltfMaterial(g, warnings));
  EXPECT_EQ(brdf.kd, Color(0.0f));
  EXPECT_EQ(brdf.ks, Color(1.0f));
  EXPECT_EQ(brdf.exponent, 0.0f);
}

TEST(GltfMaterial, FactorsOutsideTheUnitRangeAreClampedWithAWarning) {
  struct Case {
    std::vector<double> base;
    double metallic, roughness;
    Color kd;  // with metallic 0, roughness 1: kd is the clamped base colour
    const char* word;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {{{-1.0, 0.5, 2.0, 1.0}, 0.0, 1.0, Color(0.0f, 0.5f, 1.0f), "baseColorFactor"},
                        {{1e39, nan, 0.5, 1.0}, 0.0, 1.0, Color(1.0f, 0.0f, 0.5f), "baseColorFactor"},
                        {{0.5, 0.5, 0.5, 1.0}, -0.5, 1.0, Color(0.5f), "metallicFactor"},
                        {{0.5, 0.5, 0.5, 1.0}, 0.0, 7.0, Color(0.5f), "roughnessFactor"}};
  for (const Case& c : cases) {
    tinygltf::Material g;
    g.name = "odd";
    g.pbrMetallicRoughness.baseColorFactor = c.base;
    g.pbrMetallicRoughness.metallicFactor = c.metallic;
    g.pbrMetallicRoughness.roughnessFactor = c.roughness;
    std::vector<std::string> warnings;
    const Material m = convertGltfMaterial(g, warnings);
    ASSERT_EQ(warnings.size(), 1u) << c.word;
    EXPECT_NE(warnings[0].find(c.word), std::string::npos) << warnings[0];
    EXPECT_TRUE(isFinite(m.kdFactor)) << c.word;
    EXPECT_EQ(m.kdFactor, c.kd) << c.word;
  }
}

// ---- KHR_materials_transmission, _ior and _volume (material.h's glass fields).

tinygltf::Value object(std::map<std::string, tinygltf::Value> members) { return tinygltf::Value(std::move(members)); }
tinygltf::Value number(double x) { return tinygltf::Value(x); }
tinygltf::Value rgb(double r, double g, double b) {
  return tinygltf::Value(tinygltf::Value::Array{number(r), number(g), number(b)});
}

tinygltf::Material glassGltf(double transmission, double metallic, double roughness) {
  tinygltf::Material g;
  g.name = "glass";
  g.pbrMetallicRoughness.baseColorFactor = {0.9, 0.8, 0.2, 1.0};
  g.pbrMetallicRoughness.metallicFactor = metallic;
  g.pbrMetallicRoughness.roughnessFactor = roughness;
  g.extensions["KHR_materials_transmission"] = object({{"transmissionFactor", number(transmission)}});
  return g;
}

TEST(GltfMaterial, TransmissionWithoutVolumeIsThinWalledGlassTintedByTheBaseColour) {
  std::vector<std::string> warnings;
  const Material m = convertGltfMaterial(glassGltf(1.0, 0.0, 0.25), warnings);
  EXPECT_TRUE(warnings.empty()) << warnings[0];
  EXPECT_TRUE(m.isGlass());
  EXPECT_EQ(m.transmission, 1.0f);
  EXPECT_EQ(m.ior, 1.5f) << "glTF's default";
  EXPECT_EQ(m.glassRoughness, 0.25f);
  EXPECT_TRUE(m.thinWalled);
  EXPECT_EQ(m.attenuation, Color(0.0f));
  EXPECT_EQ(m.transmissionTint, Color(0.9f, 0.8f, 0.2f));
}

TEST(GltfMaterial, MetalCoversTransmissionAsItCoversTheDiffuseBase) {
  std::vector<std::string> warnings;
  EXPECT_FLOAT_EQ(convertGltfMaterial(glassGltf(0.8, 0.5, 0.0), warnings).transmission, 0.4f);
  EXPECT_FALSE(convertGltfMaterial(glassGltf(1.0, 1.0, 0.0), warnings).isGlass());
  EXPECT_FALSE(convertGltfMaterial(glassGltf(0.0, 0.0, 0.0), warnings).isGlass());
  EXPECT_TRUE(warnings.empty());
}

TEST(GltfMaterial, IorAndVolumeGiveAnAbsorbingMedium) {
  tinygltf::Material g = glassGltf(1.0, 0.0, 0.0);
  g.extensions["KHR_materials_ior"] = object({{"ior", number(1.33)}});
  g.extensions["KHR_materials_volume"] =
      object({{"thicknessFactor", number(0.1)}, {"attenuationDistance", number(2.0)},
              {"attenuationColor", rgb(0.5, 1.0, 0.25)}});
  std::vector<std::string> warnings;
  const Material m = convertGltfMaterial(g, warnings);
  EXPECT_TRUE(warnings.empty()) << warnings[0];
  EXPECT_FLOAT_EQ(m.ior, 1.33f);
  EXPECT_FALSE(m.thinWalled);
  // Over attenuationDistance the medium keeps attenuationColor: exp(-sigma 2) = colour.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::exp(-m.attenuation[k] * 2.0f), Color(0.5f, 1.0f, 0.25f)[k], 1e-6f);
  EXPECT_EQ(m.attenuation.g, 0.0f);
}

TEST(GltfMaterial, VolumeOfThicknessZeroIsThinWalledAndUnattenuated) {
  tinygltf::Material g = glassGltf(1.0, 0.0, 0.0);
  g.extensions["KHR_materials_volume"] =
      object({{"attenuationDistance", number(1.0)}, {"attenuationColor", rgb(0.5, 0.5, 0.5)}});
  std::vector<std::string> warnings;
  const Material m = convertGltfMaterial(g, warnings);
  EXPECT_TRUE(m.thinWalled);
  EXPECT_EQ(m.attenuation, Color(0.0f));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("thicknessFactor"), std::string::npos) << warnings[0];
}

TEST(GltfMaterial, TransmissionTextureAndBadNumbersAreNamedInWarnings) {
  tinygltf::Material g = glassGltf(1.0, 0.0, 0.0);
  g.extensions["KHR_materials_transmission"] =
      object({{"transmissionFactor", number(1.0)}, {"transmissionTexture", object({{"index", tinygltf::Value(0)}})}});
  g.extensions["KHR_materials_ior"] = object({{"ior", number(0.5)}});
  std::vector<std::string> warnings;
  const Material m = convertGltfMaterial(g, warnings);
  EXPECT_EQ(m.ior, 1.5f);
  ASSERT_EQ(warnings.size(), 2u);
  std::string all = warnings[0] + "\n" + warnings[1];
  EXPECT_NE(all.find("transmissionTexture"), std::string::npos) << all;
  EXPECT_NE(all.find("ior"), std::string::npos) << all;
  EXPECT_EQ(all.find("not supported and is ignored"), std::string::npos) << "the extensions are read: " << all;
}

}  // namespace
}  // namespace tessera
