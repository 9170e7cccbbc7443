// The physically plausible Phong BRDF (seed DIGEST items 8-11): samplePhong
// draws directions with density pdfPhong (rejected below-surface proposals
// included), its weight is fr cos / pdf, the BRDF conserves energy and is
// reciprocal, and the lobe is chosen with max(kd) : max(ks).
#include "render/phong.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "render/warp.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSamples = 1000000;

// The shading normal is deliberately not an axis, so that frames are exercised.
const vec3 kNormal = glm::normalize(vec3(0.3f, -0.2f, 0.9f));

// wo at `degrees` from the normal, in a fixed plane.
vec3 viewAt(float degrees) {
  const Frame f(kNormal);
  const float a = degrees * kPi / 180.0f;
  return glm::normalize(f.toWorld(vec3(std::sin(a), 0.0f, std::cos(a))));
}

PhongBrdf brdf(Color kd, Color ks, float e) {
  PhongBrdf b;
  b.kd = kd;
  b.ks = ks;
  b.exponent = e;
  return b;
}

struct Case {
  const char* name;
  PhongBrdf brdf;
};

const Case kCases[] = {
    {"Diffuse", brdf(Color(0.8f), Color(0.0f), 0.0f)},
    {"BroadGlossy_e1", brdf(Color(0.0f), Color(1.0f, 0.6f, 0.2f), 1.0f)},
    {"Mixed_e20", brdf(Color(0.5f, 0.4f, 0.3f), Color(0.3f), 20.0f)},
    {"Mixed_e100", brdf(Color(0.3f), Color(0.6f), 100.0f)},
    {"Coloured_e1000", brdf(Color(0.2f, 0.1f, 0.05f), Color(0.3f, 0.5f, 0.7f), 1000.0f)},
    {"Glossy_e10000", brdf(Color(0.05f), Color(0.95f), 10000.0f)},
};
const float kViewDegrees[] = {0.0f, 45.0f, 80.0f};
constexpr int kChi2Runs = int(std::size(kCases) * std::size(kViewDegrees));
const double kAlpha = stats::sidakAlpha(0.01, kChi2Runs);

struct Param {
  Case c;
  float viewDegrees;
};

void PrintTo(const Param& p, std::ostream* os) { *os << p.c.name << ", wo at " << p.viewDegrees << " deg"; }

std::vector<Param> allParams() {
  std::vector<Param> p;
  for (const Case& c : kCases)
    for (float v : kViewDegrees) p.push_back({c, v});
  return p;
}

std::string paramName(const ::testing::TestParamInfo<Param>& info) {
  return std::string(info.param.c.name) + "_wo" + std::to_string(int(info.param.viewDegrees)) + "deg";
}

// cos^e(alpha) amplifies any error in cos(alpha) e-fold. evalPhong and
// pdfPhong take cos(alpha) = dot(mirror(wo, n), wi) from vectors that are
// unit only to float rounding, so a quadrature of them can only be trusted to
// e (| |R| - 1 | + 2^-23): the length of this mirror direction (measured in
// double) plus two ulps of rounding in the dot product.
double lobeRoundingSlack(const vec3& n, const vec3& wo, float e) {
  const vec3 r = mirror(wo, n);
  const double len = std::sqrt(double(r.x) * r.x + double(r.y) * r.y + double(r.z) * r.z);
  return double(e) * (std::abs(len - 1.0) + 0x1p-23);
}

// Above e ~ 1e3, float rounding makes cos^e noisy at the 1e-4 level and no
// refinement meets a tight tolerance; the split limit then bounds the time,
// and the result is still within ~2e-5 (compared with a double-precision lobe).
int maxSplitsFor(float e) { return e >= 1000.0f ? 60 : 300; }

// A histogram about the mirror direction with bins that resolve the glossy
// lobe (its mass lies within 1 - cos(alpha) ~ 1/(e+1)).
stats::SphereHistogram lobeHistogram(const PhongBrdf& b, const vec3& wo, int phiBins) {
  const double scale = isBlack(b.ks) ? 1.0 : 1.0 / (b.exponent + 1.0);
  return stats::SphereHistogram(stats::SphereHistogram::lobeCosEdges(scale, 14, 10), phiBins, mirror(wo, kNormal));
}

// A fixed seed per case (FNV-1a of its name).
uint64_t seedFor(const Param& p) {
  uint64_t h = 1469598103934665603ull;
  for (const char* c = p.c.name; *c; ++c) h = (h ^ uint64_t(*c)) * 1099511628211ull;
  return h + uint64_t(p.viewDegrees);
}

class PhongSampling : public ::testing::TestWithParam<Param> {};

TEST_P(PhongSampling, SamplesFollowPdfPhongWithBelowSurfaceProposalsAsFailures) {
  const PhongBrdf& b = GetParam().c.brdf;
  const vec3 wo = viewAt(GetParam().viewDegrees);
  stats::SphereHistogram h = lobeHistogram(b, wo, 40);
  stats::Rng rng(seedFor(GetParam()));
  for (int i = 0; i < kSamples; ++i) {
    const float uLobe = rng.uniform();
    const std::optional<BrdfSample> s = samplePhong(b, kNormal, wo, uLobe, rng.uniform2());
    if (s)
      h.add(s->wi);
    else
      h.addFailure();
  }
  // samplePhong proposes directions with density pdfPhong over the whole
  // sphere and rejects those below the surface: the histogram sees the pdf
  // above it, the failure cell the pdf's mass below it.
  const auto above = [&](const vec3& w) {
    return glm::dot(kNormal, w) > 0.0f ? double(pdfPhong(b, kNormal, wo, w)) : 0.0;
  };
  const auto below = [&](const vec3& w) {
    return glm::dot(kNormal, w) > 0.0f ? 0.0 : double(pdfPhong(b, kNormal, wo, w));
  };
  std::vector<double> observed = h.observed(), expected = h.expectedAdaptive(above, kSamples, 0.1, 300);
  // Plus one discrete event: u.y = 0 (probability 2^-24 for these 24-bit
  // uniforms) puts a diffuse sample exactly on the horizon, where it is rejected.
  const float pd = maxComponent(b.kd), ps = maxComponent(b.ks);
  const double failureMass = h.integrateAdaptive(below, 1e-6, 300) + pd / (pd + ps) * 0x1p-24;
  stats::appendFailureCell(observed, expected, h.failures(), kSamples, failureMass);
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << "failures " << h.failures() << ", expected " << kSamples * failureMass << "\n" << r.report;
}

TEST_P(PhongSampling, PdfPhongIntegratesToOneOverTheSphere) {
  const PhongBrdf& b = GetParam().c.brdf;
  const vec3 wo = viewAt(GetParam().viewDegrees);
  const stats::SphereHistogram h = lobeHistogram(b, wo, 8);
  const double integral =
      h.integrateAdaptive([&](const vec3& w) { return double(pdfPhong(b, kNormal, wo, w)); }, 1e-5,
                          maxSplitsFor(b.exponent));
  EXPECT_NEAR(integral, 1.0, 2e-5 + lobeRoundingSlack(kNormal, wo, b.exponent));
}

TEST_P(PhongSampling, SampleWeightIsFrCosOverPdfAndPdfIsPdfPhong) {
  const PhongBrdf& b = GetParam().c.brdf;
  const vec3 wo = viewAt(GetParam().viewDegrees);
  stats::Rng rng(0x3e16);
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    const float uLobe = rng.uniform();
    const std::optional<BrdfSample> s = samplePhong(b, kNormal, wo, uLobe, rng.uniform2());
    if (!s) continue;
    ++accepted;
    ASSERT_NEAR(glm::length(s->wi), 1.0f, 1e-5f);
    const float cosI = glm::dot(kNormal, s->wi);
    ASSERT_GT(cosI, 0.0f) << "a returned sample below the surface";
    const float pdf = pdfPhong(b, kNormal, wo, s->wi);
    ASSERT_GT(s->pdf, 0.0f);
    ASSERT_FLOAT_EQ(s->pdf, pdf);
    const Color expected = evalPhong(b, kNormal, wo, s->wi) * cosI / pdf;
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(s->weight[c], expected[c], 1e-5f * (1.0f + expected[c])) << "channel " << c;
  }
  EXPECT_GT(accepted, 1000);
}

INSTANTIATE_TEST_SUITE_P(Brdfs, PhongSampling, ::testing::ValuesIn(allParams()), paramName);

// ∫ fr(wi, wo) cos(n, wi) dwi over the hemisphere by adaptive quadrature about
// the mirror direction; the integrand is continuous at the horizon (cos -> 0).
double albedo(const PhongBrdf& b, const vec3& wo) {
  const stats::SphereHistogram h = lobeHistogram(b, wo, 8);
  const int maxSplits = maxSplitsFor(b.exponent);
  return h.integrateAdaptive(
      [&](const vec3& w) {
        const float c = glm::dot(kNormal, w);
        return c > 0.0f ? double(luminance(evalPhong(b, kNormal, wo, w))) * c : 0.0;
      },
      1e-6, maxSplits);
}

// The quadrature's error (1e-6 tolerance; 2e-5 where float noise in cos^e
// stops the refinement) and the rounding slack of the lobe.
double albedoTolerance(const vec3& wo, float e) { return 2e-5 + lobeRoundingSlack(kNormal, wo, e); }

TEST(PhongEnergy, AlbedoIsAtMostOneForEveryIncidentAngleWhenKdPlusKsIsOne) {
  for (float e : {0.0f, 1.0f, 10.0f, 100.0f, 1000.0f, 10000.0f})
    for (float kd : {1.0f, 0.5f, 0.0f})
      for (float degrees : {0.0f, 15.0f, 30.0f, 45.0f, 60.0f, 75.0f, 85.0f, 89.0f}) {
        const PhongBrdf b = brdf(Color(kd), Color(1.0f - kd), e);
        const vec3 wo = viewAt(degrees);
        const double a = albedo(b, wo);
        EXPECT_LE(a, 1.0 + albedoTolerance(wo, e)) << "e " << e << " kd " << kd << " wo " << degrees << " deg";
        EXPECT_GT(a, 0.0);
      }
}

TEST(PhongEnergy, AlbedoAtNormalIncidenceIsExactlyKdPlusKs) {
  // With wo = n the lobe is centred on n and (e+2)/(2 pi) normalises
  // cos^e(theta) cos(theta) exactly: the bound is tight there.
  for (float e : {0.0f, 1.0f, 10.0f, 100.0f, 1000.0f, 10000.0f})
    for (float kd : {1.0f, 0.7f, 0.25f, 0.0f}) {
      const PhongBrdf b = brdf(Color(kd), Color(1.0f - kd), e);
      EXPECT_NEAR(albedo(b, kNormal), 1.0, albedoTolerance(kNormal, e)) << "e " << e << " kd " << kd;
    }
}

TEST(PhongEnergy, MonteCarloAlbedoMatchesQuadrature) {
  // The mean sample weight (0 for a rejected sample) estimates the albedo;
  // a z-test against the quadrature value, Sidak-corrected over the cases.
  const std::vector<std::pair<PhongBrdf, float>> cases = {
      {brdf(Color(0.3f), Color(0.7f), 5.0f), 60.0f}, {brdf(Color(0.1f), Color(0.9f), 300.0f), 85.0f}};
  const double alpha = stats::sidakAlpha(0.01, int(cases.size()));
  stats::Rng rng(0xa1be);
  for (const auto& [b, degrees] : cases) {
    const vec3 wo = viewAt(degrees);
    std::vector<double> w(200000);
    for (double& v : w) {
      const float uLobe = rng.uniform();
      const std::optional<BrdfSample> s = samplePhong(b, kNormal, wo, uLobe, rng.uniform2());
      v = s ? double(luminance(s->weight)) : 0.0;
    }
    const stats::MeanEstimate m = stats::estimateMean(w);
    const double z = stats::zScore(m.mean, m.varianceOfMean, albedo(b, wo), 0.0);
    EXPECT_GE(stats::normalTwoSidedP(z), alpha) << "mean " << m.mean << " vs " << albedo(b, wo) << " at " << degrees;
  }
}

TEST(PhongEval, IsReciprocal) {
  stats::Rng rng(0x7ec1);
  for (float e : {0.0f, 1.0f, 10.0f, 100.0f, 1000.0f, 10000.0f}) {
    const PhongBrdf b = brdf(Color(0.3f, 0.2f, 0.1f), Color(0.5f, 0.6f, 0.7f), e);
    for (int i = 0; i < 2000; ++i) {
      const vec3 n = rng.direction();
      vec3 wo = rng.direction(), wi = rng.direction();
      if (glm::dot(n, wo) < 0) wo = -wo;
      if (glm::dot(n, wi) < 0) wi = -wi;
      if (i % 2 == 0) wi = glm::normalize(mirror(wo, n) + 0.02f * rng.direction());  // inside the lobe
      const Color a = evalPhong(b, n, wo, wi), c = evalPhong(b, n, wi, wo);
      // Only the rounding of cos(alpha) differs between the two orders (a few
      // ulps): cos^e then moves by e * 8 * 2^-24 relative at most.
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(a[k], c[k], (1e-6f + e * 8.0f * 0x1p-24f) * a[k] + 1e-7f) << "e " << e;
    }
  }
}

TEST(PhongEval, GlossyLobeDoesNotAmplifyTheRoundedLengthOfUnitInputs) {
  // cos(alpha) must be dot(R, wi) / (|R| |wi|): for n = wo = normalize(0.3,
  // -0.2, 0.9) in float |R| = 1 + 3e-7, and cos^e would inflate fr and the
  // pdf by (1 + 3e-7)^e (0.3% at e = 1e4, an albedo of 1.0035).
  stats::Rng rng(0x1e46);
  for (float e : {100.0f, 1000.0f, 10000.0f}) {
    const PhongBrdf b = brdf(Color(0.0f), Color(1.0f), e);
    for (int i = 0; i < 1000; ++i) {
      const vec3 n = glm::normalize(rng.direction() * 3.7f);
      vec3 wo = glm::normalize(rng.direction() * 1.3f);
      if (glm::dot(n, wo) < 0.1f) continue;
      const vec3 r = mirror(wo, n);
      const vec3 wi = glm::normalize(r + (0.5f / std::sqrt(e)) * rng.direction());
      if (glm::dot(n, wi) <= 0.0f) continue;
      // Reference in double from the same float inputs, each normalised exactly.
      const glm::dvec3 nd = glm::normalize(glm::dvec3(n)), wod = glm::normalize(glm::dvec3(wo)),
                       wid = glm::normalize(glm::dvec3(wi));
      const glm::dvec3 rd = 2.0 * glm::dot(nd, wod) * nd - wod;
      const double ref = (e + 2.0) / (2.0 * M_PI) * std::pow(glm::dot(rd, wid), double(e));
      // An implementation exact up to rounding the cosine (a few ulps) is
      // within e 2^-22 relative.
      ASSERT_NEAR(double(evalPhong(b, n, wo, wi).g), ref, ref * e * 0x1p-22) << "e " << e;
      const double refPdf = (e + 1.0) / (2.0 * M_PI) * std::pow(glm::dot(rd, wid), double(e));
      ASSERT_NEAR(double(pdfPhong(b, n, wo, wi)), refPdf, refPdf * e * 0x1p-22) << "e " << e;
    }
  }
}

TEST(PhongEval, MatchesTheLafortuneWillemsFormula) {
  const PhongBrdf b = brdf(Color(0.3f, 0.2f, 0.1f), Color(0.5f, 0.6f, 0.7f), 12.0f);
  const vec3 wo = viewAt(30.0f), r = mirror(wo, kNormal);
  const Frame f(r);
  for (float alphaDeg : {0.0f, 5.0f, 20.0f, 40.0f}) {
    const float a = alphaDeg * kPi / 180.0f;
    const vec3 wi = f.toWorld(vec3(std::sin(a) * 0.6f, std::sin(a) * 0.8f, std::cos(a)));
    ASSERT_GT(glm::dot(kNormal, wi), 0.0f);
    const Color expected = b.kd / kPi + b.ks * (b.exponent + 2.0f) / (2.0f * kPi) * std::pow(std::cos(a), b.exponent);
    const Color got = evalPhong(b, kNormal, wo, wi);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], expected[k], 1e-5f * expected[k]) << alphaDeg;
  }
}

TEST(PhongEval, IsZeroWhenEitherDirectionIsBelowTheSurface) {
  const PhongBrdf b = brdf(Color(0.5f), Color(0.5f), 1.0f);
  const vec3 up = viewAt(30.0f), down = -viewAt(10.0f);
  EXPECT_TRUE(isBlack(evalPhong(b, kNormal, up, down)));
  EXPECT_TRUE(isBlack(evalPhong(b, kNormal, down, up)));
  EXPECT_FALSE(samplePhong(b, kNormal, down, 0.2f, vec2(0.3f, 0.4f)).has_value());
}

// Lobe selection (DIGEST item 9): P(diffuse) = pd / (pd + ps), P(glossy) =
// ps / (pd + ps), pd = max(kd), ps = max(ks). Here pd = 0.6, ps = 0.3:
// P(diffuse) = 2/3, P(glossy) = 1/3. (The slide divides ps by the already
// normalised P(d) instead, which does not give 1/3 and does not sum to 1.)
// The normal is exactly unit here (+z), so that R = n exactly and cos^1e4 at R is 1.
const PhongBrdf kSelection = brdf(Color(0.2f, 0.6f, 0.1f), Color(0.3f, 0.1f, 0.2f), 10000.0f);
const vec3 kUp(0.0f, 0.0f, 1.0f);

TEST(PhongLobeSelection, LobeVariableBelowPDiffusePicksDiffuseAndAbovePicksGlossy) {
  // wo = n, so R = n. With u = (0.3, 0.25) the diffuse lobe gives cos(theta) =
  // sqrt(0.25) = 0.5, the e = 1e4 glossy lobe cos(alpha) = 0.25^(1/10001) ~ 1.
  const vec2 u(0.3f, 0.25f);
  const float split = 2.0f / 3.0f;
  for (float uLobe : {0.0f, 0.3f, split - 1e-4f}) {
    const auto s = samplePhong(kSelection, kUp, kUp, uLobe, u);
    ASSERT_TRUE(s.has_value());
    EXPECT_NEAR(glm::dot(kUp, s->wi), 0.5f, 1e-4f) << "uLobe " << uLobe << " should pick the diffuse lobe";
  }
  for (float uLobe : {split + 1e-4f, 0.9f, 0.99999f}) {
    const auto s = samplePhong(kSelection, kUp, kUp, uLobe, u);
    ASSERT_TRUE(s.has_value());
    EXPECT_GT(glm::dot(kUp, s->wi), 0.999f) << "uLobe " << uLobe << " should pick the glossy lobe";
  }
}

TEST(PhongLobeSelection, PdfIsTheMixtureWithMaxComponentsNormalisedByTheirSum) {
  const float e = kSelection.exponent;
  // Far from the lobe (60 degrees, cos^1e4 = 0) only the diffuse term is left.
  const vec3 w60 = Frame(kUp).toWorld(vec3(std::sqrt(0.75f), 0.0f, 0.5f));
  const float pDiffuse = pdfPhong(kSelection, kUp, kUp, w60) / (0.5f * kInvPi);
  EXPECT_NEAR(pDiffuse, 2.0f / 3.0f, 1e-5f);
  // At R = n both terms: P(d) / pi + P(g) (e + 1) / (2 pi).
  const float pGlossy = (pdfPhong(kSelection, kUp, kUp, kUp) - pDiffuse * kInvPi) / ((e + 1.0f) / kTwoPi);
  EXPECT_NEAR(pGlossy, 1.0f / 3.0f, 1e-4f);
  EXPECT_NEAR(pDiffuse + pGlossy, 1.0f, 1e-4f);
}

TEST(PhongLobeSelection, FrequenciesFollowMaxComponents) {
  // Classify 1e5 samples by lobe (cos(n, wi) > 0.999 only happens for the
  // glossy lobe, or for the diffuse one with probability 0.002): binomial z-test.
  stats::Rng rng(0x10be);
  const int n = 100000;
  int glossy = 0;
  for (int i = 0; i < n; ++i) {
    const float uLobe = rng.uniform();
    const auto s = samplePhong(kSelection, kUp, kUp, uLobe, vec2(rng.uniform(), 0.25f));
    ASSERT_TRUE(s.has_value());
    if (glm::dot(kUp, s->wi) > 0.999f) ++glossy;
  }
  const double p = 1.0 / 3.0;
  const double z = (glossy - n * p) / std::sqrt(n * p * (1 - p));
  EXPECT_GE(stats::normalTwoSidedP(z), 0.01) << glossy << " glossy of " << n;
}

TEST(PhongLobeSelection, BlackSurfaceAbsorbs) {
  const PhongBrdf black = brdf(Color(0.0f), Color(0.0f), 10.0f);
  EXPECT_FALSE(samplePhong(black, kNormal, viewAt(20.0f), 0.5f, vec2(0.5f)).has_value());
  EXPECT_EQ(pdfPhong(black, kNormal, viewAt(20.0f), kNormal), 0.0f);
  EXPECT_TRUE(isBlack(evalPhong(black, kNormal, viewAt(20.0f), kNormal)));
  EXPECT_EQ(phongReflectance(black), 0.0f);
}

TEST(PhongEnergyConservation, ScalesOnlyChannelsWhoseSumExceedsOne) {
  PhongBrdf b = brdf(Color(0.8f, 0.3f, 0.5f), Color(0.6f, 0.2f, 0.5f), 7.0f);
  EXPECT_TRUE(b.enforceEnergyConservation());
  EXPECT_FLOAT_EQ(b.kd.r, 0.8f / 1.4f);
  EXPECT_FLOAT_EQ(b.ks.r, 0.6f / 1.4f);
  EXPECT_FLOAT_EQ(b.kd.g, 0.3f);
  EXPECT_FLOAT_EQ(b.ks.g, 0.2f);
  EXPECT_FLOAT_EQ(b.kd.b, 0.5f);  // exactly 1: unchanged
  EXPECT_FLOAT_EQ(b.ks.b, 0.5f);
  EXPECT_EQ(b.exponent, 7.0f);
  for (int c = 0; c < 3; ++c) EXPECT_LE(b.kd[c] + b.ks[c], 1.0f + 1e-6f);
  EXPECT_FALSE(b.enforceEnergyConservation()) << "a second pass has nothing to do";
}

TEST(PhongEnergyConservation, LeavesConservingBrdfsAlone) {
  PhongBrdf b = brdf(Color(0.2f, 0.4f, 0.0f), Color(0.3f, 0.1f, 0.9f), 3.0f);
  const PhongBrdf before = b;
  EXPECT_FALSE(b.enforceEnergyConservation());
  EXPECT_EQ(b.kd, before.kd);
  EXPECT_EQ(b.ks, before.ks);
}

TEST(PhongReflectance, IsMaxChannelOfKdPlusKsClampedToOne) {
  EXPECT_FLOAT_EQ(phongReflectance(brdf(Color(0.2f, 0.5f, 0.1f), Color(0.1f, 0.1f, 0.6f), 4.0f)), 0.7f);
  EXPECT_FLOAT_EQ(phongReflectance(brdf(Color(0.9f), Color(0.9f), 4.0f)), 1.0f);
  EXPECT_FLOAT_EQ(phongReflectance(brdf(Color(0.0f), Color(0.0f, 0.0f, 0.4f), 4.0f)), 0.4f);
}

TEST(PhongReflectance, IsPositiveWheneverTheBrdfIsNot) {
  // Russian roulette must never kill a path on a surface that reflects.
  EXPECT_GT(phongReflectance(brdf(Color(1e-6f, 0.0f, 0.0f), Color(0.0f), 0.0f)), 0.0f);
  EXPECT_GT(phongReflectance(brdf(Color(0.0f), Color(0.0f, 0.0f, 1e-6f), 100.0f)), 0.0f);
}

}  // namespace
}  // namespace tessera
