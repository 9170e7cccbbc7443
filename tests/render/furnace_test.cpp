// Furnace tests of the integrator (seed DIGEST items 1-4): scenes whose
// radiance is known exactly, for every strategy.
//
// (a) A Lambertian sphere of albedo a in a uniform sky of radiance 1: every
//     point sees the whole sky over its hemisphere (a convex surface never
//     sees itself), so L = a / pi * pi * 1 = a on the sphere. The sky is
//     Environment::constant, or a probe of ones in either mapping, whose
//     importance sampling (seed item 13: luminance x texel solid angle,
//     sin(theta) for latlong, sin(theta)/theta for angular) light sampling
//     and MIS must get exactly right for the answer to stay a.
// (b) The inside of a closed sphere whose walls emit Le = 0.5 and reflect
//     with albedo a = 0.5: L = Le + a L everywhere, so L = Le / (1 - a) = 1.
//     This needs every bounce, Russian roulette and (for mis) the MIS weights
//     of the emission found by BRDF-sampled rays.
//
// Tolerances: the estimate is the mean over pixels of i.i.d. samples
// (SamplerKind::Independent), so its variance is the sum of the per-pixel
// variances of the mean over N^2. We accept |mean - expected| < 4.5 sigma
// (two-sided normal p = 7e-6 per check; with about a hundred independent
// checks in this file, under 1e-3 for all of them together), plus two deterministic allowances that are computed, not
// tuned:
//  - float rounding of the per-sample arithmetic, 1e-5 relative;
//  - the tessellation: addSphere interpolates vertex normals, and a sampled
//    direction above the shading normal's horizon but below the facet's is
//    wasted (fr = 0 there, seed item 11). For a shading normal tilted by
//    delta from the facet normal that loses the fraction (1 - cos delta) / 2
//    of the cosine-weighted hemisphere (the sliver between a half disk and a
//    half ellipse of semi-axis cos delta, projected onto the tangent disk).
//    With delta_max measured on the mesh this bounds a one-sided bias:
//    (a) a (1 - f) <= E[L] <= a, (b) 1 / (1 + f) <= E[L] <= 1.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "render/render.h"
#include "render/scene_builder.h"

namespace tessera {
namespace {

constexpr double kSigmas = 4.5;          // see the header comment
constexpr double kRoundingRelative = 1e-5;

struct FurnaceCase {
  Strategy strategy;
  MisHeuristic heuristic;
  int rrStartDepth;
  std::string name;
  TriangleSampling triangles = TriangleSampling::Area;
};

std::vector<FurnaceCase> allStrategies() {
  return {
      {Strategy::Bsdf, MisHeuristic::Balance, 3, "bsdf"},
      {Strategy::Light, MisHeuristic::Balance, 3, "light"},
      {Strategy::Mis, MisHeuristic::Balance, 3, "mis_balance"},
      {Strategy::Mis, MisHeuristic::Power, 3, "mis_power"},
      // The seed's loop exactly: Russian roulette from the first vertex on.
      {Strategy::Bsdf, MisHeuristic::Balance, 0, "bsdf_rr0"},
      {Strategy::Light, MisHeuristic::Balance, 0, "light_rr0"},
      {Strategy::Mis, MisHeuristic::Balance, 0, "mis_balance_rr0"},
  };
}

void PrintTo(const FurnaceCase& c, std::ostream* os) { *os << c.name; }

// Mean over a set of pixels and the variance of that mean, per channel.
struct RegionEstimate {
  double mean[3] = {0, 0, 0};
  double variance[3] = {0, 0, 0};
  size_t pixels = 0;
};

RegionEstimate estimateRegion(const Film& film, const std::vector<size_t>& pixels) {
  RegionEstimate r;
  r.pixels = pixels.size();
  const auto& sum = film.sums();
  const auto& sumSq = film.sumSquares();
  const auto& counts = film.counts();
  for (size_t p : pixels) {
    const double n = counts[p];
    for (int k = 0; k < 3; ++k) {
      const double m = sum[p * 3 + k] / n;
      const double var = std::max(0.0, (sumSq[p * 3 + k] - n * m * m) / (n - 1.0));
      r.mean[k] += m;
      r.variance[k] += var / n;
    }
  }
  const double N = double(pixels.size());
  for (int k = 0; k < 3; ++k) {
    r.mean[k] /= N;
    r.variance[k] /= N * N;
  }
  return r;
}

// Largest angle between a vertex normal and the normal of a (non-degenerate)
// triangle using it, and the hemisphere fraction (1 - cos delta) / 2 it can waste.
// Slivers at the poles (area below 1e-6 of the mean, rounding noise in
// sin(pi)) are skipped: their normals are noise and rays practically never hit them.
double maxWastedFraction(const Scene& scene) {
  double meanArea = 0.0;
  for (uint32_t i = 0; i < scene.triangles.size(); ++i) meanArea += scene.triangleArea(i);
  meanArea /= double(scene.triangles.size());
  double minCos = 1.0;
  for (uint32_t i = 0; i < scene.triangles.size(); ++i) {
    const Triangle& t = scene.triangles[i];
    if (scene.triangleArea(i) < 1e-6 * meanArea) continue;
    const vec3 p0 = scene.positions[t.v[0]], p1 = scene.positions[t.v[1]], p2 = scene.positions[t.v[2]];
    const glm::dvec3 c = glm::cross(glm::dvec3(p1 - p0), glm::dvec3(p2 - p0));
    const glm::dvec3 ng = glm::normalize(c);
    for (int k = 0; k < 3; ++k) minCos = std::min(minCos, glm::dot(ng, glm::normalize(glm::dvec3(scene.normals[t.v[k]]))));
  }
  return 0.5 * (1.0 - minCos);
}

RenderSettings furnaceSettings(const FurnaceCase& c, int size, uint32_t spp, uint64_t seed) {
  RenderSettings s;
  s.width = s.height = size;
  s.spp = spp;
  s.seed = seed;
  s.sampler = SamplerKind::Independent;
  s.integrator.strategy = c.strategy;
  s.integrator.heuristic = c.heuristic;
  s.integrator.rrStartDepth = c.rrStartDepth;
  s.integrator.triangleSampling = c.triangles;
  return s;
}

std::string describe(const RegionEstimate& r, int k, double expectedLow, double expectedHigh) {
  std::ostringstream out;
  out << "channel " << k << ": mean " << r.mean[k] << " over " << r.pixels << " pixels, sigma "
      << std::sqrt(r.variance[k]) << ", expected in [" << expectedLow << ", " << expectedHigh << "]";
  return out.str();
}

// Checks low <= E[estimate] <= high, up to kSigmas sigma plus rounding.
void expectWithin(const RegionEstimate& r, double low, double high) {
  for (int k = 0; k < 3; ++k) {
    const double sigma = std::sqrt(r.variance[k]);
    const double slack = kSigmas * sigma + kRoundingRelative * high;
    EXPECT_GE(r.mean[k], low - slack) << describe(r, k, low, high);
    EXPECT_LE(r.mean[k], high + slack) << describe(r, k, low, high);
  }
}

// ---------------------------------------------------------------------------
// (a) A Lambertian sphere in a uniform sky renders its albedo.

enum class Sky { Constant, LatLongProbe, AngularProbe };

const char* skyName(Sky s) {
  switch (s) {
    case Sky::Constant: return "constant";
    case Sky::LatLongProbe: return "latlong";
    default: return "angular";
  }
}

// Radiance 1 in every direction. The probes are coarse on purpose: inside a
// big texel the solid angle per image area varies a lot, so a sampling pdf
// that ignored that variation would show.
Environment uniformSky(Sky s) {
  if (s == Sky::Constant) return Environment::constant(Color(1.0f));
  FloatImage ones;
  ones.width = 8;
  ones.height = s == Sky::LatLongProbe ? 4 : 8;
  ones.channels = 3;
  ones.pixels.assign(size_t(ones.width) * ones.height * 3, 1.0f);
  EnvironmentOptions o;
  o.mapping = s == Sky::LatLongProbe ? ProbeMapping::LatLong : ProbeMapping::Angular;
  o.rotationDeg = 20.0f;
  return Environment(ones, o, "uniform probe");
}

class LambertianSphereInUniformSky : public ::testing::TestWithParam<std::tuple<FurnaceCase, float, Sky>> {};

TEST_P(LambertianSphereInUniformSky, RendersItsAlbedoEverywhereOnTheSphere) {
  const FurnaceCase& c = std::get<0>(GetParam());
  const float albedo = std::get<1>(GetParam());
  const Sky sky = std::get<2>(GetParam());

  SceneBuilder b;
  Material m;
  m.kdFactor = Color(albedo);
  m.ksConstant = Color(0.0f);
  const float radius = 1.0f;
  b.addSphere(vec3(0.0f), radius, b.addMaterial(m));
  b.setEnvironment(uniformSky(sky));
  Camera cam;
  cam.position = vec3(0.0f, 0.0f, 3.0f);
  cam.yfov = 0.8f;
  b.setCamera(cam);
  const auto scene = b.build();
  const double wasted = maxWastedFraction(*scene);
  ASSERT_LT(wasted, 2e-3) << "the test sphere is too coarse for its bias bound to be useful";

  const int size = 24;
  const RenderSettings settings = furnaceSettings(c, size, 64, 1234);
  const Film film = renderImage(*scene, settings, 16, 0);
  ASSERT_EQ(film.nonFinite(), 0u);

  // Pixels whose four corners all look at the sphere (shrunk a little to
  // stay inside the inscribed tessellation): no background in them.
  std::vector<size_t> onSphere, background;
  const float inner = 0.98f * radius;
  auto hitsSphere = [&](float x, float y, float r) {
    const Ray ray = cam.generateRay(x, y, size, size);
    const float bq = glm::dot(ray.origin, ray.direction);
    const float cq = glm::dot(ray.origin, ray.origin) - r * r;
    return bq * bq - cq > 0.0f && -bq > 0.0f;
  };
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool all = hitsSphere(x, y, inner) && hitsSphere(x + 1, y, inner) && hitsSphere(x, y + 1, inner) &&
                       hitsSphere(x + 1, y + 1, inner);
      const float outer = 1.01f * radius;
      const bool none = !hitsSphere(x, y, outer) && !hitsSphere(x + 1, y, outer) &&
                        !hitsSphere(x, y + 1, outer) && !hitsSphere(x + 1, y + 1, outer);
      if (all) onSphere.push_back(size_t(y) * size + x);
      if (none) background.push_back(size_t(y) * size + x);
    }
  ASSERT_GT(onSphere.size(), 250u);
  ASSERT_GT(background.size(), 20u);

  SCOPED_TRACE(c.name + " albedo " + std::to_string(albedo) + " sky " + skyName(sky));
  expectWithin(estimateRegion(film, onSphere), albedo * (1.0 - wasted), albedo);
  // The sky seen directly is exactly 1, whatever the strategy.
  expectWithin(estimateRegion(film, background), 1.0, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Strategies, LambertianSphereInUniformSky,
                         ::testing::Combine(::testing::ValuesIn(allStrategies()), ::testing::Values(0.5f, 0.9f),
                                            ::testing::Values(Sky::Constant, Sky::LatLongProbe, Sky::AngularProbe)),
                         [](const auto& info) {
                           const float a = std::get<1>(info.param);
                           return std::get<0>(info.param).name + "_albedo" + std::to_string(int(a * 100 + 0.5f)) +
                                  "_" + skyName(std::get<2>(info.param));
                         });

// ---------------------------------------------------------------------------
// (b) Inside an emitting, reflecting closed sphere L = Le / (1 - a) = 1.

class InsideEmittingSphere : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(InsideEmittingSphere, RendersLeOverOneMinusAlbedo) {
  const FurnaceCase& c = GetParam();
  SceneBuilder b;
  Material m;
  m.kdFactor = Color(0.5f);
  m.ksConstant = Color(0.0f);
  m.emission = Color(0.5f);
  m.doubleSided = false;  // emits only inwards, on the side the winding faces
  b.addSphere(vec3(0.0f), 1.0f, b.addMaterial(m), 48, /*inward=*/true);
  Camera cam;  // at the centre, looking along -Z
  cam.yfov = 1.2f;
  b.setCamera(cam);
  const auto scene = b.build();
  const double wasted = maxWastedFraction(*scene);
  ASSERT_LT(wasted, 5e-3);

  const int size = 16;
  const Film film = renderImage(*scene, furnaceSettings(c, size, 128, 99), 16, 0);
  ASSERT_EQ(film.nonFinite(), 0u);
  std::vector<size_t> all(size_t(size) * size);
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  const RegionEstimate r = estimateRegion(film, all);

  SCOPED_TRACE(c.name);
  expectWithin(r, 1.0 / (1.0 + wasted), 1.0);
  // pbrt-v4's furnace tolerance as well: the estimate must also be this precise.
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(r.mean[k] - 1.0), 0.025) << describe(r, k, 1.0, 1.0);
}

// The sphere's own triangles as lights, sampled by solid angle too: each
// shading point sees its neighbours nearly edge-on and the far side whole.
std::vector<FurnaceCase> emitterStrategies() {
  std::vector<FurnaceCase> cases = allStrategies();
  cases.push_back({Strategy::Light, MisHeuristic::Balance, 3, "light_solid_angle", TriangleSampling::SolidAngle});
  cases.push_back({Strategy::Mis, MisHeuristic::Balance, 3, "mis_balance_solid_angle", TriangleSampling::SolidAngle});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Strategies, InsideEmittingSphere, ::testing::ValuesIn(emitterStrategies()),
                         [](const auto& info) { return info.param.name; });

// ---------------------------------------------------------------------------
// (c) Russian roulette changes no mean, with both Phong lobes in play.
//
// Inside the emitting sphere of (b), now with walls of kd = (0.6, 0.1, 0.1)
// and ks = 0.1 (e = 50): the lobe probabilities (0.86 / 0.14, by the max
// channel) are far from proportional to the green reflectances (0.1 / 0.1),
// so the green channel is only right if each lobe is drawn with exactly its
// probability. Roulette from the first vertex (survival rho = 0.7, whose
// uniform also picks the lobe, rescaled) must give the mean of the same
// estimator without roulette. Both stop at 40 vertices (throughput below
// 0.7^40 = 6e-7 there), the same truncation, so the two means are equal in
// expectation; the check is kSigmas combined standard errors. Picking the
// lobe with the survival number unscaled draws the glossy lobe never (green
// off by ~10%, 20 sigma).
class RussianRoulette : public ::testing::TestWithParam<Strategy> {};

TEST_P(RussianRoulette, KeepsTheMeanWithTwoLobes) {
  SceneBuilder b;
  Material m;
  m.kdFactor = Color(0.6f, 0.1f, 0.1f);
  m.ksConstant = Color(0.1f);
  m.exponent = 50.0f;
  m.emission = Color(0.5f);
  m.doubleSided = false;
  b.addSphere(vec3(0.0f), 1.0f, b.addMaterial(m), 48, /*inward=*/true);
  Camera cam;
  cam.yfov = 1.2f;
  b.setCamera(cam);
  const auto scene = b.build();

  const int size = 16;
  RegionEstimate est[2];
  for (int k = 0; k < 2; ++k) {
    FurnaceCase c{GetParam(), MisHeuristic::Balance, k == 0 ? 0 : 1000, ""};
    RenderSettings settings = furnaceSettings(c, size, 64, 4242 + k);
    settings.integrator.maxDepth = 40;
    const Film film = renderImage(*scene, settings, 16, 0);
    ASSERT_EQ(film.nonFinite(), 0u);
    std::vector<size_t> all(size_t(size) * size);
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    est[k] = estimateRegion(film, all);
  }
  for (int ch = 0; ch < 3; ++ch) {
    const double sigma = std::sqrt(est[0].variance[ch] + est[1].variance[ch]);
    EXPECT_LT(std::abs(est[0].mean[ch] - est[1].mean[ch]), kSigmas * sigma + kRoundingRelative)
        << strategyName(GetParam()) << " channel " << ch << ": with roulette " << est[0].mean[ch] << ", without "
        << est[1].mean[ch] << ", sigma " << sigma;
  }
}

INSTANTIATE_TEST_SUITE_P(Strategies, RussianRoulette, ::testing::Values(Strategy::Bsdf, Strategy::Mis),
                         [](const auto& info) { return std::string(strategyName(info.param)); });

}  // namespace
}  // namespace tessera
