// Glass (dielectric.h, and its vertex in integrator.cpp):
//  - the exact Fresnel reflectance: its closed forms, total internal
//    reflection, and the same value from either side of one refraction;
//  - the rough BSDF: sampleDielectric draws directions with density
//    evalDielectric's pdf (chi-square), with weights f cos / pdf, is
//    reciprocal, and reflects plus transmits at most what arrives.
#include "render/dielectric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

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

}  // namespace
}  // namespace tessera
