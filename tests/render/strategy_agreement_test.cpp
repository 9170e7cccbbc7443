// The three strategies are three unbiased estimators of the same image (seed
// DIGEST items 2-4), so with full global illumination they must agree in the
// mean, and MIS must be about as good as the better single technique
// wherever one of them is hopeless (Veach & Guibas 1995).
//
// Scenes (32 x 32, SamplerKind::Independent so that variances add up):
//  1. small bright light: an open box (floor and three walls) lit by a
//     0.2 m square ceiling-height emitter of radiance 60: BRDF sampling rarely
//     finds it, light sampling is the right technique;
//  2. large light over a glossy plate: a 2 m x 2 m emitter above a Phong
//     plate (kd 0.05, ks 0.8, exponent 300, the extras.phong kind), seen in
//     its reflection: light sampling rarely lands in the narrow lobe, BRDF
//     sampling is the right technique.
//
// Agreement: each strategy renders with its own seed (independent images),
// and for every pair we z-test the difference of the region means (the 4 x 4
// grid of 8 x 8 pixel regions, and the whole image) against the sum of their
// variances, sum(varianceOfMean) / N^2 per region. 17 regions x 3 channels x
// 3 pairs = 153 tests per scene at |z| < 4.75 (two-sided p = 2e-6 each, 3e-4
// per scene together).
//
// Efficiency: relMSE = mean over pixels and channels of (m - ref)^2 /
// (ref^2 + 0.01) against a reference rendered by mis with 16x the samples and
// another seed. At equal spp mis must stay within 1.25x of the better
// single strategy, and the worse single strategy must be clearly worse than
// mis (at least 2x): otherwise the scene would not discriminate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "render/render.h"
#include "render/scene_builder.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSize = 32;
constexpr int kRegion = 8;
constexpr double kAgreementSigmas = 4.75;

// The project's look-at camera with +Y up.
Camera lookAt(const vec3& position, const vec3& target, float yfov) {
  return Camera::lookAt(position, target, vec3(0, 1, 0), yfov);
}

Material diffuse(const Color& kd) {
  Material m;
  m.kdFactor = kd;
  m.ksConstant = Color(0.0f);
  return m;
}

Material emitter(const Color& Le) {
  Material m;
  m.kdFactor = Color(0.0f);
  m.emission = Le;
  return m;
}

// Scene 1: an open box, 2 m on a side, its front and ceiling missing, with a
// small bright emitter just below the ceiling line, facing down.
std::unique_ptr<Scene> smallLightScene() {
  SceneBuilder b;
  const uint32_t white = b.addMaterial(diffuse(Color(0.7f)));
  const uint32_t red = b.addMaterial(diffuse(Color(0.7f, 0.2f, 0.2f)));
  const uint32_t green = b.addMaterial(diffuse(Color(0.2f, 0.7f, 0.2f)));
  b.addQuad(vec3(-1, 0, 1), vec3(2, 0, 0), vec3(0, 0, -2), white);   // floor, +Y
  b.addQuad(vec3(-1, 0, -1), vec3(2, 0, 0), vec3(0, 2, 0), white);   // back wall, +Z
  b.addQuad(vec3(-1, 0, 1), vec3(0, 0, -2), vec3(0, 2, 0), red);     // left wall, +X
  b.addQuad(vec3(1, 0, -1), vec3(0, 0, 2), vec3(0, 2, 0), green);    // right wall, -X
  // 0.2 m square at y = 1.8, facing -Y: cross((0.2,0,0), (0,0,0.2)) = (0,-0.04,0).
  b.addQuad(vec3(-0.1f, 1.8f, -0.1f), vec3(0.2f, 0, 0), vec3(0, 0, 0.2f), b.addMaterial(emitter(Color(60.0f))));
  b.setCamera(lookAt(vec3(0, 1.0f, 3.2f), vec3(0, 0.6f, 0), 0.65f));  // the emitter is just out of view
  return b.build();
}

// Scene 2: a glossy Phong plate under a large emitter, seen in reflection.
std::unique_ptr<Scene> glossyPlateScene() {
  SceneBuilder b;
  Material plate;
  plate.kdFactor = Color(0.05f);
  plate.ksConstant = Color(0.8f);
  plate.exponent = 300.0f;
  b.addQuad(vec3(-2, 0, 2), vec3(4, 0, 0), vec3(0, 0, -4), b.addMaterial(plate));  // +Y
  // 2 m x 2 m at y = 1, facing -Y.
  b.addQuad(vec3(-1, 1, -1), vec3(2, 0, 0), vec3(0, 0, 2), b.addMaterial(emitter(Color(2.0f, 1.5f, 1.0f))));
  b.setCamera(lookAt(vec3(0, 0.9f, 3.0f), vec3(0, 0, 1.2f), 0.8f));
  return b.build();
}

RenderSettings settingsFor(Strategy s, uint32_t spp, uint64_t seed, TriangleSampling t) {
  RenderSettings r;
  r.width = r.height = kSize;
  r.spp = spp;
  r.seed = seed;
  r.sampler = SamplerKind::Independent;
  r.integrator.strategy = s;
  r.integrator.triangleSampling = t;
  return r;
}

struct Rendered {
  std::string name;
  std::vector<double> mean, var;  // 3 per pixel
};

Rendered renderWith(const Scene& scene, Strategy s, uint32_t spp, uint64_t seed,
                    TriangleSampling t = TriangleSampling::Area) {
  const Film film = renderImage(scene, settingsFor(s, spp, seed, t), 16, 0);
  EXPECT_EQ(film.nonFinite(), 0u) << strategyName(s);
  Rendered r;
  r.name = std::string(strategyName(s)) + (t == TriangleSampling::Area ? "" : " (solid angle)");
  const size_t n = film.sums().size();
  r.mean.resize(n);
  r.var.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double c = film.counts()[i / 3];
    r.mean[i] = film.sums()[i] / c;
    r.var[i] = std::max(0.0, (film.sumSquares()[i] - c * r.mean[i] * r.mean[i]) / (c - 1.0)) / c;
  }
  return r;
}

struct RegionZ {
  double z;
  std::string where;
};

// z statistics of the region means of a - b: the 8 x 8 pixel regions and the whole image.
std::vector<RegionZ> regionZScores(const Rendered& a, const Rendered& b) {
  std::vector<RegionZ> out;
  auto test = [&](int x0, int y0, int x1, int y1, const std::string& label) {
    for (int k = 0; k < 3; ++k) {
      double ma = 0, va = 0, mb = 0, vb = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const size_t i = (size_t(y) * kSize + x) * 3 + k;
          ma += a.mean[i];
          va += a.var[i];
          mb += b.mean[i];
          vb += b.var[i];
        }
      const double n = double(x1 - x0) * (y1 - y0);
      std::ostringstream where;
      where << a.name << " vs " << b.name << ", " << label << ", channel " << k << ": " << ma / n << " vs "
            << mb / n;
      out.push_back({stats::zScore(ma / n, va / (n * n), mb / n, vb / (n * n)), where.str()});
    }
  };
  for (int y = 0; y < kSize; y += kRegion)
    for (int x = 0; x < kSize; x += kRegion)
      test(x, y, x + kRegion, y + kRegion, "region (" + std::to_string(x) + ", " + std::to_string(y) + ")");
  test(0, 0, kSize, kSize, "whole image");
  return out;
}

void expectAgreement(const std::vector<Rendered>& images) {
  int tests = 0;
  for (size_t i = 0; i < images.size(); ++i)
    for (size_t j = i + 1; j < images.size(); ++j)
      for (const RegionZ& r : regionZScores(images[i], images[j])) {
        ++tests;
        EXPECT_LT(std::abs(r.z), kAgreementSigmas) << r.where << " (z = " << r.z << ")";
      }
  EXPECT_EQ(tests, 3 * 17 * 3);
}

double relMSE(const Rendered& image, const Rendered& reference) {
  double sum = 0.0;
  for (size_t i = 0; i < image.mean.size(); ++i) {
    const double d = image.mean[i] - reference.mean[i];
    sum += d * d / (reference.mean[i] * reference.mean[i] + 0.01);
  }
  return sum / double(image.mean.size());
}

struct Efficiency {
  double bsdf, light, mis;
};

Efficiency compareEfficiency(const Scene& scene, uint32_t spp) {
  const Rendered reference = renderWith(scene, Strategy::Mis, 16 * spp, 9001);
  return {relMSE(renderWith(scene, Strategy::Bsdf, spp, 71), reference),
          relMSE(renderWith(scene, Strategy::Light, spp, 72), reference),
          relMSE(renderWith(scene, Strategy::Mis, spp, 73), reference)};
}

std::string describe(const Efficiency& e) {
  std::ostringstream out;
  out << "relMSE bsdf " << e.bsdf << ", light " << e.light << ", mis " << e.mis;
  return out.str();
}

// ---------------------------------------------------------------------------

TEST(StrategyAgreement, SmallBrightLightAllStrategiesAgreeInTheMean) {
  const auto scene = smallLightScene();
  expectAgreement({renderWith(*scene, Strategy::Bsdf, 256, 1), renderWith(*scene, Strategy::Light, 64, 2),
                   renderWith(*scene, Strategy::Mis, 64, 3)});
}

TEST(StrategyAgreement, GlossyPlateUnderLargeLightAllStrategiesAgreeInTheMean) {
  const auto scene = glossyPlateScene();
  expectAgreement({renderWith(*scene, Strategy::Bsdf, 64, 4), renderWith(*scene, Strategy::Light, 256, 5),
                   renderWith(*scene, Strategy::Mis, 64, 6)});
}

// Sampling triangles by solid angle changes the light technique's pdf and so
// both MIS weights: the means must stay those of BRDF sampling, which knows
// nothing of it.
TEST(StrategyAgreement, SmallBrightLightSolidAngleSamplingAgreesWithBsdfSampling) {
  const auto scene = smallLightScene();
  expectAgreement({renderWith(*scene, Strategy::Bsdf, 256, 1),
                   renderWith(*scene, Strategy::Light, 64, 12, TriangleSampling::SolidAngle),
                   renderWith(*scene, Strategy::Mis, 64, 13, TriangleSampling::SolidAngle)});
}

TEST(StrategyAgreement, GlossyPlateUnderLargeLightSolidAngleSamplingAgreesWithBsdfSampling) {
  const auto scene = glossyPlateScene();
  expectAgreement({renderWith(*scene, Strategy::Bsdf, 64, 4),
                   renderWith(*scene, Strategy::Light, 256, 15, TriangleSampling::SolidAngle),
                   renderWith(*scene, Strategy::Mis, 64, 16, TriangleSampling::SolidAngle)});
}

TEST(StrategyEfficiency, SmallBrightLightMisIsAsGoodAsLightSampling) {
  const auto scene = smallLightScene();
  const Efficiency e = compareEfficiency(*scene, 16);
  EXPECT_LE(e.mis, 1.25 * std::min(e.bsdf, e.light)) << describe(e);
  EXPECT_GE(e.bsdf, 2.0 * e.mis) << "BRDF sampling should be hopeless here; " << describe(e);
}

TEST(StrategyEfficiency, GlossyPlateMisIsAsGoodAsBsdfSampling) {
  const auto scene = glossyPlateScene();
  const Efficiency e = compareEfficiency(*scene, 16);
  EXPECT_LE(e.mis, 1.25 * std::min(e.bsdf, e.light)) << describe(e);
  EXPECT_GE(e.light, 2.0 * e.mis) << "light sampling should be poor here; " << describe(e);
}

}  // namespace
}  // namespace tessera
