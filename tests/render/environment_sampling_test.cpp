// Importance sampling the environment (seed DIGEST items 12-13): the
// directions Environment::sample draws follow Environment::pdf over the sphere
// (chi-square, 1e6 samples; for the angular map the texels' corners outside
// the disk are failed samples), the pdf integrates to one, a sample carries
// the radiance eval() sees in its direction, and bad probes are rejected.
#include "render/environment.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "render/errors.h"
#include "render/scene_builder.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSamples = 1000000;

struct Probe {
  const char* name;
  int width, height;
  std::optional<ProbeMapping> mapping;
  float rotationDeg;
  // Texels `brightFactor` times brighter than the rest: (x, y) pairs.
  std::vector<std::pair<int, int>> bright;
  float brightFactor = 1e4f;
};

void PrintTo(const Probe& p, std::ostream* os) { *os << p.name; }

// A deterministic, coloured, uneven image; some texels black.
FloatImage makeImage(const Probe& p) {
  FloatImage img;
  img.width = p.width;
  img.height = p.height;
  img.channels = 3;
  img.pixels.resize(size_t(p.width) * p.height * 3);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      const uint32_t h = uint32_t(x * 73856093u) ^ uint32_t(y * 19349663u) ^ 0x5bd1e995u;
      float v = 0.2f + 0.8f * float((h >> 8) % 1000u) / 1000.0f;
      if (p.width * p.height > 4 && (x + 2 * y) % 7 == 3) v = 0.0f;  // black texels are never sampled
      for (const auto& b : p.bright)
        if (b.first == x && b.second == y) v *= p.brightFactor;
      const Color c = v * Color(1.0f, 0.6f + 0.1f * float(x % 3), 0.3f + 0.2f * float(y % 2));
      for (int k = 0; k < 3; ++k) img.pixels[(size_t(y) * p.width + x) * 3 + size_t(k)] = c[k];
    }
  return img;
}

Environment makeEnvironment(const Probe& p) {
  EnvironmentOptions options;
  options.mapping = p.mapping;
  options.rotationDeg = p.rotationDeg;
  return Environment(makeImage(p), options, p.name);
}

const Probe kProbes[] = {
    {"LatLong1x1", 1, 1, std::nullopt, 0.0f, {}},
    {"LatLong4x2", 4, 2, std::nullopt, 0.0f, {}},
    {"LatLong6x3", 6, 3, ProbeMapping::LatLong, 0.0f, {}},
    {"LatLongHdr16x8", 16, 8, std::nullopt, 0.0f, {{3, 2}, {11, 5}, {7, 0}}},
    {"LatLongHdr16x8Rotated37", 16, 8, std::nullopt, 37.0f, {{3, 2}, {11, 5}, {7, 0}}},
    {"Angular1x1", 1, 1, ProbeMapping::Angular, 0.0f, {}},
    {"Angular2x2", 2, 2, std::nullopt, 0.0f, {}},
    {"Angular3x3", 3, 3, std::nullopt, 0.0f, {}},
    {"AngularHdr16x16", 16, 16, std::nullopt, 0.0f, {{8, 8}, {1, 8}, {12, 3}}},
    {"AngularHdr16x16Rotated37", 16, 16, ProbeMapping::Angular, 37.0f, {{8, 8}, {1, 8}, {12, 3}}},
    // A sun of one texel, a million times the sky: the sky beside it in its
    // row keeps its own share (the conditional tables are floats).
    {"LatLongSun64x32", 64, 32, std::nullopt, 0.0f, {{41, 9}}, 1e6f},
    {"AngularSun32x32", 32, 32, std::nullopt, 0.0f, {{20, 11}}, 1e6f},
};
constexpr int kChi2Runs = int(std::size(kProbes));
const double kAlpha = stats::sidakAlpha(0.01, kChi2Runs);

// The world direction of probe-frame direction d: rotation by +angle about +Y
// (right-hand rule), as glm builds it.
vec3 probeToWorld(const vec3& d, float degrees) {
  return vec3(glm::rotate(glm::mat4(1.0f), glm::radians(degrees), glm::vec3(0, 1, 0)) * glm::vec4(d, 0.0f));
}

// The probe mappings of CONTRACT.md and DIGEST item 12, written out again in
// double so that the histogram below does not rest on probe_mapping.cpp.
// Image point (s, t) in [0,1]^2, t down; forward = -Z, up = +Y.
struct Mapping {
  ProbeMapping kind;
  double rotation;  // radians about +Y

  glm::dvec3 toWorld(const glm::dvec3& p) const {
    const double c = std::cos(rotation), s = std::sin(rotation);
    return {c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
  }
  glm::dvec3 toProbe(const glm::dvec3& w) const {
    const double c = std::cos(rotation), s = std::sin(rotation);
    return {c * w.x - s * w.z, w.y, s * w.x + c * w.z};
  }
  glm::dvec2 image(const glm::dvec3& world) const {
    const glm::dvec3 d = glm::normalize(toProbe(world));
    if (kind == ProbeMapping::LatLong)
      return {0.5 + std::atan2(d.x, -d.z) / (2.0 * M_PI), std::atan2(std::hypot(d.x, d.z), d.y) / M_PI};
    const double planar = std::hypot(d.x, d.y);
    if (planar == 0.0) return d.z < 0.0 ? glm::dvec2(0.5, 0.5) : glm::dvec2(1.0, 0.5);
    const double rho = std::atan2(planar, -d.z) / M_PI;  // angle from forward / pi
    return {0.5 * (1.0 + d.x / planar * rho), 0.5 * (1.0 - d.y / planar * rho)};
  }
  double rho(double s, double t) const { return std::hypot(2.0 * s - 1.0, 1.0 - 2.0 * t); }
  // nullopt outside the angular disk.
  std::optional<glm::dvec3> direction(double s, double t) const {
    if (kind == ProbeMapping::LatLong) {
      const double phi = (s - 0.5) * 2.0 * M_PI, theta = t * M_PI;
      return toWorld({std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)});
    }
    const double u = 2.0 * s - 1.0, v = 1.0 - 2.0 * t, r = std::hypot(u, v);
    if (r > 1.0) return std::nullopt;
    if (r == 0.0) return toWorld({0.0, 0.0, -1.0});
    const double a = M_PI * r;
    return toWorld({std::sin(a) * u / r, std::sin(a) * v / r, -std::cos(a)});
  }
  // dω / (ds dt).
  double jacobian(double s, double t) const {
    if (kind == ProbeMapping::LatLong) return 2.0 * M_PI * M_PI * std::sin(M_PI * t);
    const double r = rho(s, t);
    return r < 1e-9 ? 4.0 * M_PI * M_PI : 4.0 * M_PI * std::sin(M_PI * r) / r;
  }
};

Mapping mappingOf(const Probe& p, const Environment& env) {
  return Mapping{env.mapping(), double(p.rotationDeg) * M_PI / 180.0};
}

// How far (in texels) a world direction's image point lies from the nearest texel edge.
double distanceToTexelEdge(const Probe& p, const Mapping& m, const vec3& world) {
  const glm::dvec2 st = m.image(glm::dvec3(world));
  const double x = st.x * p.width, y = st.y * p.height;
  return std::min(std::abs(x - std::round(x)), std::abs(y - std::round(y)));
}

// The cap of this angle around the angular map's back direction (+Z in the
// probe frame, the disk's rim) is left out of the angular checks below: see
// EnvironmentAngular.PdfIsAccurateNearTheBackDirection (a known bug).
// Inside it the float pdf of the current code is noisy even apart from the
// bug (d.z is rounded to 2^-24, so acos(-d.z) moves psi by 2^-24 / psi, a
// relative 6e-6 at the cap's edge) and would stall the quadrature.
constexpr double kBackCapRadians = 0.1;

// A histogram over the sphere whose cells are the preimages of a grid of
// image cells, `sub` x `sub` per texel, so that the piecewise-constant pdf is
// smooth inside every cell. The last cell gathers everything else: failed
// samples and, for the angular map, the back cap.
class ProbeCellHistogram {
 public:
  ProbeCellHistogram(const Probe& p, const Mapping& m, int subX, int subY)
      : m_(m), nx_(p.width * subX), ny_(p.height * subY), counts_(size_t(nx_) * ny_ + 1, 0.0) {
    rhoMax_ = m.kind == ProbeMapping::Angular ? 1.0 - kBackCapRadians / M_PI : 2.0;
  }
  void add(const vec3& world) {
    const glm::dvec2 st = m_.image(glm::dvec3(world));
    if (m_.kind == ProbeMapping::Angular && m_.rho(st.x, st.y) > rhoMax_) {
      counts_.back() += 1.0;
      return;
    }
    const int x = std::clamp(int(st.x * nx_), 0, nx_ - 1), y = std::clamp(int(st.y * ny_), 0, ny_ - 1);
    counts_[size_t(y) * nx_ + x] += 1.0;
  }
  void addFailure() { counts_.back() += 1.0; }
  const std::vector<double>& observed() const { return counts_; }

  // ∫ pdf dω over each cell = ∫∫ pdf(w(s, t)) J(s, t) ds dt. The integrand
  // is constant per texel for latlong and smooth for angular, but the angular
  // region rho <= rhoMax cuts some cells: there the cell is clipped exactly
  // (s range, then t range for each s) and integrated by nested adaptive
  // Gauss-Legendre rules, so that no sliver of it goes unseen. The last cell
  // gets what is left of n.
  std::vector<double> expected(const std::function<double(const vec3&)>& pdf, double n) const {
    std::vector<double> e(counts_.size(), 0.0);
    double sum = 0.0;
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x) {
        const double v = cellIntegral(pdf, double(x) / nx_, double(x + 1) / nx_, double(y) / ny_, double(y + 1) / ny_);
        e[size_t(y) * nx_ + x] = n * v;
        sum += n * v;
      }
    e.back() = std::max(0.0, n - sum);
    return e;
  }
  // ∫ pdf dω over the region the cells cover.
  double integral(const std::function<double(const vec3&)>& pdf) const { return 1.0 - expected(pdf, 1.0).back(); }

 private:
  // Adaptive 3-point Gauss-Legendre in 1D: halves an interval until its
  // estimate agrees with the sum over its halves to 1e-6 of the whole
  // integral (the float pdf is hardly more accurate than that).
  static double gauss1(const std::function<double(double)>& f, double a, double b) {
    constexpr double x = 0.3872983346207417;
    const double m = 0.5 * (a + b), h = 0.5 * (b - a);
    return h * (5.0 / 9.0 * f(m - h * x) + 8.0 / 9.0 * f(m) + 5.0 / 9.0 * f(m + h * x));
  }
  static double adaptive1(const std::function<double(double)>& f, double a, double b, double whole, double tol,
                          int depth) {
    const double m = 0.5 * (a + b), left = gauss1(f, a, m), right = gauss1(f, m, b);
    if (depth <= 0 || std::abs(left + right - whole) <= tol) return left + right;
    return adaptive1(f, a, m, left, tol, depth - 1) + adaptive1(f, m, b, right, tol, depth - 1);
  }
  static double integrate1(const std::function<double(double)>& f, double a, double b) {
    if (!(b > a)) return 0.0;
    const double whole = gauss1(f, a, b);
    return adaptive1(f, a, b, whole, 1e-6 * std::abs(whole) + 1e-300, 12);
  }

  double cellIntegral(const std::function<double(const vec3&)>& pdf, double s0, double s1, double t0, double t1) const {
    const auto f = [&](double s, double t) {
      const std::optional<glm::dvec3> w = m_.direction(s, t);
      return w ? pdf(vec3(*w)) * m_.jacobian(s, t) : 0.0;
    };
    if (m_.kind == ProbeMapping::LatLong)
      return integrate1([&](double s) { return integrate1([&](double t) { return f(s, t); }, t0, t1); }, s0, s1);
    // Angular: u = 2s - 1, v = 1 - 2t; keep u^2 + v^2 <= rhoMax^2.
    const double r2 = rhoMax_ * rhoMax_;
    const double v0 = 1.0 - 2.0 * t1, v1 = 1.0 - 2.0 * t0;
    const double vNear = std::clamp(0.0, v0, v1);
    if (vNear * vNear >= r2) return 0.0;
    const double uHalf = std::sqrt(r2 - vNear * vNear);
    const double sLo = std::max(s0, 0.5 * (1.0 - uHalf)), sHi = std::min(s1, 0.5 * (1.0 + uHalf));
    if (!(sHi > sLo)) return 0.0;
    // g(s) = ∫ over the clipped t range. It has kinks where the circle
    // crosses the cell's edges t0, t1, and a square-root end where the
    // circle is tangent to s = const (u = +-rhoMax): split at the kinks,
    // and substitute s = end +- w^2 at a square-root end.
    const auto g = [&](double s) {
      const double u = 2.0 * s - 1.0;
      if (u * u >= r2) return 0.0;
      const double vHalf = std::sqrt(r2 - u * u);
      const double tLo = std::max(t0, 0.5 * (1.0 - vHalf)), tHi = std::min(t1, 0.5 * (1.0 + vHalf));
      return integrate1([&](double t) { return f(s, t); }, tLo, tHi);
    };
    std::vector<double> cuts{sLo, sHi};
    for (double v : {v0, v1})
      if (v * v < r2)
        for (double sign : {-1.0, 1.0}) {
          const double c = 0.5 * (1.0 + sign * std::sqrt(r2 - v * v));
          if (c > sLo && c < sHi) cuts.push_back(c);
        }
    std::sort(cuts.begin(), cuts.end());
    const double tangentLo = 0.5 * (1.0 - rhoMax_), tangentHi = 0.5 * (1.0 + rhoMax_);
    double sum = 0.0;
    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
      const double a = cuts[k], b = cuts[k + 1];
      if (!(b > a)) continue;
      if (std::abs(a - tangentLo) < 1e-12) {
        sum += integrate1([&](double w) { return g(a + w * w) * 2.0 * w; }, 0.0, std::sqrt(b - a));
      } else if (std::abs(b - tangentHi) < 1e-12) {
        sum += integrate1([&](double w) { return g(b - w * w) * 2.0 * w; }, 0.0, std::sqrt(b - a));
      } else {
        sum += integrate1(g, a, b);
      }
    }
    return sum;
  }

  Mapping m_;
  int nx_, ny_;
  double rhoMax_;
  std::vector<double> counts_;
};

// About 800 cells for every probe.
ProbeCellHistogram histogramFor(const Probe& p, const Mapping& m) {
  const int subX = std::max(1, int(std::lround(std::sqrt(800.0 / (p.width * p.height)) * (p.width == 2 * p.height ? 1.41 : 1.0)))),
            subY = std::max(1, int(std::lround(800.0 / (double(p.width) * p.height * subX))));
  return ProbeCellHistogram(p, m, subX, subY);
}

class EnvironmentSampling : public ::testing::TestWithParam<Probe> {};

TEST_P(EnvironmentSampling, SamplesFollowPdfOverTheSphere) {
  const Probe& p = GetParam();
  const Environment env = makeEnvironment(p);
  ProbeCellHistogram h = histogramFor(p, mappingOf(p, env));
  stats::Rng rng(0xe0e0 + uint64_t(p.width) * 131 + uint64_t(p.height) * 17 + uint64_t(p.rotationDeg));
  for (int i = 0; i < kSamples; ++i) {
    const std::optional<EnvironmentSample> s = env.sample(rng.uniform2());
    if (s)
      h.add(s->direction);
    else
      h.addFailure();
  }
  const auto r =
      stats::chi2Test(h.observed(), h.expected([&](const vec3& w) { return double(env.pdf(w)); }, kSamples), kAlpha);
  EXPECT_TRUE(r.passed) << p.name << "\n" << r.report;
}

TEST_P(EnvironmentSampling, SampleCarriesEvalRadianceAndPdfOfItsDirection) {
  const Probe& p = GetParam();
  const Environment env = makeEnvironment(p);
  const Mapping m = mappingOf(p, env);
  stats::Rng rng(0xe1e1);
  int samples = 0;
  for (int i = 0; i < 100000; ++i) {
    const std::optional<EnvironmentSample> s = env.sample(rng.uniform2());
    if (!s) continue;
    ++samples;
    ASSERT_NEAR(glm::length(s->direction), 1.0f, 1e-5f);
    ASSERT_GT(s->pdf, 0.0f);
    ASSERT_FALSE(isBlack(s->radiance)) << "a black texel was sampled";
    // A direction within rounding of a texel edge may look up the neighbour.
    if (distanceToTexelEdge(p, m, s->direction) < 1e-4) continue;
    const glm::dvec2 st = m.image(glm::dvec3(s->direction));
    if (m.kind == ProbeMapping::Angular && m.rho(st.x, st.y) > 1.0 - kBackCapRadians / M_PI) continue;
    const Color e = env.eval(s->direction);
    ASSERT_EQ(s->radiance, e) << "direction (" << s->direction.x << ", " << s->direction.y << ", " << s->direction.z << ")";
    ASSERT_NEAR(s->pdf, env.pdf(s->direction), 1e-3f * s->pdf);
  }
  EXPECT_GT(samples, 50000);
}

TEST_P(EnvironmentSampling, PdfIntegratesToOneLessTheDiskCorners) {
  const Probe& p = GetParam();
  const Environment env = makeEnvironment(p);
  const ProbeCellHistogram h = histogramFor(p, mappingOf(p, env));
  const double integral = h.integral([&](const vec3& w) { return double(env.pdf(w)); });
  if (env.mapping() == ProbeMapping::LatLong) {
    EXPECT_NEAR(integral, 1.0, 1e-5);
  } else {
    // Inside the disk (less the back cap) at most everything, at least what
    // is left when the square's corners are lost.
    EXPECT_LE(integral, 1.0 + 1e-5);
    const double rho0 = 1.0 - kBackCapRadians / M_PI;
    EXPECT_GE(integral, M_PI / 4.0 * rho0 * rho0 - 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(Probes, EnvironmentSampling, ::testing::ValuesIn(kProbes),
                         [](const ::testing::TestParamInfo<Probe>& info) { return std::string(info.param.name); });

TEST(EnvironmentAngular, OneTexelMapLosesExactlyTheCornersOfTheSquare) {
  // One texel: the sample is uniform over the image square and the pdf is
  // 1 / J, so its integral over a disk of radius rho0 is that disk's area
  // pi rho0^2 / 4, and a fraction 1 - pi/4 of the samples fails.
  const Probe p{"Angular1x1", 1, 1, ProbeMapping::Angular, 0.0f, {}};
  const Environment env = makeEnvironment(p);
  const ProbeCellHistogram h(p, mappingOf(p, env), 28, 28);
  const double rho0 = 1.0 - kBackCapRadians / M_PI;
  EXPECT_NEAR(h.integral([&](const vec3& w) { return double(env.pdf(w)); }), M_PI / 4.0 * rho0 * rho0, 1e-5);
  stats::Rng rng(0xa1);
  const int n = 200000;
  int failures = 0;
  for (int i = 0; i < n; ++i) failures += env.sample(rng.uniform2()) ? 0 : 1;
  const double q = 1.0 - M_PI / 4.0;
  EXPECT_GE(stats::normalTwoSidedP((failures - n * q) / std::sqrt(n * q * (1.0 - q))), 0.01) << failures;
}

TEST(EnvironmentAngular, PdfIsAccurateNearTheBackDirection) {
  // Within ~3e-4 rad of straight back d.z rounds to 1: the radius must come
  // from atan2(|d.xy|, -d.z), not acos(-d.z), or the Jacobian collapses and
  // the pdf spikes (to 5e5 where the density is ~1e4 for a one-texel map).
  const Probe p{"Angular1x1", 1, 1, ProbeMapping::Angular, 0.0f, {}};
  const Environment env = makeEnvironment(p);
  for (double psi = 1e-5; psi < 0.1; psi *= 1.3)
    for (double phi : {0.0, 0.7, 2.0, 4.0}) {
      const vec3 d(float(std::sin(psi) * std::cos(phi)), float(std::sin(psi) * std::sin(phi)), float(std::cos(psi)));
      // The pdf of a one-texel map is 1 / J at rho = 1 - psi / pi.
      const double rho = 1.0 - psi / M_PI, exact = rho / (4.0 * M_PI * std::sin(M_PI * rho));
      // Rounding d to float moves psi by up to 2^-24 / psi relative.
      EXPECT_NEAR(env.pdf(d), exact, exact * (1e-3 + 0x1p-24 / (psi * psi))) << "psi " << psi;
      // All directions are inside the disk: none may come out black.
      EXPECT_FALSE(isBlack(env.eval(d))) << "psi " << psi;
    }
}

TEST(EnvironmentLatLong, ConstantMapSamplesWithPdfOneOverFourPi) {
  const float expected = 1.0f / (4.0f * kPi);
  const Color c(0.5f, 1.0f, 2.0f);
  const Environment constant = Environment::constant(c);
  FloatImage img;
  img.width = 4;
  img.height = 2;
  img.channels = 3;
  for (int i = 0; i < 8; ++i) img.pixels.insert(img.pixels.end(), {c.r, c.g, c.b});
  const Environment constant4x2(img, EnvironmentOptions{}, "constant 4x2");
  stats::Rng rng(0xc0);
  for (const Environment* env : {&constant, &constant4x2}) {
    EXPECT_EQ(env->mapping(), ProbeMapping::LatLong);
    for (int i = 0; i < 10000; ++i) {
      const std::optional<EnvironmentSample> s = env->sample(rng.uniform2());
      ASSERT_TRUE(s.has_value());
      ASSERT_NEAR(s->pdf, expected, 1e-5f * expected);
      ASSERT_EQ(s->radiance, c);
      const vec3 w = rng.direction();
      ASSERT_NEAR(env->pdf(w), expected, 1e-5f * expected);
      ASSERT_EQ(env->eval(w), c);
    }
  }
}

TEST(EnvironmentLatLong, PdfIsExactlyProportionalToLuminance) {
  // P(texel) ~ luminance x solid angle, and the pdf is P / solid angle, so
  // luminance(L(w)) / pdf(w) is the integrated luminance everywhere it is lit.
  for (const Probe& p : kProbes) {
    const Environment env = makeEnvironment(p);
    if (env.mapping() != ProbeMapping::LatLong) continue;
    stats::Rng rng(0x1a);
    for (int i = 0; i < 20000; ++i) {
      const vec3 w = rng.direction();
      if (distanceToTexelEdge(p, mappingOf(p, env), w) < 1e-4) continue;
      const float lum = luminance(env.eval(w));
      if (lum <= 0.0f) {
        ASSERT_EQ(env.pdf(w), 0.0f) << p.name;
        continue;
      }
      ASSERT_NEAR(lum / env.pdf(w), env.integratedLuminance(), 1e-4f * env.integratedLuminance()) << p.name;
    }
  }
}

TEST(EnvironmentLatLong, IntegratedLuminanceIsTheSumOverTexelsOfLuminanceTimesSolidAngle) {
  for (const Probe& p : kProbes) {
    const Environment env = makeEnvironment(p);
    if (env.mapping() != ProbeMapping::LatLong) continue;
    const FloatImage img = makeImage(p);
    double expected = 0.0;
    for (int y = 0; y < p.height; ++y) {
      const double omega = 2.0 * M_PI / p.width * (std::cos(M_PI * y / p.height) - std::cos(M_PI * (y + 1) / p.height));
      for (int x = 0; x < p.width; ++x)
        expected += omega * luminance(Color(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2)));
    }
    EXPECT_NEAR(env.integratedLuminance(), expected, 1e-5 * expected) << p.name;
  }
}

// Texels near float's largest value are finite, so the reader accepts them,
// but every light sample of such a probe would overflow (radiance / pdf is of
// the order of the luminance integral, here 4 pi x 3.4e38): refused with a
// clear error. A bright probe well inside the range still builds, its light
// selection too.
TEST(EnvironmentLatLong, AProbeTooBrightForSinglePrecisionIsRefused) {
  auto constantImage = [](float v) {
    FloatImage img;
    img.width = 4;
    img.height = 2;
    img.channels = 3;
    for (int i = 0; i < 8; ++i) img.pixels.insert(img.pixels.end(), {v, v, v});
    return img;
  };
  try {
    const Environment env(constantImage(3.4e38f), EnvironmentOptions{}, "huge 4x2");
    ADD_FAILURE() << "a probe integrating to 4e39 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("huge 4x2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("too bright"), std::string::npos) << e.what();
  }
  EnvironmentOptions brighter;
  brighter.intensity = 1e30f;
  EXPECT_THROW(Environment(constantImage(1e9f), brighter, "scaled"), InputError);

  const Environment env(constantImage(1e30f), EnvironmentOptions{}, "bright 4x2");
  EXPECT_NEAR(env.integratedLuminance(), 4.0 * M_PI * 1e30, 1e-5 * 4.0 * M_PI * 1e30);
  SceneBuilder b;
  b.addQuad(vec3(-1, 0, -1), vec3(2, 0, 0), vec3(0, 0, 2), b.addMaterial(Material{}));
  b.setEnvironment(env);
  std::unique_ptr<Scene> scene;
  ASSERT_NO_THROW(scene = b.build());
  EXPECT_FLOAT_EQ(scene->lights().selectionProbabilityOfEnvironment(), 1.0f);
}

// Angles are taken modulo 360 before they are turned into radians: 2e38
// degrees (finite, so accepted) times pi used to overflow, and every lookup
// was NaN. Whole turns change no bit.
TEST(EnvironmentRotation, AnglesAreReducedModulo360) {
  for (const Probe& p : kProbes) {
    for (const float degrees : {397.0f, -683.0f, 2e38f, -3.4e38f}) {
      Probe huge = p, reduced = p;
      huge.rotationDeg = degrees;
      reduced.rotationDeg = float(std::fmod(double(degrees), 360.0));
      const Environment a = makeEnvironment(huge), b = makeEnvironment(reduced);
      stats::Rng rng(0x21);
      for (int i = 0; i < 2000; ++i) {
        const vec3 w = rng.direction();
        const Color c = a.eval(w);
        ASSERT_TRUE(isFinite(c)) << p.name << " at " << degrees << " degrees";
        ASSERT_EQ(c, b.eval(w)) << p.name << " at " << degrees << " degrees";
        ASSERT_EQ(a.pdf(w), b.pdf(w)) << p.name;
      }
    }
  }
}

TEST(EnvironmentRotation, TurnsTheProbeAboutPlusYByTheRightHandRule) {
  for (const Probe& p : kProbes) {
    Probe unrotated = p;
    unrotated.rotationDeg = 0.0f;
    Probe rotated = p;
    rotated.rotationDeg = 37.0f;
    const Environment a = makeEnvironment(unrotated), b = makeEnvironment(rotated);
    stats::Rng rng(0x20);
    for (int i = 0; i < 5000; ++i) {
      const vec3 d = rng.direction();
      if (distanceToTexelEdge(unrotated, Mapping{a.mapping(), 0.0}, d) < 1e-4) continue;
      const vec3 w = probeToWorld(d, 37.0f);
      ASSERT_EQ(b.eval(w), a.eval(d)) << p.name;
      ASSERT_NEAR(b.pdf(w), a.pdf(d), 1e-3f * a.pdf(d) + 1e-12f) << p.name;
    }
  }
  // The probe's forward (-Z), rotated by +90 degrees about +Y, looks along -X.
  EXPECT_NEAR(glm::length(probeToWorld(vec3(0, 0, -1), 90.0f) - vec3(-1, 0, 0)), 0.0f, 1e-6f);
}

TEST(EnvironmentMapping, ForwardIsMinusZAndUpIsPlusY) {
  // latlong: the centre column looks along -Z, row 0 is straight up.
  Probe ll{"ll", 8, 4, std::nullopt, 0.0f, {}};
  FloatImage img = makeImage(ll);
  std::fill(img.pixels.begin(), img.pixels.end(), 0.0f);
  auto set = [&](FloatImage& im, int x, int y, float v) {
    for (int k = 0; k < 3; ++k) im.pixels[(size_t(y) * im.width + x) * 3 + size_t(k)] = v;
  };
  set(img, 4, 1, 5.0f);  // just right of the centre column, above the horizon
  set(img, 0, 0, 7.0f);  // top row
  const Environment latlong(img, EnvironmentOptions{}, "ll");
  EXPECT_FLOAT_EQ(latlong.eval(glm::normalize(vec3(0.1f, 0.3f, -1.0f))).r, 5.0f);
  EXPECT_FLOAT_EQ(latlong.eval(glm::normalize(vec3(-0.1f, 1.0f, 0.3f))).r, 7.0f);
  // angular: the image centre looks along -Z.
  FloatImage a;
  a.width = a.height = 3;
  a.channels = 3;
  a.pixels.assign(27, 0.0f);
  set(a, 1, 1, 3.0f);
  const Environment angular(a, EnvironmentOptions{}, "angular");
  EXPECT_EQ(angular.mapping(), ProbeMapping::Angular);
  EXPECT_FLOAT_EQ(angular.eval(vec3(0, 0, -1)).r, 3.0f);
  EXPECT_FLOAT_EQ(angular.eval(vec3(0, 0, 1)).r, 0.0f);
}

TEST(EnvironmentValidation, RejectsNonFiniteOrNegativeTexels) {
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity(), -1.0f, -1e-20f};
  for (float v : bad)
    for (int channel = 0; channel < 3; ++channel) {
      FloatImage img = makeImage(kProbes[1]);
      img.pixels[(size_t(1) * img.width + 2) * 3 + size_t(channel)] = v;
      try {
        Environment env(img, EnvironmentOptions{}, "bad.hdr");
        ADD_FAILURE() << "texel value " << v << " in channel " << channel << " was accepted";
      } catch (const InputError& e) {
        EXPECT_EQ(e.source(), "bad.hdr");
        EXPECT_NE(std::string(e.what()).find("bad.hdr"), std::string::npos);
      }
    }
  // Zero (also -0) is a valid black texel.
  FloatImage img = makeImage(kProbes[1]);
  img.pixels[0] = -0.0f;
  EXPECT_NO_THROW(Environment(img, EnvironmentOptions{}, "zero.hdr"));
}

TEST(EnvironmentValidation, RejectsAspectRatiosThatDoNotFitTheMapping) {
  Probe p{"p", 3, 2, std::nullopt, 0.0f, {}};
  EXPECT_THROW(makeEnvironment(p), InputError);  // neither 2:1 nor 1:1
  p = {"p", 3, 3, ProbeMapping::LatLong, 0.0f, {}};
  EXPECT_THROW(makeEnvironment(p), InputError);
  p = {"p", 4, 2, ProbeMapping::Angular, 0.0f, {}};
  EXPECT_THROW(makeEnvironment(p), InputError);
}

TEST(EnvironmentSamplingEdgeCases, AllBlackMapHasNoSamplesAndZeroPdf) {
  FloatImage img;
  img.width = 4;
  img.height = 2;
  img.channels = 3;
  img.pixels.assign(24, 0.0f);
  const Environment env(img, EnvironmentOptions{}, "black");
  EXPECT_EQ(env.integratedLuminance(), 0.0f);
  EXPECT_FALSE(env.sample(vec2(0.3f, 0.6f)).has_value());
  EXPECT_EQ(env.pdf(vec3(0, 1, 0)), 0.0f);
}

// What a probe costs to keep: 12 bytes a texel of RGB, a float of cdf a
// texel and the rest of the sampling table (distribution.h): at most 20
// bytes a texel, for both mappings.
TEST(EnvironmentMemory, HoldsAtMostTwentyBytesATexel) {
  for (const Probe& p : {Probe{"LatLong1024x512", 1024, 512, std::nullopt, 0.0f, {{300, 100}}, 1e6f},
                         Probe{"Angular512x512", 512, 512, std::nullopt, 0.0f, {{200, 300}}, 1e6f}}) {
    const Environment env = makeEnvironment(p);
    const double texels = double(p.width) * p.height;
    EXPECT_LE(double(env.memoryBytes()), 20.0 * texels) << p.name << ": " << env.memoryBytes() / texels << " bytes a texel";
    EXPECT_GE(double(env.memoryBytes()), 16.0 * texels) << p.name << ": the count misses an array";
  }
}

// The environment keeps RGB: a grey image is read as grey, and an alpha
// channel is dropped.
TEST(EnvironmentTexels, OneAndFourChannelImagesAreReadAsRgb) {
  FloatImage grey, rgba;
  grey.width = rgba.width = 4;
  grey.height = rgba.height = 2;
  grey.channels = 1;
  rgba.channels = 4;
  for (int i = 0; i < 8; ++i) {
    grey.pixels.push_back(float(i + 1));
    rgba.pixels.insert(rgba.pixels.end(), {float(i + 1), 0.5f, 0.25f, 0.0f});
  }
  const Environment g(grey, EnvironmentOptions{}, "grey"), c(rgba, EnvironmentOptions{}, "rgba");
  // Texel (1, 0) (the second of row 0) lies around phi = -pi/2 + pi/4, near the top.
  const vec3 d = glm::normalize(vec3(-0.3f, 1.0f, -0.3f));
  EXPECT_EQ(g.eval(d), Color(2.0f));
  EXPECT_EQ(c.eval(d), Color(2.0f, 0.5f, 0.25f));
  // The alpha of 0 must not have made the probe black.
  EXPECT_GT(c.integratedLuminance(), 0.0f);
}

}  // namespace
}  // namespace tessera
