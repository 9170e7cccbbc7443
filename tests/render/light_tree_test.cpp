// Light selection by a light tree (light_tree.h, lights.h): the probabilities
// of all lights sum to 1 at any point that some light can reach, sampling
// draws each light with the probability pmf() reports (bit for bit, and by a
// chi-square test of 1e6 draws), a light that can shine on a point is never
// given probability 0, and images made with the tree agree in the mean with
// power selection while near lights get the samples they deserve.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "render/light_tree.h"
#include "render/lights.h"
#include "render/path_wave.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "one_path_reference.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

// Emissive triangles of random size, orientation and power (one- and
// two-sided), a point, a spot and a directional light, and optionally a sky.
std::unique_ptr<Scene> manyLightsScene(int count, bool withSky, uint32_t seed = 5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  SceneBuilder b;
  for (int i = 0; i < count; ++i) {
    Material m;
    m.kdFactor = Color(0.0f);
    m.emission = Color(std::pow(10.0f, 2.0f * (0.5f * u(rng) + 0.5f)));
    m.doubleSided = i % 3 == 0;
    const uint32_t id = b.addMaterial(m);
    const vec3 c(3.0f * u(rng), 1.5f + u(rng), 3.0f * u(rng));
    const float s = 0.05f + 0.2f * (0.5f * u(rng) + 0.5f);
    b.addMesh({c + s * vec3(u(rng), u(rng), u(rng)), c + s * vec3(u(rng), u(rng), u(rng)), c + s * vec3(u(rng), u(rng), u(rng))},
              {}, {}, {0, 1, 2}, id);
  }
  Material floor;
  floor.kdFactor = Color(0.5f);
  b.addQuad(vec3(-4, 0, 4), vec3(8, 0, 0), vec3(0, 0, -8), b.addMaterial(floor));
  PunctualLight point;
  point.position = vec3(0.5f, 0.8f, -0.5f);
  point.intensity = Color(2.0f);
  b.addPunctualLight(point);
  PunctualLight spot;
  spot.type = PunctualType::Spot;
  spot.position = vec3(-1.0f, 2.0f, 1.0f);
  spot.direction = glm::normalize(vec3(0.2f, -1.0f, 0.1f));
  spot.cosInner = 0.95f;
  spot.cosOuter = 0.8f;
  spot.intensity = Color(20.0f);
  b.addPunctualLight(spot);
  PunctualLight sun;
  sun.type = PunctualType::Directional;
  sun.direction = glm::normalize(vec3(0.3f, -1.0f, 0.2f));
  sun.intensity = Color(0.3f);
  b.addPunctualLight(sun);
  if (withSky) b.setEnvironment(Environment::constant(Color(0.2f)));
  Camera cam;
  cam.position = vec3(0, 1.2f, 4.0f);
  cam.yfov = 1.0f;
  b.setCamera(cam);
  return b.build();
}

vec3 randomDirection(std::mt19937& rng) {
  std::normal_distribution<float> g;
  return glm::normalize(vec3(g(rng), g(rng), g(rng)));
}

// The four-lane kernel that sample() and pmf() weigh nodes with gives, lane
// by lane, the bits of the one-node importance(): over random bounds and
// points, with points inside boxes and at their centres, cones that are
// everything, a direction or anything between, powers of zero, denormal and
// near FLT_MAX, receivers with and without a normal, and empty lanes.
TEST(LightTree, FourLanesAreTheBitsOfOneNodeAtATime) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  auto unit = [&] {
    for (;;) {
      const vec3 v(u(rng), u(rng), u(rng));
      if (glm::dot(v, v) > 1e-4f && glm::dot(v, v) <= 1.0f) return glm::normalize(v);
    }
  };
  const float powers[] = {0.0f, 1e-40f, 1e-20f, 1.0f, 3.0e38f};
  const float cones[] = {-1.0f, 1.0f, 0.0f, 0.999f};
  uint64_t compared = 0, positive = 0;
  for (int round = 0; round < 20000; ++round) {
    LightBounds b[4];
    const LightBounds* four[4];
    for (int i = 0; i < 4; ++i) {
      const vec3 c(3.0f * u(rng), 3.0f * u(rng), 3.0f * u(rng));
      const vec3 half = round % 7 == 0 ? vec3(0.0f) : vec3(std::abs(u(rng)), std::abs(u(rng)), std::abs(u(rng)));
      b[i].lo = c - half;
      b[i].hi = c + half;
      b[i].axis = unit();
      b[i].cosThetaO = round % 5 == 4 ? u(rng) : cones[size_t(rng() % 4)];
      b[i].cosThetaE = round % 3 == 0 ? 0.0f : std::abs(u(rng));  // theta_e <= pi/2, as every light has
      b[i].power = round % 4 == 0 ? powers[size_t(rng() % 5)] : 0.5f + std::abs(u(rng));
      b[i].twoSided = rng() % 2 == 0;
      four[i] = round % 11 == 3 && i == 2 ? nullptr : &b[i];
    }
    const int where = round % 6;
    // Anywhere, inside the first box, at its centre, on a corner.
    const vec3 x = where == 1 ? 0.5f * (b[0].lo + b[0].hi) + 0.1f * (b[0].hi - b[0].lo)
                   : where == 2 ? 0.5f * (b[0].lo + b[0].hi)
                   : where == 3 ? b[0].hi
                                : vec3(4.0f * u(rng), 4.0f * u(rng), 4.0f * u(rng));
    const vec3 n = round % 2 == 0 ? vec3(0.0f) : unit();
    float lanes[4];
    LightTree::importance4(four, x, n, lanes);
    for (int i = 0; i < 4; ++i) {
      const float one = four[i] ? LightTree::importance(b[i], x, n) : 0.0f;
      uint32_t a, c;
      std::memcpy(&a, &lanes[i], 4);
      std::memcpy(&c, &one, 4);
      ASSERT_EQ(a, c) << "round " << round << " lane " << i << ": " << lanes[i] << " vs " << one;
      ASSERT_TRUE(std::isfinite(lanes[i]) && lanes[i] >= 0.0f);
      ++compared;
      positive += one > 0.0f;
    }
  }
  // The cases above are not all zero: the kernel is compared where it weighs.
  EXPECT_GT(positive, compared / 4);
}

TEST(LightTree, SelectionProbabilitiesSumToOneEverywhere) {
  const auto scene = manyLightsScene(60, true);
  const LightSet& lights = scene->lights();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  for (int i = 0; i < 300; ++i) {
    const vec3 x(u(rng), 0.5f * u(rng) + 1.0f, u(rng));
    const vec3 n = i % 4 == 0 ? vec3(0.0f) : randomDirection(rng);
    double sum = 0.0;
    for (uint32_t t = 0; t < scene->triangles.size(); ++t) sum += lights.treeSelectionProbabilityOfTriangle(*scene, t, x, n);
    for (size_t p = 0; p < scene->punctualLights.size(); ++p) sum += lights.treeSelectionProbabilityOfPunctual(*scene, p, x, n);
    // The sky's share is the same from every point: its pdf over a pdf of 1.
    sum += lights.pdfEnvironment(*scene, 1.0f, LightSelection::Tree);
    EXPECT_NEAR(sum, 1.0, 1e-5) << "at (" << x.x << ", " << x.y << ", " << x.z << ")";
  }
}

TEST(LightTree, ALightBrighterThanFloatsHoldKeepsItsShare) {
  // Power selection keeps a light of finite but huge intensity finite
  // (lights.cpp, floatProduct); the tree, which holds powers in float, must too.
  SceneBuilder b;
  Material m;
  m.kdFactor = Color(0.0f);
  m.emission = Color(1.0f);
  b.addQuad(vec3(-1, 2, -1), vec3(2, 0, 0), vec3(0, 0, 2), b.addMaterial(m));
  PunctualLight huge;
  huge.position = vec3(0, 3, 0);
  huge.intensity = Color(1e38f);
  b.addPunctualLight(huge);
  const auto scene = b.build();
  const vec3 x(0.2f, 0.0f, 0.1f), n(0, 1, 0);
  const float pHuge = scene->lights().treeSelectionProbabilityOfPunctual(*scene, 0, x, n);
  EXPECT_GT(pHuge, 0.99f);
  EXPECT_TRUE(std::isfinite(pHuge));
  double sum = pHuge;
  for (uint32_t t = 0; t < scene->triangles.size(); ++t) sum += scene->lights().treeSelectionProbabilityOfTriangle(*scene, t, x, n);
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

TEST(LightTree, SamplingDrawsEachLightWithItsPmf) {
  // A tree over random lights, seen from points near and far, with and without a normal.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<LightBounds> lights;
  for (int i = 0; i < 40; ++i) {
    LightBounds b;
    const vec3 c(3.0f * u(rng), 3.0f * u(rng), 3.0f * u(rng));
    b.lo = c - vec3(0.1f);
    b.hi = c + vec3(0.1f);
    b.axis = randomDirection(rng);
    b.cosThetaO = i % 5 == 0 ? -1.0f : 1.0f;
    b.cosThetaE = 0.0f;
    b.power = std::pow(10.0f, 2.0f * (0.5f * u(rng) + 0.5f));
    b.twoSided = i % 2 == 0;
    lights.push_back(b);
  }
  lights[7].power = 0.0f;  // left out: probability 0
  const LightTree tree(lights);
  const std::vector<std::pair<vec3, vec3>> points = {
      {vec3(0.0f), vec3(0.0f)}, {vec3(2.5f, 0.3f, -1.0f), glm::normalize(vec3(0.2f, 1.0f, 0.1f))}, {vec3(20, 5, 0), vec3(0.0f)}};
  constexpr int kDraws = 1000000;
  for (const auto& [x, n] : points) {
    std::vector<double> observed(lights.size() + 1, 0.0), expected(lights.size() + 1, 0.0);
    double total = 0.0;
    for (uint32_t i = 0; i < lights.size(); ++i) {
      expected[i] = double(tree.pmf(x, n, i)) * kDraws;
      total += tree.pmf(x, n, i);
    }
    EXPECT_NEAR(total, 1.0, 1e-5);
    EXPECT_EQ(tree.pmf(x, n, 7), 0.0f);
    std::mt19937 draws(17);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int k = 0; k < kDraws; ++k) {
      const LightTree::Choice c = tree.sample(x, n, std::min(unit(draws), kOneMinusEpsilon));
      if (c.light < 0) {
        observed.back() += 1.0;  // a failed draw: its expected count is 0
        continue;
      }
      observed[size_t(c.light)] += 1.0;
      // The probability a draw reports is pmf()'s for the same light, to the bit.
      if (k < 2000) {
        ASSERT_EQ(c.pmf, tree.pmf(x, n, uint32_t(c.light)));
      }
    }
    const stats::Chi2Result r = stats::chi2Test(observed, expected, stats::sidakAlpha(0.01, 3));
    EXPECT_TRUE(r.passed) << r.report;
  }
}

TEST(LightTree, ALightThatCanShineOnAPointIsNeverGivenZero) {
  // One-sided triangles facing every way: wherever a point lies in front of a
  // triangle (some corner sees its front), the tree must give it probability > 0.
  const auto scene = manyLightsScene(80, false, 9);
  const LightSet& lights = scene->lights();
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  size_t checked = 0, zero = 0;
  for (int i = 0; i < 200; ++i) {
    const vec3 x(u(rng), 0.5f * u(rng) + 1.0f, u(rng));
    const vec3 n = randomDirection(rng);
    for (uint32_t t = 0; t < scene->triangles.size(); ++t) {
      const Material& m = scene->materials[scene->triangles[t].material];
      if (!m.isEmissive()) continue;
      const SurfacePoint c = scene->emitterPoint(t, 1.0f / 3.0f, 1.0f / 3.0f);
      bool canShine = m.doubleSided;
      for (uint32_t v : scene->triangles[t].v) canShine = canShine || glm::dot(c.ng, x - scene->positions[v]) > 1e-4f;
      // ... and the receiver can face it (either side of n: glass transmits).
      ++checked;
      const float p = lights.treeSelectionProbabilityOfTriangle(*scene, t, x, n);
      if (p == 0.0f) ++zero;
      if (canShine) {
        EXPECT_GT(p, 0.0f) << "triangle " << t << " shines on the point but has probability 0";
      }
    }
  }
  EXPECT_GT(checked, 10000u);
  EXPECT_GT(zero, 100u) << "some triangles face away and are skipped: the test means something";
}

TEST(LightTree, LightSampleAndPdfAgreeUnderTreeSelection) {
  const auto scene = manyLightsScene(30, true);
  const LightSet& lights = scene->lights();
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  size_t triangles = 0;
  for (int i = 0; i < 20000; ++i) {
    const vec3 x(4.0f * unit(rng) - 2.0f, 0.01f, 4.0f * unit(rng) - 2.0f);
    const vec3 n(0, 1, 0);
    const auto s = lights.sample(*scene, x, std::min(unit(rng), kOneMinusEpsilon), vec2(unit(rng), unit(rng)),
                                 LightSelection::Tree, n);
    if (!s || s->isDelta || !std::isfinite(s->distance)) continue;
    // The sampled triangle: the one whose plane holds the point, facing its way.
    for (uint32_t t = 0; t < scene->triangles.size(); ++t) {
      const SurfacePoint e = scene->emitterPoint(t, 1.0f / 3.0f, 1.0f / 3.0f);
      if (!scene->materials[scene->triangles[t].material].isEmissive() || glm::dot(e.ng, e.ng) == 0.0f) continue;
      if (std::abs(glm::dot(e.ng, s->point - e.p)) > 1e-5f || glm::dot(e.ng, s->normal) < 0.999f) continue;
      const float pdf = lights.pdfTriangle(*scene, t, x, s->point, s->normal, LightSelection::Tree, n);
      ASSERT_NEAR(pdf, s->pdf, 1e-4f * s->pdf) << "triangle " << t;
      ++triangles;
      break;
    }
  }
  EXPECT_GT(triangles, 500u);  // enough of the checks above ran
}

// A floor under a crowd of small lights close to it and one bright light far
// away (the suite's near_lights in miniature).
std::unique_ptr<Scene> nearLightsScene() {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  SceneBuilder b;
  Material floor;
  floor.kdFactor = Color(0.6f);
  b.addQuad(vec3(-5, 0, 5), vec3(10, 0, 0), vec3(0, 0, -10), b.addMaterial(floor));
  Material near;
  near.kdFactor = Color(0.0f);
  near.emission = Color(30.0f);
  near.doubleSided = true;
  const uint32_t nearId = b.addMaterial(near);
  for (int i = 0; i < 40; ++i) {
    const vec3 c(u(rng), 0.2f + 0.1f * u(rng), u(rng) - 1.0f);
    b.addMesh({c + vec3(0.03f, 0, 0), c + vec3(0, 0.03f, 0), c + vec3(0, 0, 0.03f)}, {}, {}, {0, 1, 2}, nearId);
  }
  Material far;
  far.kdFactor = Color(0.0f);
  far.emission = Color(400.0f);
  b.addQuad(vec3(-1, 6, -20), vec3(2, 0, 0), vec3(0, 2, 0.5f), b.addMaterial(far));
  Camera cam;
  cam.position = vec3(0, 0.9f, 1.6f);
  cam.forward = glm::normalize(vec3(0, -0.9f, -2.8f));
  cam.up = glm::normalize(glm::cross(glm::cross(cam.forward, vec3(0, 1, 0)), cam.forward));
  cam.right = glm::cross(cam.forward, cam.up);
  b.setCamera(cam);
  return b.build();
}

struct Image {
  std::vector<double> mean, var;
};

Image render(const Scene& scene, LightSelection selection, uint32_t spp, uint64_t seed) {
  RenderSettings s;
  s.width = s.height = 24;
  s.spp = spp;
  s.seed = seed;
  s.sampler = SamplerKind::Independent;
  s.integrator.lightSelection = selection;
  const Film film = renderImage(scene, s, 8, 0);
  EXPECT_EQ(film.nonFinite(), 0u);
  Image img;
  for (size_t i = 0; i < film.sums().size(); ++i) {
    const double c = film.counts()[i / 3], m = film.sums()[i] / c;
    img.mean.push_back(m);
    img.var.push_back(std::max(0.0, (film.sumSquares()[i] - c * m * m) / (c - 1.0)) / c);
  }
  return img;
}

TEST(LightTree, ImagesAgreeWithPowerSelectionAndNearLightsGetTheirSamples) {
  for (const bool near : {false, true}) {
    SCOPED_TRACE(near ? "near lights, one far" : "many lights, a sky, delta lights");
    const auto scene = near ? nearLightsScene() : manyLightsScene(50, true);
    const Image power = render(*scene, LightSelection::Power, 64, 1), tree = render(*scene, LightSelection::Tree, 64, 2);
    // The whole image's mean, per channel: z within 4.5 (fixed seeds).
    for (int k = 0; k < 3; ++k) {
      double mp = 0, vp = 0, mt = 0, vt = 0;
      const double n = double(power.mean.size() / 3);
      for (size_t i = size_t(k); i < power.mean.size(); i += 3) {
        mp += power.mean[i];
        vp += power.var[i];
        mt += tree.mean[i];
        vt += tree.var[i];
      }
      EXPECT_LT(std::abs(stats::zScore(mp / n, vp / (n * n), mt / n, vt / (n * n))), 4.5) << "channel " << k;
    }
    // Near the camera's lights the tree's estimate is far less noisy: its
    // relMSE against a converged power-selection render (whose own noise is
    // a fiftieth of that) is under half of power selection's at equal spp.
    if (near) {
      const Image reference = render(*scene, LightSelection::Power, 4096, 7);
      auto relMse = [&](const Image& im) {
        double e = 0;
        for (size_t i = 0; i < im.mean.size(); ++i) {
          const double d = im.mean[i] - reference.mean[i];
          e += d * d / (reference.mean[i] * reference.mean[i] + 0.01);
        }
        return e / double(im.mean.size());
      };
      EXPECT_LT(relMse(tree), 0.5 * relMse(power)) << "power " << relMse(power) << ", tree " << relMse(tree);
    }
  }
}

TEST(LightTree, TileSumsAreTheBitsOfOnePathAtATime) {
  const auto scene = manyLightsScene(40, true);
  RenderSettings s;
  s.width = 16;
  s.height = 12;
  s.seed = 3;
  s.integrator.lightSelection = LightSelection::Tree;
  const Camera camera = cameraFor(*scene, s);
  const TileRect rect{0, 0, 16, 12};
  const TileResult wave = renderTile(*scene, camera, s, rect, SampleRange{0, 6});
  const TileResult alone = onePathAtATime(*scene, camera, s, rect, SampleRange{0, 6});
  ASSERT_EQ(wave.sum.size(), alone.sum.size());
  EXPECT_EQ(std::memcmp(wave.sum.data(), alone.sum.data(), alone.sum.size() * sizeof(double)), 0);
  EXPECT_EQ(wave.counters.rays.occluded, alone.counters.rays.occluded);
}

}  // namespace
}  // namespace tessera
