// Glass (dielectric.h, and its vertex in integrator.cpp):
//  - the exact Fresnel reflectance: its closed forms, total internal
//    reflection, and the same value from either side of one refraction;
//  - the rough BSDF: sampleDielectric draws directions with density
//    evalDielectric's pdf (chi-square), with weights f cos / pdf, is
//    reciprocal, and reflects plus transmits at most what arrives;
//  - the integrator: non-absorbing glass in a uniform sky renders the sky
//    (smooth and thin-walled exactly, rough up to the microfacet model's own
//    energy loss) for every strategy, and a slab with Beer-Lambert
//    absorption transmits what the geometric series of its two interfaces says.
#include "render/dielectric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "render/integrator.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSamples = 1000000;
constexpr double kSigmas = 4.5;  // two-sided p = 7e-6 per check, as in furnace_test.cpp

// Not an axis, so that frames are exercised.
const vec3 kNormal = glm::normalize(vec3(0.3f, -0.2f, 0.9f));

vec3 viewAt(float degrees) {
  const Frame f(kNormal);
  const float a = degrees * kPi / 180.0f;
  return glm::normalize(f.toWorld(vec3(std::sin(a), 0.0f, std::cos(a))));
}

// ---------------------------------------------------------------------------
// (a) Fresnel

// The same reflectance written the other way (Walter et al. 2007, eq. 22),
// in double: g = sqrt(eta^2 - 1 + c^2), c = cos(theta_i).
double fresnelReference(double c, double eta) {
  const double g2 = eta * eta - 1.0 + c * c;
  if (g2 < 0.0) return 1.0;
  const double g = std::sqrt(g2);
  const double a = (g - c) / (g + c), b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
  return 0.5 * a * a * (1.0 + b * b);
}

TEST(Fresnel, NormalIncidenceIsTheSquaredIndexContrast) {
  for (float eta : {1.01f, 1.33f, 1.5f, 2.42f}) {
    const float expected = (eta - 1.0f) * (eta - 1.0f) / ((eta + 1.0f) * (eta + 1.0f));
    EXPECT_NEAR(fresnelDielectric(1.0f, eta), expected, 1e-7f) << "eta " << eta;
    EXPECT_NEAR(fresnelDielectric(1.0f, 1.0f / eta), expected, 1e-7f) << "from inside, eta " << eta;
  }
  EXPECT_FLOAT_EQ(fresnelDielectric(1.0f, 1.5f), 0.04f);
  EXPECT_EQ(fresnelDielectric(0.7f, 1.0f), 0.0f) << "no interface, no reflection";
}

TEST(Fresnel, MatchesTheClosedFormAtEveryAngle) {
  for (double eta : {1.2, 1.5, 2.0, 1.0 / 1.5, 1.0 / 2.0})
    for (int k = 0; k <= 100; ++k) {
      const double c = k / 100.0;
      EXPECT_NEAR(fresnelDielectric(float(c), float(eta)), fresnelReference(c, eta), 2e-6) << "cos " << c << " eta " << eta;
    }
}

TEST(Fresnel, BrewsterAngleReflectsOnlyTheSPolarisedHalf) {
  const float eta = 1.5f;
  const float cosB = 1.0f / std::sqrt(1.0f + eta * eta);  // tan(theta_B) = eta
  const float cosT = std::sqrt(1.0f - (1.0f - cosB * cosB) / (eta * eta));
  const float rs = (cosB - eta * cosT) / (cosB + eta * cosT);
  EXPECT_NEAR(fresnelDielectric(cosB, eta), 0.5f * rs * rs, 1e-6f);
}

TEST(Fresnel, TotalInternalReflectionBeyondTheCriticalAngle) {
  const float eta = 1.0f / 1.5f;  // from glass into air
  const float cosCritical = std::sqrt(1.0f - eta * eta);
  EXPECT_EQ(fresnelDielectric(cosCritical * 0.999f, eta), 1.0f);
  EXPECT_EQ(fresnelDielectric(0.0f, eta), 1.0f);
  EXPECT_LT(fresnelDielectric(cosCritical * 1.01f, eta), 1.0f);
  EXPECT_GT(fresnelDielectric(cosCritical * 1.01f, eta), 0.3f) << "close to the critical angle F rises steeply";
  EXPECT_FALSE(refractDirection(viewAt(60.0f), kNormal, eta)) << "60 deg inside glass is past the critical 41.8";
  EXPECT_EQ(fresnelDielectric(0.0f, 1.5f), 1.0f) << "grazing incidence from outside reflects everything";
}

TEST(Fresnel, IsTheSameFromBothSidesOfARefraction) {
  for (float eta : {1.33f, 1.5f, 2.0f})
    for (int k = 0; k <= 40; ++k) {
      const float deg = 89.0f * k / 40.0f;
      const vec3 wo = viewAt(deg);
      const std::optional<vec3> wt = refractDirection(wo, kNormal, eta);
      ASSERT_TRUE(wt);
      EXPECT_NEAR(glm::length(*wt), 1.0f, 1e-5f);
      // Snell: eta sin(theta_t) = sin(theta_i).
      const float sinI = std::sqrt(std::max(0.0f, 1.0f - glm::dot(wo, kNormal) * glm::dot(wo, kNormal)));
      const float cosT = -glm::dot(*wt, kNormal);
      EXPECT_NEAR(eta * std::sqrt(std::max(0.0f, 1.0f - cosT * cosT)), sinI, 2e-5f);
      // (At grazing F is steep in cos, and float rounding of the directions shows.)
      const float tolerance = deg > 80.0f ? 5e-4f : 2e-5f;
      EXPECT_NEAR(fresnelDielectric(glm::dot(wo, kNormal), eta), fresnelDielectric(cosT, 1.0f / eta), tolerance)
          << "at " << deg << " deg, eta " << eta;
      // And the refraction runs backwards: from wt's side it gives wo.
      const std::optional<vec3> back = refractDirection(*wt, -kNormal, 1.0f / eta);
      ASSERT_TRUE(back);
      EXPECT_NEAR(glm::distance(*back, wo), 0.0f, 5.0f * tolerance);
    }
}

// ---------------------------------------------------------------------------
// (b), (c) The rough BSDF

struct RoughCase {
  const char* name;
  float roughness;  // glTF, alpha = roughness^2
  float eta;
  bool thin;
};

const RoughCase kRough[] = {
    {"Outside_r03", 0.3f, 1.5f, false},  {"Outside_r06", 0.6f, 1.5f, false},
    {"Outside_r1", 1.0f, 1.5f, false},   {"Inside_r03", 0.3f, 1.0f / 1.5f, false},
    {"Inside_r06", 0.6f, 1.0f / 1.5f, false}, {"Inside_r1", 1.0f, 1.0f / 1.5f, false},
    {"Thin_r03", 0.3f, 1.5f, true},      {"Thin_r06", 0.6f, 1.5f, true},
};
const float kRoughDegrees[] = {0.0f, 45.0f, 75.0f, 89.0f};
const double kRoughAlpha = stats::sidakAlpha(0.01, int(std::size(kRough) * std::size(kRoughDegrees)));

struct RoughParam {
  RoughCase c;
  float degrees;
};
void PrintTo(const RoughParam& p, std::ostream* os) { *os << p.c.name << ", wo at " << p.degrees << " deg"; }

std::vector<RoughParam> roughParams() {
  std::vector<RoughParam> p;
  for (const RoughCase& c : kRough)
    for (float d : kRoughDegrees) p.push_back({c, d});
  return p;
}

DielectricBsdf bsdfOf(const RoughCase& c) {
  DielectricBsdf b;
  b.eta = c.eta;
  b.alpha = c.roughness * c.roughness;
  b.thin = c.thin;
  b.tint = Color(1.0f);
  return b;
}

uint64_t seedOf(const RoughParam& p) {
  uint64_t h = 1469598103934665603ull;
  for (const char* c = p.c.name; *c; ++c) h = (h ^ uint64_t(*c)) * 1099511628211ull;
  return h + uint64_t(p.degrees * 10.0f);
}

// The importance-transport factor: radiance refracted into a denser medium
// is compressed by 1 / eta^2, the energy it carries is not.
float energyScale(const DielectricBsdf& b, const vec3& wi) {
  return !b.thin && glm::dot(kNormal, wi) < 0.0f ? b.eta * b.eta : 1.0f;
}

class RoughDielectric : public ::testing::TestWithParam<RoughParam> {};

TEST_P(RoughDielectric, SamplesFollowThePdfAndWeighFOverIt) {
  const DielectricBsdf b = bsdfOf(GetParam().c);
  const vec3 wo = viewAt(GetParam().degrees);
  stats::SphereHistogram h(64, 48, kNormal);
  stats::Rng rng(seedOf(GetParam()));
  int badWeights = 0;
  std::string firstBad;
  for (int i = 0; i < kSamples; ++i) {
    const float uLobe = rng.uniform();
    const std::optional<DielectricSample> s = sampleDielectric(b, kNormal, wo, uLobe, rng.uniform2());
    if (!s) {
      h.addFailure();
      continue;
    }
    h.add(s->wi);
    ASSERT_FALSE(s->delta);
    ASSERT_EQ(s->transmitted, glm::dot(kNormal, s->wi) < 0.0f);
    // The sample's own weight and pdf are those evalDielectric gives its direction.
    const DielectricEval e = evalDielectric(b, kNormal, wo, s->wi);
    const float w = e.pdf > 0.0f ? e.f.r * std::abs(glm::dot(kNormal, s->wi)) / e.pdf : -1.0f;
    // Weights are at most 1: relative 1e-3, or 1e-5 absolute for tiny ones.
    if (!(std::abs(w - s->weight.r) <= 1e-3f * w + 1e-5f && std::abs(e.pdf - s->pdf) <= 1e-3f * e.pdf)) {
      if (++badWeights == 1)
        firstBad = "weight " + std::to_string(s->weight.r) + " vs " + std::to_string(w) + ", pdf " +
                   std::to_string(s->pdf) + " vs " + std::to_string(e.pdf);
    }
  }
  // Rounding at the rims of the lobes may disagree in the last digits; a
  // wrong formula disagrees everywhere.
  EXPECT_LE(badWeights, 20) << firstBad;
  const auto pdf = [&](const vec3& w) { return double(evalDielectric(b, kNormal, wo, w).pdf); };
  std::vector<double> observed = h.observed(), expected = h.expectedAdaptive(pdf, kSamples, 0.1, 300);
  const double mass = h.integrateAdaptive(pdf, 1e-6, 300);
  ASSERT_LE(mass, 1.0 + 1e-4) << "a pdf over the sphere integrates to at most 1";
  stats::appendFailureCell(observed, expected, h.failures(), kSamples, std::max(0.0, 1.0 - mass));
  const auto r = stats::chi2Test(observed, expected, kRoughAlpha);
  EXPECT_TRUE(r.passed) << "failures " << h.failures() << ", expected " << kSamples * (1.0 - mass) << "\n"
                        << r.report;
}

TEST_P(RoughDielectric, ScattersAtMostTheEnergyThatArrives) {
  // ∫ f |cos| (eta^2 on refraction: energy, not radiance) over the sphere,
  // twice: by uniform directions (evalDielectric alone), and as the mean
  // weight of sampleDielectric (wasted samples count 0). Both estimate the
  // albedo, which is at most 1, and must agree.
  const DielectricBsdf b = bsdfOf(GetParam().c);
  const vec3 wo = viewAt(GetParam().degrees);
  stats::Rng rng(seedOf(GetParam()) ^ 0x9e3779b97f4a7c15ull);
  std::vector<double> uniform(kSamples), sampled(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    const vec3 wi = rng.direction();
    uniform[i] = double(evalDielectric(b, kNormal, wo, wi).f.r) * std::abs(glm::dot(kNormal, wi)) *
                 energyScale(b, wi) * 4.0 * kPi;
    const float uLobe = rng.uniform();
    const std::optional<DielectricSample> s = sampleDielectric(b, kNormal, wo, uLobe, rng.uniform2());
    sampled[i] = s ? double(s->weight.r) * energyScale(b, s->wi) : 0.0;
  }
  const stats::MeanEstimate u = stats::estimateMean(uniform), s = stats::estimateMean(sampled);
  EXPECT_LE(u.mean, 1.0 + kSigmas * std::sqrt(u.varianceOfMean)) << "uniform estimate";
  EXPECT_LE(s.mean, 1.0 + 1e-6) << "every sampled weight G2 / G1 is at most 1";
  EXPECT_LT(std::abs(stats::zScore(u.mean, u.varianceOfMean, s.mean, s.varianceOfMean)), kSigmas)
      << "uniform " << u.mean << " +- " << std::sqrt(u.varianceOfMean) << ", sampled " << s.mean << " +- "
      << std::sqrt(s.varianceOfMean);
  // Single-scattering GGX loses energy mostly at grazing angles and high
  // roughness (at roughness 1 from inside glass, over half: microfacets
  // tilted past the critical angle reflect light back into the surface);
  // smooth-ish and near the normal it keeps nearly all of it.
  if (GetParam().degrees <= 45.0f && GetParam().c.roughness <= 0.3f) {
    EXPECT_GT(s.mean, 0.95) << "albedo";
  }
}

TEST_P(RoughDielectric, IsReciprocal) {
  // Reflection: f(wo, wi) = f(wi, wo). Refraction, radiance form:
  // f(wo -> wi) / n_o^2 = f(wi -> wo) / n_i^2, i.e. seen from wi's side
  // (normal -n, eta' = 1 / eta) the value is eta^2 times larger.
  const DielectricBsdf b = bsdfOf(GetParam().c);
  DielectricBsdf other = b;
  if (!b.thin) other.eta = 1.0f / b.eta;
  const vec3 wo = viewAt(GetParam().degrees * 0.99f);  // 89 -> 88 deg: not the float-grazing edge
  stats::Rng rng(seedOf(GetParam()) + 17);
  int compared = 0;
  for (int i = 0; i < 20000; ++i) {
    const vec3 wi = rng.direction();
    const float f = evalDielectric(b, kNormal, wo, wi).f.r;
    const bool transmitted = glm::dot(kNormal, wi) < 0.0f;
    const float back = transmitted ? evalDielectric(other, -kNormal, wi, wo).f.r
                                   : evalDielectric(b, kNormal, wi, wo).f.r;
    const float expected = transmitted && !b.thin ? f * b.eta * b.eta : f;
    // 1% + 1e-4: the two evaluations round m differently, and near the
    // critical angle and at grazing F and 1 / cos amplify that; a wrong
    // factor (eta^2, a Jacobian) is off by 100% where f ~ 0.1 to 10.
    if (f > 1e-2f) ++compared;
    ASSERT_NEAR(back, expected, 1e-2f * expected + 1e-4f) << "wi " << wi.x << " " << wi.y << " " << wi.z;
  }
  EXPECT_GT(compared, 500);
}

INSTANTIATE_TEST_SUITE_P(Cases, RoughDielectric, ::testing::ValuesIn(roughParams()),
                         [](const ::testing::TestParamInfo<RoughParam>& info) {
                           return std::string(info.param.c.name) + "_wo" + std::to_string(int(info.param.degrees)) +
                                  "deg";
                         });

TEST(SmoothDielectric, ChoosesReflectionWithTheFresnelProbability) {
  DielectricBsdf b;
  b.eta = 1.5f;
  b.tint = Color(0.9f, 0.5f, 0.2f);
  const vec3 wo = viewAt(60.0f);
  const float F = fresnelDielectric(glm::dot(kNormal, wo), b.eta);
  const int n = 200000;
  int reflected = 0;
  stats::Rng rng(5);
  for (int i = 0; i < n; ++i) {
    const std::optional<DielectricSample> s = sampleDielectric(b, kNormal, wo, rng.uniform(), rng.uniform2());
    ASSERT_TRUE(s);
    ASSERT_TRUE(s->delta);
    if (!s->transmitted) {
      ++reflected;
      EXPECT_NEAR(glm::distance(s->wi, mirror(wo, kNormal)), 0.0f, 1e-6f);
      EXPECT_EQ(s->weight, Color(1.0f)) << "F / F";
    } else {
      EXPECT_NEAR(glm::distance(s->wi, *refractDirection(wo, kNormal, b.eta)), 0.0f, 1e-5f);
      // (1 - F) tint / eta^2 / (1 - F): radiance is compressed entering the denser medium.
      EXPECT_NEAR(glm::distance(s->weight, b.tint / 2.25f), 0.0f, 1e-6f);
    }
  }
  const double sigma = std::sqrt(F * (1.0 - F) / n);
  EXPECT_NEAR(double(reflected) / n, F, kSigmas * sigma);
  EXPECT_EQ(evalDielectric(b, kNormal, wo, mirror(wo, kNormal)).pdf, 0.0f) << "a delta has no density";

  b.thin = true;
  for (int i = 0; i < 1000; ++i) {
    const std::optional<DielectricSample> s = sampleDielectric(b, kNormal, wo, rng.uniform(), rng.uniform2());
    ASSERT_TRUE(s);
    if (s->transmitted) {
      EXPECT_EQ(s->wi, -wo) << "a thin sheet does not bend light";
      EXPECT_EQ(s->weight, b.tint) << "and leaves it in the medium it came from";
    }
  }
}

TEST(SmoothDielectric, ReflectsEverythingUnderTotalInternalReflection) {
  DielectricBsdf b;
  b.eta = 1.0f / 1.5f;
  const vec3 wo = viewAt(50.0f);
  stats::Rng rng(6);
  for (int i = 0; i < 1000; ++i) {
    const std::optional<DielectricSample> s = sampleDielectric(b, kNormal, wo, rng.uniform(), rng.uniform2());
    ASSERT_TRUE(s);
    EXPECT_FALSE(s->transmitted);
  }
}

TEST(DielectricReflectance, IsNeverZeroForASurfaceThatReflects) {
  DielectricBsdf b;
  b.tint = Color(0.0f);
  EXPECT_NEAR(dielectricReflectance(b), 0.04f, 1e-6f) << "black glass still reflects F0";
  b.tint = Color(0.2f, 0.9f, 0.1f);
  EXPECT_FLOAT_EQ(dielectricReflectance(b), 0.9f);
  b.tint = Color(1.0f);
  EXPECT_FLOAT_EQ(dielectricReflectance(b), 1.0f);
}

// ---------------------------------------------------------------------------
// (d) Furnace: glass in a uniform sky of radiance 1.
//
// Smooth glass and a smooth thin sheet scatter exactly what arrives
// (F + (1 - F) = 1, and the 1 / eta^2 of entering cancels the eta^2 of
// leaving), and every path leaves the sphere to the sky: each sample is
// 1 up to float rounding, for every strategy (light sampling takes no sample
// at a delta vertex, and the sky found after one has weight 1). Rough glass
// scatters with sampled weights G2 / G1(wo) <= 1 at each vertex (single-
// scattering microfacets lose the light that would scatter between them):
// E[L] <= 1, and below 1 by that loss only, which at roughness 0.3 the test
// of ScattersAtMostTheEnergyThatArrives puts under 1% at 45 deg and a few
// percent at 75: the band [0.96, 1] with kSigmas standard errors.
// Half smooth glass, half white Lambertian (albedo 1) keeps the sky too, in
// expectation (each escaping path entered as often as it left, so the eta^2
// cancel, and every weight is 1): it checks the choice of the component and
// the mixture pdf (1 - w) p_phong of light sampling's MIS weights. Its
// Lambertian bounces waste the directions between the shading normal's and
// the facet's horizons, (1 - cos 2.7 deg) / 2 = 6e-4 of them a bounce
// (furnace_test.cpp): the band [0.99, 1].

struct GlassCase {
  const char* name;
  float roughness;
  bool thin;
  float transmission;  // the rest is white Lambertian
  float lowest;        // expected mean in [lowest, 1]
};
const GlassCase kGlass[] = {
    {"Smooth", 0.0f, false, 1.0f, 1.0f},       {"Rough", 0.3f, false, 1.0f, 0.96f},
    {"ThinSmooth", 0.0f, true, 1.0f, 1.0f},    {"ThinRough", 0.3f, true, 1.0f, 0.96f},
    {"HalfLambertian", 0.0f, false, 0.5f, 0.99f},
};

struct FurnaceParam {
  GlassCase glass;
  Strategy strategy;
};
void PrintTo(const FurnaceParam& p, std::ostream* os) { *os << p.glass.name << ", " << strategyName(p.strategy); }

std::vector<FurnaceParam> furnaceParams() {
  std::vector<FurnaceParam> p;
  for (const GlassCase& g : kGlass)
    for (Strategy s : {Strategy::Mis, Strategy::Bsdf, Strategy::Light}) p.push_back({g, s});
  return p;
}

Material glassMaterial(float roughness, bool thin, Color attenuation = Color(0.0f)) {
  Material m;
  m.kdFactor = Color(0.0f);
  m.transmission = 1.0f;
  m.ior = 1.5f;
  m.glassRoughness = roughness;
  m.thinWalled = thin;
  m.attenuation = attenuation;
  return m;
}

class GlassSphereInUniformSky : public ::testing::TestWithParam<FurnaceParam> {};

TEST_P(GlassSphereInUniformSky, RendersTheSky) {
  const GlassCase& g = GetParam().glass;
  SceneBuilder b;
  Material m = glassMaterial(g.roughness, g.thin);
  m.transmission = g.transmission;
  m.kdFactor = Color(1.0f);
  b.addSphere(vec3(0.0f), 1.0f, b.addMaterial(m), 48);
  b.setEnvironment(Environment::constant(Color(1.0f)));
  Camera cam;
  cam.position = vec3(0.0f, 0.0f, 3.0f);
  cam.yfov = 0.8f;
  b.setCamera(cam);
  const auto scene = b.build();

  const int size = 24;
  RenderSettings s;
  s.width = s.height = size;
  s.spp = 64;
  s.seed = 2024;
  s.sampler = SamplerKind::Independent;
  s.integrator.strategy = GetParam().strategy;
  const Film film = renderImage(*scene, s, 16, 0);
  ASSERT_EQ(film.nonFinite(), 0u);

  // The pixels that see only the sky, or only the sphere within 0.9 of its
  // radius: there the incidence stays below 64 deg outside and 37 deg inside
  // (below the critical 41.8 deg by more than the facets tilt the shading
  // normals, 2.7 deg), so no delta direction lands on the wrong side of a
  // facet, where it would be wasted. (Nearer the rim some are, and that
  // loss is the tessellation's, not the BSDF's.)
  auto hitsSphere = [&](float x, float y, float r) {
    const Ray ray = cam.generateRay(x, y, size, size);
    const float bq = glm::dot(ray.origin, ray.direction);
    const float cq = glm::dot(ray.origin, ray.origin) - r * r;
    return bq * bq - cq > 0.0f && -bq > 0.0f;
  };
  auto allCorners = [&](int x, int y, float r, bool hit) {
    return hitsSphere(x, y, r) == hit && hitsSphere(x + 1, y, r) == hit && hitsSphere(x, y + 1, r) == hit &&
           hitsSphere(x + 1, y + 1, r) == hit;
  };
  std::vector<size_t> pixels;
  size_t onSphere = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool inner = allCorners(x, y, 0.9f, true), sky = allCorners(x, y, 1.01f, false);
      if (inner || sky) pixels.push_back(size_t(y) * size + x);
      onSphere += inner;
    }
  ASSERT_GT(onSphere, 150u);

  // Per channel: the mean over those pixels and its variance (independent pixels).
  const auto& sum = film.sums();
  const auto& sumSq = film.sumSquares();
  const auto& counts = film.counts();
  for (int k = 0; k < 3; ++k) {
    double mean = 0.0, var = 0.0, lo = 1e30, hi = -1e30;
    for (size_t p : pixels) {
      const double n = counts[p], m = sum[p * 3 + k] / n;
      mean += m;
      var += std::max(0.0, (sumSq[p * 3 + k] - n * m * m) / (n - 1.0)) / n;
      lo = std::min(lo, m);
      hi = std::max(hi, m);
    }
    const double N = double(pixels.size());
    mean /= N;
    var /= N * N;
    const double slack = kSigmas * std::sqrt(var) + 1e-5;
    EXPECT_GE(mean, g.lowest - slack) << g.name << " channel " << k << ": mean " << mean << " sigma " << std::sqrt(var);
    EXPECT_LE(mean, 1.0 + slack) << g.name << " channel " << k << ": mean " << mean << " sigma " << std::sqrt(var);
    if (g.roughness == 0.0f && g.transmission == 1.0f) {
      // Every sample is 1: no pixel may differ.
      EXPECT_NEAR(lo, 1.0, 1e-4) << g.name;
      EXPECT_NEAR(hi, 1.0, 1e-4) << g.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Strategies, GlassSphereInUniformSky, ::testing::ValuesIn(furnaceParams()),
                         [](const ::testing::TestParamInfo<FurnaceParam>& info) {
                           return std::string(info.param.glass.name) + "_" + strategyName(info.param.strategy);
                         });

// ---------------------------------------------------------------------------
// (e) Beer-Lambert through a slab.
//
// A smooth absorbing slab of thickness d between two quads (outward
// normals +z and -z), in a sky of radiance 1, seen along -z at normal
// incidence: the ray stays on the axis, every interface reflects
// F = ((eta - 1) / (eta + 1))^2, and each crossing keeps T = exp(-sigma d).
// The first reflection returns F; light that enters, crosses the slab
// j + 1 times with j internal reflections between, and leaves (through the
// back for even j, the front for odd j, into the sky either way) returns
// (1 - F)^2 T (F T)^j. Summed:
//   L = F + (1 - F)^2 T / (1 - F T)   per channel.
// (Without the attenuation of the reflected segments the odd terms would
// have T instead of T^(j+1); without the radiance scaling 1 / eta^2 and its
// inverse on leaving, the transmitted terms would be off by eta^2.)

TEST(BeerLambert, SlabTransmitsTheGeometricSeriesOfItsInterfaces) {
  const float d = 0.5f;
  const Color sigma(0.3f, 1.0f, 4.0f);
  SceneBuilder b;
  const uint32_t glass = b.addMaterial(glassMaterial(0.0f, false, sigma));
  b.addQuad(vec3(-5, -5, d), vec3(10, 0, 0), vec3(0, 10, 0), glass);  // front, normal +z
  b.addQuad(vec3(-5, -5, 0), vec3(0, 10, 0), vec3(10, 0, 0), glass);  // back, normal -z
  b.setEnvironment(Environment::constant(Color(1.0f)));
  const auto scene = b.build();
  ASSERT_EQ(scene->triangles.size(), 4u);

  IntegratorSettings settings;
  const PixelSampler pixel(SamplerKind::Independent, 77, 0);
  const int n = 200000;
  double sum[3] = {0, 0, 0}, sumSq[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    Sampler sampler(pixel, uint32_t(i));
    PathCounters counters;
    const Color L = pathRadiance(*scene, settings, Ray{vec3(0.3f, 0.2f, 4.0f), vec3(0, 0, -1)}, sampler, counters);
    for (int k = 0; k < 3; ++k) {
      sum[k] += L[k];
      sumSq[k] += double(L[k]) * L[k];
    }
  }
  const double F = 0.04;
  for (int k = 0; k < 3; ++k) {
    const double T = std::exp(-double(sigma[k]) * d);
    const double expected = F + (1 - F) * (1 - F) * T / (1 - F * T);
    const double mean = sum[k] / n, var = (sumSq[k] / n - mean * mean) / n;
    EXPECT_NEAR(mean, expected, kSigmas * std::sqrt(var) + 1e-5)
        << "channel " << k << ": T " << T << ", sigma of the mean " << std::sqrt(var);
  }
}

}  // namespace
}  // namespace tessera
