// The transcendentals of lane_transcendentals.h: accurate to 2 ulp (3 for
// exp2m1, atan2 and acos) against libm in double, right at their special values, and, lane by lane, the
// bits of the scalar call for every input, special or not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "lane_functions.h"

namespace tessera {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

uint32_t bitsOf(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// |got - want| in units of the float spacing at want.
double ulpError(float got, double want) {
  const float w = float(want);
  const double spacing = double(std::nextafter(std::fabs(w), kInf)) - std::fabs(w);
  return std::fabs(double(got) - want) / spacing;
}

// Inputs spread over many binades and uniform within them, plus the edges of
// every reduction interval.
std::vector<float> logUniform(float lo, float hi, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> e(std::log2(double(lo)), std::log2(double(hi)));
  std::vector<float> v;
  for (int i = 0; i < n; ++i) v.push_back(float(std::exp2(e(rng))));
  return v;
}

std::vector<float> uniform(float lo, float hi, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v;
  for (int i = 0; i < n; ++i) v.push_back(u(rng));
  return v;
}

double worstUlp(const std::vector<float>& xs, const std::function<float(float)>& f,
                const std::function<double(double)>& ref) {
  double worst = 0.0;
  for (float x : xs) worst = std::max(worst, ulpError(f(x), ref(double(x))));
  return worst;
}

TEST(LaneTranscendentals, WithinTwoOrThreeUlpOfLibmInDouble) {
  EXPECT_LE(worstUlp(logUniform(1e-38f, 3e38f, 200000, 1), [](float x) { return laneLog2(x); },
                     [](double x) { return std::log2(x); }),
            2.0);
  EXPECT_LE(worstUlp(logUniform(1e-44f, 1e-38f, 20000, 2), [](float x) { return laneLog2(x); },
                     [](double x) { return std::log2(x); }),
            2.0)
      << "denormals";
  // Near 1, where log2 is small and its relative precision matters (a Phong lobe of exponent 1e4).
  EXPECT_LE(worstUlp(uniform(0.99f, 1.01f, 200000, 3), [](float x) { return laneLog2(x); },
                     [](double x) { return std::log2(x); }),
            2.0);
  EXPECT_LE(worstUlp(uniform(-126.0f, 127.9f, 200000, 4), [](float x) { return laneExp2(x); },
                     [](double x) { return std::exp2(x); }),
            2.0);
  EXPECT_LE(worstUlp(uniform(-2.0f, 2.0f, 200000, 5), [](float x) { return laneExp2m1(x); },
                     [](double x) { return std::expm1(x * std::log(2.0)); }),
            3.0);
  EXPECT_LE(worstUlp(logUniform(1e-30f, 0.5f, 100000, 6), [](float x) { return laneExp2m1(-x); },
                     [](double x) { return std::expm1(-x * std::log(2.0)); }),
            2.0)
      << "tiny negative exponents (1 - cos of a sharp lobe)";
  // e^x through 2^(x log2 e): the product's rounding costs |x| ulp more.
  double worstExp = 0.0;
  for (float x : uniform(-8.0f, 8.0f, 100000, 10))
    worstExp = std::max(worstExp, ulpError(laneExp(x), std::exp(double(x))) - std::fabs(x));
  EXPECT_LE(worstExp, 2.0);
  const double twoPi = 2.0 * 3.14159265358979323846;
  // Only where the result is not a cancellation near a zero of sin or cos
  // (there the error is absolute, checked below).
  auto awayFromZeros = [](std::vector<float> v, bool forSin) {
    std::vector<float> kept;
    for (float u : v) {
      const double q = std::fmod(std::fabs(double(u)) * 4.0 + (forSin ? 0.0 : 1.0), 2.0);
      if (std::fabs(q - 1.0) < 0.98) kept.push_back(u);
    }
    return kept;
  };
  const std::vector<float> turns = uniform(-3.0f, 3.0f, 200000, 7);
  EXPECT_LE(worstUlp(awayFromZeros(turns, true), [](float u) { return laneSinCos2Pi(u).sin; },
                     [&](double u) { return std::sin(twoPi * u); }),
            2.0);
  EXPECT_LE(worstUlp(awayFromZeros(turns, false), [](float u) { return laneSinCos2Pi(u).cos; },
                     [&](double u) { return std::cos(twoPi * u); }),
            2.0);
  double absolute = 0.0;
  for (float u : turns) {
    const LaneSinCos<float> sc = laneSinCos2Pi(u);
    absolute = std::max({absolute, std::fabs(sc.sin - std::sin(twoPi * u)), std::fabs(sc.cos - std::cos(twoPi * u))});
  }
  EXPECT_LE(absolute, 1.2e-7);
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> c(-10.0f, 10.0f);
  double worstAtan = 0.0, worstAcos = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const float y = c(rng) * (i % 3 == 0 ? 1e-3f : 1.0f), x = c(rng);
    worstAtan = std::max(worstAtan, ulpError(laneAtan2(y, x), std::atan2(double(y), double(x))));
    const float a = std::clamp(c(rng) * 0.1f, -1.0f, 1.0f);
    worstAcos = std::max(worstAcos, ulpError(laneAcos(a), std::acos(double(a))));
  }
  EXPECT_LE(worstAtan, 3.0);
  EXPECT_LE(worstAcos, 3.0);
  double nearOne = 0.0;
  for (float x : uniform(0.999f, 1.0f, 100000, 9)) nearOne = std::max(nearOne, ulpError(laneAcos(x), std::acos(double(x))));
  EXPECT_LE(nearOne, 3.0) << "acos near 1 (directions near a probe's pole)";
}

TEST(LaneTranscendentals, SpecialValues) {
  EXPECT_EQ(laneLog2(0.0f), -kInf);
  EXPECT_EQ(laneLog2(-0.0f), -kInf);
  EXPECT_EQ(laneLog2(kInf), kInf);
  EXPECT_TRUE(std::isnan(laneLog2(-1.0f)));
  EXPECT_TRUE(std::isnan(laneLog2(kNan)));
  EXPECT_EQ(laneLog2(1.0f), 0.0f);
  EXPECT_EQ(laneLog2(0.25f), -2.0f);
  EXPECT_EQ(laneLog2(1024.0f), 10.0f);
  EXPECT_EQ(laneExp2(0.0f), 1.0f);
  EXPECT_EQ(laneExp2(10.0f), 1024.0f);
  EXPECT_EQ(laneExp2(-149.0f), std::numeric_limits<float>::denorm_min());
  EXPECT_EQ(laneExp2(-kInf), 0.0f);
  EXPECT_EQ(laneExp2(-1000.0f), 0.0f);
  EXPECT_EQ(laneExp2(128.0f), kInf);
  EXPECT_EQ(laneExp2(kInf), kInf);
  EXPECT_TRUE(std::isnan(laneExp2(kNan)));
  EXPECT_EQ(laneExp2m1(0.0f), 0.0f);
  EXPECT_EQ(laneExp2m1(-kInf), -1.0f);
  EXPECT_EQ(lanePow(0.0f, 3.0f), 0.0f);
  EXPECT_EQ(lanePow(1.0f, 1e4f), 1.0f);
  EXPECT_EQ(lanePow(0.5f, 2.0f), 0.25f);
  EXPECT_EQ(lanePow(0.0f, 0.0f), 1.0f);  // a Phong lobe of exponent 0 at cos 0
  EXPECT_EQ(lanePow(kInf, 0.0f), 1.0f);
  EXPECT_EQ(lanePow(0.0f, -1.0f), kInf);
  EXPECT_EQ(laneExp2(-140.5f), float(std::exp2(-140.5)));  // rounded once into the denormals
  EXPECT_EQ(laneExp2(-126.25f), float(std::exp2(-126.25)));
  // Quarter turns land exactly on the axes.
  for (int k = -8; k <= 8; ++k) {
    const LaneSinCos<float> sc = laneSinCos2Pi(0.25f * float(k));
    const int q = ((k % 4) + 4) % 4;
    EXPECT_EQ(sc.sin, q == 1 ? 1.0f : q == 3 ? -1.0f : 0.0f) << k;
    EXPECT_EQ(sc.cos, q == 0 ? 1.0f : q == 2 ? -1.0f : 0.0f) << k;
  }
  EXPECT_EQ(laneAtan2(0.0f, 0.0f), 0.0f);
  EXPECT_EQ(laneAtan2(0.0f, 1.0f), 0.0f);
  EXPECT_FLOAT_EQ(laneAtan2(1.0f, 0.0f), 1.57079637f);
  EXPECT_FLOAT_EQ(laneAtan2(0.0f, -1.0f), 3.14159274f);
  EXPECT_FLOAT_EQ(laneAtan2(-1.0f, -1.0f), -2.35619450f);
  // The sign of a zero y is not kept (the header says so): never -pi.
  EXPECT_EQ(laneAtan2(-0.0f, 1.0f), 0.0f);
  EXPECT_FLOAT_EQ(laneAtan2(-0.0f, -1.0f), 3.14159274f);
  EXPECT_EQ(laneAtan2(0.0f, -0.0f), 0.0f);
  EXPECT_TRUE(std::isnan(laneAtan2(kNan, 1.0f)));
  EXPECT_TRUE(std::isnan(laneAtan2(1.0f, kNan)));
  EXPECT_EQ(laneAcos(1.0f), 0.0f);
  EXPECT_FLOAT_EQ(laneAcos(-1.0f), 3.14159274f);
  EXPECT_FLOAT_EQ(laneAcos(0.0f), 1.57079637f);
}

// Inputs for the lane tests: zeros of both signs, denormals, huge values,
// infinities and NaN mixed with ordinary numbers in the same vector.
class LaneInputs {
 public:
  explicit LaneInputs(uint32_t seed) : rng_(seed), u_(-1.0f, 1.0f) {}
  float operator()(int round) {
    static const float specials[] = {0.0f,   -0.0f,       1e-40f,      -1e-40f, 3e38f,        -3e38f, kInf,
                                     -kInf,  kNan,        1.0f,        0.5f,    0.125f,       0.375f, -0.25f,
                                     1.41421354f, 0.70710677f, 0.414213568f, 128.0f, -150.5f};
    switch (round % 4) {
      case 0: return specials[size_t(rng_() % (sizeof specials / sizeof specials[0]))];
      case 1: return u_(rng_);
      case 2: return u_(rng_) * 200.0f;
      default: return std::ldexp(u_(rng_), int(rng_() % 260) - 150);
    }
  }

 private:
  std::mt19937 rng_;
  std::uniform_real_distribution<float> u_;
};

using lane_test::kFunctionNames;
using lane_test::kFunctions;

// The bits of N lanes, lane by lane, against the scalar call's.
template <int N>
void expectLanesAreTheBitsOfOneAtATime(uint32_t seed, int rounds,
                                       void (*lanes)(const float*, const float*, float (*)[N])) {
  LaneInputs input(seed);
  for (int round = 0; round < rounds; ++round) {
    float x[N], y[N], wide[kFunctions][N];
    for (int i = 0; i < N; ++i) {
      x[i] = input(round + i);
      y[i] = input(round + 2 * i + 1);
    }
    lanes(x, y, wide);
    for (int i = 0; i < N; ++i) {
      float one[kFunctions][1];
      lane_test::transcendentalsInLanes<float, 1>(&x[i], &y[i], one);
      for (int f = 0; f < kFunctions; ++f)
        ASSERT_EQ(bitsOf(wide[f][i]), bitsOf(one[f][0]))
            << kFunctionNames[f] << "(" << x[i] << ", " << y[i] << ") round " << round << " lane " << i;
    }
  }
}

// Every lane of a Float4 call is the scalar call's bits.
TEST(LaneTranscendentals, FourLanesAreTheBitsOfOneAtATime) {
  expectLanesAreTheBitsOfOneAtATime<4>(23, 50000, lane_test::transcendentalsInLanes<Float4, 4>);
}

#if TESSERA_AVX2_LANE_TESTS
// And every lane of a Float8 call, compiled for AVX2 in a file of its own.
TEST(LaneTranscendentals, EightAvx2LanesAreTheBitsOfOneAtATime) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2";
  expectLanesAreTheBitsOfOneAtATime<8>(29, 25000, lane_test::transcendentalsInEightLanes);
}
#endif

}  // namespace
}  // namespace tessera
