// Warping uniform samples (seed DIGEST items 7, 10, 11): every warp's samples
// follow its pdf (Pearson chi-square, 1e6 samples), and every pdf integrates
// to one.
#include "render/warp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSamples = 1000000;
// Chi-square runs in this file: cosine hemisphere, uniform sphere, triangle,
// five Phong exponents.
constexpr int kChi2Runs = 8;
const double kAlpha = stats::sidakAlpha(0.01, kChi2Runs);

const float kExponents[] = {1.0f, 10.0f, 100.0f, 1000.0f, 10000.0f};

TEST(CosineHemisphere, SamplesFollowCosThetaOverPi) {
  stats::Rng rng(0x5eed0001);
  stats::SphereHistogram h(20, 40);
  for (int i = 0; i < kSamples; ++i) {
    const vec3 d = squareToCosineHemisphere(rng.uniform2());
    ASSERT_NEAR(glm::length(d), 1.0f, 1e-5f);
    ASSERT_GE(d.z, 0.0f);
    h.add(d);
  }
  // The pdf is 0 below the horizon, so any sample there fails the test at once.
  const auto r = stats::chi2Test(h.observed(),
                                 h.expectedAdaptive([](const vec3& d) { return cosineHemispherePdf(d.z); }, kSamples),
                                 kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(CosineHemisphere, PdfIntegratesToOneAndVanishesBelowTheHorizon) {
  const stats::SphereHistogram h(20, 40);
  EXPECT_NEAR(h.integrateAdaptive([](const vec3& d) { return cosineHemispherePdf(d.z); }, 1e-7), 1.0, 1e-6);
  EXPECT_EQ(cosineHemispherePdf(0.0f), 0.0f);
  EXPECT_EQ(cosineHemispherePdf(-0.5f), 0.0f);
  EXPECT_FLOAT_EQ(cosineHemispherePdf(1.0f), kInvPi);
}

TEST(UniformSphere, SamplesAreUniformOverTheSphere) {
  stats::Rng rng(0x5eed0002);
  stats::SphereHistogram h(20, 40, vec3(0.3f, -0.5f, 0.8f));
  for (int i = 0; i < kSamples; ++i) {
    const vec3 d = squareToUniformSphere(rng.uniform2());
    ASSERT_NEAR(glm::length(d), 1.0f, 1e-5f);
    h.add(d);
  }
  const auto r = stats::chi2Test(h.observed(), h.expected([](const vec3&) { return 0.25 / M_PI; }, kSamples), kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(UniformTriangle, BarycentricsAreUniformOverTheTriangle) {
  // Cells of an N x N grid over (b1, b2) in [0,1]^2: a cell below the diagonal
  // b1 + b2 = 1 has area 1/N^2, a cell on it exactly half of that (the
  // diagonal is its own diagonal), cells above it none. The triangle's area is 1/2.
  constexpr int N = 30;
  stats::Rng rng(0x5eed0003);
  std::vector<double> observed(size_t(N) * N, 0.0), expected(size_t(N) * N, 0.0);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      const double area = i + j < N - 1 ? 1.0 / (N * N) : i + j == N - 1 ? 0.5 / (N * N) : 0.0;
      expected[size_t(i) * N + j] = kSamples * area / 0.5;
    }
  for (int k = 0; k < kSamples; ++k) {
    const vec2 b = squareToUniformTriangle(rng.uniform2());
    const float b0 = 1.0f - b.x - b.y;
    ASSERT_GE(b.x, 0.0f);
    ASSERT_GE(b.y, 0.0f);
    ASSERT_GE(b0, -1e-6f);
    const int i = std::min(N - 1, int(b.x * N)), j = std::min(N - 1, int(b.y * N));
    observed[size_t(i) * N + j] += 1.0;
  }
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

class PhongLobe : public ::testing::TestWithParam<float> {};

TEST_P(PhongLobe, SamplesFollowPhongLobePdf) {
  const float e = GetParam();
  stats::Rng rng(0x5eed0100 + uint64_t(e));
  // The lobe's mass lies within 1 - cos(alpha) ~ 1/(e+1): bins resolve it.
  stats::SphereHistogram h(stats::SphereHistogram::lobeCosEdges(1.0 / (e + 1.0), 14, 6), 40, vec3(0, 0, 1));
  for (int i = 0; i < kSamples; ++i) {
    const vec3 d = squareToPhongLobe(rng.uniform2(), e);
    ASSERT_NEAR(glm::length(d), 1.0f, 1e-5f);
    h.add(d);
  }
  const auto pdf = [e](const vec3& d) { return double(phongLobePdf(d.z, e)); };
  const auto r = stats::chi2Test(h.observed(), h.expectedAdaptive(pdf, kSamples), kAlpha);
  EXPECT_TRUE(r.passed) << "exponent " << e << "\n" << r.report;
}

TEST_P(PhongLobe, PdfIntegratesToOne) {
  const float e = GetParam();
  const stats::SphereHistogram h(stats::SphereHistogram::lobeCosEdges(1.0 / (e + 1.0), 14, 6), 4, vec3(0, 0, 1));
  const double integral = h.integrateAdaptive([e](const vec3& d) { return double(phongLobePdf(d.z, e)); }, 1e-6);
  // Quadrature error <= 1e-6, plus the rounding of the pdf's float argument:
  // |d cos| <= 2^-25 changes cos^e by at most e 2^-25 relative. A wrong
  // normalisation (e+2 for e+1, pi for 2 pi) is off by far more for e <= 1e3.
  EXPECT_NEAR(integral, 1.0, 1e-6 + double(e) * 0x1p-25) << "exponent " << e;
}

INSTANTIATE_TEST_SUITE_P(Exponents, PhongLobe, ::testing::ValuesIn(kExponents),
                         [](const ::testing::TestParamInfo<float>& info) {
                           return "Exponent" + std::to_string(int(info.param));
                         });

TEST(PhongLobe, PdfIsZeroBehindTheLobeAxisPlane) {
  for (float e : kExponents) {
    EXPECT_EQ(phongLobePdf(0.0f, e), 0.0f);
    EXPECT_EQ(phongLobePdf(-0.3f, e), 0.0f);
    EXPECT_FLOAT_EQ(phongLobePdf(1.0f, e), (e + 1.0f) / kTwoPi);
  }
}

TEST(PowCos, MatchesLongDoublePowForLargeExponentsNearOne) {
  for (float e : {0.5f, 1.0f, 10.0f, 1000.0f, 10000.0f})
    for (float c : {0.2f, 0.9f, 0.999f, 0.99999f, 0.9999999f, 1.0f}) {
      const long double exact = std::pow((long double)c, (long double)e);
      EXPECT_NEAR(double(powCos(c, e)), double(exact), 1e-6 * double(exact) + 1e-37) << "cos " << c << " e " << e;
    }
  EXPECT_EQ(powCos(0.5f, 0.0f), 1.0f);
  EXPECT_EQ(powCos(-0.5f, 3.0f), 0.0f);
}

}  // namespace
}  // namespace tessera
