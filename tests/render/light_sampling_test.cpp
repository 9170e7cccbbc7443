// Light selection and area-light sampling (seed DIGEST items 2, 5, 6): from a
// shading point x, LightSet::sample picks a light with probability
// proportional to its power and a point on it (uniform by area, or uniform
// in the solid angle it subtends at x: each emitter test runs with both),
// and reports the pdf in solid angle (selection included) that
// LightSet::pdfTriangle gives for the same point. Chi-square tests with 1e6
// samples each.
#include "render/lights.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "render/scene.h"
#include "render/scene_builder.h"
#include "render/spherical_triangle.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSamples = 1000000;
// Chi-square runs in this file: facing quad, tilted triangle, two lights,
// two-sided light from behind, sphere histogram of the facing quad; each by
// area and by solid angle.
constexpr int kChi2Runs = 10;
const double kAlpha = stats::sidakAlpha(0.01, kChi2Runs);
constexpr float kInf = std::numeric_limits<float>::infinity();

// A planar emitter: corner + a U + b V, (a, b) in [0,1]^2 for a quad, a + b <= 1 for a triangle.
struct Patch {
  vec3 corner, u, v;
  bool triangle;
  Color emission;
  bool doubleSided = false;
};

Material emitter(Color e, bool doubleSided) {
  Material m;
  m.kdFactor = Color(0.0f);
  m.emission = e;
  m.doubleSided = doubleSided;
  return m;
}

std::unique_ptr<Scene> buildScene(const std::vector<Patch>& patches, const std::vector<PunctualLight>& punctual = {}) {
  SceneBuilder b;
  for (const Patch& p : patches) {
    const uint32_t m = b.addMaterial(emitter(p.emission, p.doubleSided));
    if (p.triangle)
      b.addMesh({p.corner, p.corner + p.u, p.corner + p.v}, {}, {}, {0, 1, 2}, m);
    else
      b.addQuad(p.corner, p.u, p.v, m);
  }
  for (const PunctualLight& l : punctual) b.addPunctualLight(l);
  return b.build();
}

// The pdf (solid angle at x, selection included) of direction w as the light
// set reports it: the emitter the ray x + t w meets first, pdfTriangle there.
double lightPdf(const Scene& scene, const vec3& x, const vec3& w, TriangleSampling mode) {
  RayCounters c;
  SurfacePoint hit;
  if (!scene.intersect(x, w, kInf, hit, c)) return 0.0;
  return scene.lights().pdfTriangle(scene, hit.triangle, x, hit.p, hit.ng, mode);
}

// A histogram over the sphere whose cells are the cones from x through an
// N x N grid on each patch (the preimages of the grid under central
// projection), plus one cell for every other direction and for failed
// samples. Cell edges follow the emitters' outlines, so the expected counts
// ∫ pdf dω = ∫∫ pdf(w(a, b)) |U x V| |cos_y| / d^2 da db are integrals of a
// smooth function over whole cells (half cells on a triangle's hypotenuse).
class PatchHistogram {
 public:
  PatchHistogram(std::vector<Patch> patches, const vec3& x, int n)
      : patches_(std::move(patches)), x_(x), n_(n), counts_(patches_.size() * size_t(n) * n + 1, 0.0) {}

  void add(const vec3& w) {
    // The nearest patch the ray from x along w crosses (own ray-plane test).
    double best = INFINITY;
    int cell = -1;
    for (size_t k = 0; k < patches_.size(); ++k) {
      const Patch& p = patches_[k];
      const glm::dvec3 U(p.u), V(p.v), N = glm::cross(U, V), d(w), o = glm::dvec3(x_) - glm::dvec3(p.corner);
      const double denom = glm::dot(N, d);
      if (denom == 0.0) continue;
      const double t = -glm::dot(N, o) / denom;
      if (!(t > 0.0) || t >= best) continue;
      const glm::dvec3 q = o + t * d;
      // Solve q = a U + b V.
      const double uu = glm::dot(U, U), uv = glm::dot(U, V), vv = glm::dot(V, V), qu = glm::dot(q, U), qv = glm::dot(q, V);
      const double det = uu * vv - uv * uv, a = (qu * vv - qv * uv) / det, b = (qv * uu - qu * uv) / det;
      if (a < 0.0 || b < 0.0 || a > 1.0 || b > 1.0 || (p.triangle && a + b > 1.0)) continue;
      best = t;
      const int i = std::min(n_ - 1, int(a * n_)), j = std::min(n_ - 1, int(b * n_));
      cell = int(k) * n_ * n_ + i * n_ + j;
    }
    if (cell < 0)
      counts_.back() += 1.0;
    else
      counts_[size_t(cell)] += 1.0;
  }
  void addFailure() { counts_.back() += 1.0; }
  const std::vector<double>& observed() const { return counts_; }

  std::vector<double> expected(const std::function<double(const vec3&)>& pdf, double n) const {
    std::vector<double> e(counts_.size(), 0.0);
    double sum = 0.0;
    for (size_t k = 0; k < patches_.size(); ++k) {
      const Patch& p = patches_[k];
      const glm::dvec3 U(p.u), V(p.v), C(p.corner), X(x_);
      const glm::dvec3 N = glm::cross(U, V);
      const double area = glm::length(N);
      // pdf times dω / (da db).
      const auto f = [&](double a, double b) {
        const glm::dvec3 y = C + a * U + b * V, d = y - X;
        const double dist2 = glm::dot(d, d), dist = std::sqrt(dist2);
        const double jac = area * std::abs(glm::dot(N / area, d / dist)) / dist2;
        return pdf(vec3(d / dist)) * jac;
      };
      const double h = 1.0 / n_;
      for (int i = 0; i < n_; ++i)
        for (int j = 0; j < n_; ++j) {
          double v = 0.0;
          if (!p.triangle || i + j < n_ - 1) {
            v = stats::integrateRectangle(f, i * h, (i + 1) * h, j * h, (j + 1) * h, 1e-9, 50);
          } else if (i + j == n_ - 1) {
            // The half cell below the hypotenuse, (p, q) in [0,1]^2 ->
            // (a0 + h p (1 - q), b0 + h p q), Jacobian h^2 p.
            v = stats::integrateRectangle(
                [&](double s, double t) { return f(i * h + h * s * (1.0 - t), j * h + h * s * t) * h * h * s; }, 0.0,
                1.0, 0.0, 1.0, 1e-9, 50);
          }
          e[k * size_t(n_) * n_ + size_t(i) * n_ + j] = n * v;
          sum += n * v;
        }
    }
    e.back() = std::max(0.0, n - sum);
    return e;
  }

 private:
  std::vector<Patch> patches_;
  vec3 x_;
  int n_;
  std::vector<double> counts_;
};

// Draws n light samples from x into the histogram; checks each sample's
// fields against the scene on the way.
// onePair: the light and its point from one pair, as the integrator draws them.
void drawSamples(const Scene& scene, const vec3& x, PatchHistogram& h, uint64_t seed, TriangleSampling mode,
                 bool onePair = false) {
  stats::Rng rng(seed);
  for (int i = 0; i < kSamples; ++i) {
    const float uSelect = rng.uniform();
    const std::optional<LightSample> s = onePair ? scene.lights().sample(scene, x, rng.uniform2(), mode)
                                                 : scene.lights().sample(scene, x, uSelect, rng.uniform2(), mode);
    if (!s) {
      h.addFailure();
      continue;
    }
    ASSERT_FALSE(s->isDelta);
    ASSERT_NEAR(glm::length(s->wi), 1.0f, 1e-5f);
    ASSERT_NEAR(s->distance, glm::length(s->point - x), 1e-4f * s->distance);
    ASSERT_LT(glm::length(s->wi - glm::normalize(s->point - x)), 1e-5f);
    h.add(s->wi);
  }
}

class TriangleLightSampling : public ::testing::TestWithParam<TriangleSampling> {};

TEST_P(TriangleLightSampling, FacingQuadSamplesFollowPdfTriangleInSolidAngle) {
  const Patch quad{vec3(-0.5f, 1.5f, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(2.0f, 3.0f, 1.0f)};
  // cross(U, V) = -Y: the quad shines down onto x.
  const auto scene = buildScene({quad});
  const vec3 x(0.3f, 0.0f, -0.2f);
  PatchHistogram h({quad}, x, 20);
  drawSamples(*scene, x, h, 0x11, GetParam());
  const auto r = stats::chi2Test(h.observed(), h.expected([&](const vec3& w) { return lightPdf(*scene, x, w, GetParam()); }, kSamples),
                                 kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST_P(TriangleLightSampling, CloseTiltedTriangleSamplesFollowPdfTriangleInSolidAngle) {
  // Seen at a grazing angle and from close by: |x - y|^2 / cos_y varies by
  // two orders of magnitude over the triangle.
  const Patch tri{vec3(0.2f, 0.05f, -1.0f), vec3(1.5f, 0.1f, 0.0f), vec3(0.0f, 1.2f, 0.3f), true, Color(1.0f, 0.5f, 4.0f)};
  const auto scene = buildScene({tri});
  const vec3 x(0.0f, 0.0f, 0.0f);
  ASSERT_GT(glm::dot(glm::cross(tri.u, tri.v), x - tri.corner), 0.0f) << "x must be on the emitting side";
  PatchHistogram h({tri}, x, 24);
  drawSamples(*scene, x, h, 0x12, GetParam());
  const auto r = stats::chi2Test(h.observed(), h.expected([&](const vec3& w) { return lightPdf(*scene, x, w, GetParam()); }, kSamples),
                                 kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

// Two lights: a small bright quad and a large dim tilted one.
const Patch kSmallBright{vec3(-1.0f, 2.0f, -0.2f), vec3(0.4f, 0, 0), vec3(0, 0, 0.4f), false, Color(20.0f, 15.0f, 10.0f)};
const Patch kLargeDim{vec3(0.8f, 0.5f, -1.0f), vec3(0.0f, 0.0f, 2.0f), vec3(-0.3f, 0.8f, 0.0f), false, Color(0.5f, 1.0f, 2.0f)};

bool faces(const Patch& p, const vec3& x) { return glm::dot(glm::cross(p.u, p.v), x - p.corner) > 0.0f; }

TEST_P(TriangleLightSampling, TwoLightsSamplesFollowPdfTriangleInSolidAngle) {
  const auto scene = buildScene({kSmallBright, kLargeDim});
  const vec3 x(0.0f, 0.0f, 0.0f);
  ASSERT_TRUE(faces(kSmallBright, x) && faces(kLargeDim, x));
  PatchHistogram h({kSmallBright, kLargeDim}, x, 16);
  drawSamples(*scene, x, h, 0x13, GetParam());
  const auto r = stats::chi2Test(h.observed(), h.expected([&](const vec3& w) { return lightPdf(*scene, x, w, GetParam()); }, kSamples),
                                 kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

// The same with the light chosen by u.x and u.x rescaled as the point's first
// coordinate: still the density pdfTriangle reports.
TEST_P(TriangleLightSampling, TwoLightsFromOnePairFollowPdfTriangleInSolidAngle) {
  const auto scene = buildScene({kSmallBright, kLargeDim});
  const vec3 x(0.0f, 0.0f, 0.0f);
  PatchHistogram h({kSmallBright, kLargeDim}, x, 16);
  drawSamples(*scene, x, h, 0x14, GetParam(), true);
  const auto r = stats::chi2Test(h.observed(), h.expected([&](const vec3& w) { return lightPdf(*scene, x, w, GetParam()); }, kSamples),
                                 kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

// Auto takes both ways in one scene: solid angle for the large light near x,
// area for the small one far away (so the chi-square tests above see a mix).
TEST(TriangleLightSamplingAuto, NearLightsBySolidAngleFarOnesByArea) {
  const auto scene = buildScene({kSmallBright, kLargeDim});
  const LightSet& lights = scene->lights();
  const vec3 x(0.0f, 0.0f, 0.0f);
  // Entries follow the triangles: 0, 1 the small quad, 2, 3 the large one.
  EXPECT_FALSE(lights.prefersSolidAngle(0, x, TriangleSampling::Auto));
  EXPECT_TRUE(lights.prefersSolidAngle(2, x, TriangleSampling::Auto));
  EXPECT_TRUE(lights.prefersSolidAngle(0, x, TriangleSampling::SolidAngle));
  EXPECT_FALSE(lights.prefersSolidAngle(2, x, TriangleSampling::Area));
  // From far away, nothing is near.
  EXPECT_FALSE(lights.prefersSolidAngle(2, vec3(0.0f, 0.0f, 40.0f), TriangleSampling::Auto));
}

TEST(LightSelection, ProbabilityIsProportionalToPiTimesAreaTimesLuminance) {
  const auto scene = buildScene({kSmallBright, kLargeDim});
  // Each quad is two triangles of half its area; power = pi A lum(Le).
  const double p0 = M_PI * 0.5 * glm::length(glm::cross(kSmallBright.u, kSmallBright.v)) * luminance(kSmallBright.emission);
  const double p1 = M_PI * 0.5 * glm::length(glm::cross(kLargeDim.u, kLargeDim.v)) * luminance(kLargeDim.emission);
  const double total = 2.0 * (p0 + p1);
  ASSERT_EQ(scene->triangles.size(), 4u);
  for (uint32_t t = 0; t < 4; ++t)
    EXPECT_NEAR(scene->lights().selectionProbabilityOfTriangle(t), (t < 2 ? p0 : p1) / total, 1e-6) << "triangle " << t;
  EXPECT_EQ(scene->lights().selectionProbabilityOfEnvironment(), 0.0f);
  // The sampled frequencies: binomial z-test on the share of the small light.
  stats::Rng rng(0x5e1);
  const vec3 x(0.0f);
  const int n = 200000;
  int small = 0;
  for (int i = 0; i < n; ++i) {
    const float uSelect = rng.uniform();
    const auto s = scene->lights().sample(*scene, x, uSelect, rng.uniform2(), TriangleSampling::Area);
    ASSERT_TRUE(s.has_value());
    if (s->point.y > 1.9f) ++small;
  }
  const double q = 2.0 * p0 / total;
  EXPECT_GE(stats::normalTwoSidedP((small - n * q) / std::sqrt(n * q * (1 - q))), 0.01) << small << " of " << n;
}

TEST(LightSelection, TwoSidedEmitterHasTwiceThePower) {
  Patch a = kSmallBright, b = kSmallBright;
  b.corner += vec3(3.0f, 0.0f, 0.0f);
  b.doubleSided = true;
  const auto scene = buildScene({a, b});
  EXPECT_NEAR(scene->lights().selectionProbabilityOfTriangle(0), 1.0 / 6.0, 1e-6);
  EXPECT_NEAR(scene->lights().selectionProbabilityOfTriangle(2), 2.0 / 6.0, 1e-6);
}

TEST_P(TriangleLightSampling, SamplePdfIsPdfTriangleAtTheSampledPoint) {
  const auto scene = buildScene({kSmallBright, kLargeDim});
  stats::Rng rng(0x5e2);
  // One shading point, then random ones around and between the lights: up
  // close, far off, nearly in their planes, behind them (no sample there).
  int checked = 0;
  for (int i = 0; i < 40000; ++i) {
    const vec3 x = i < 20000 ? vec3(0.1f, -0.2f, 0.05f)
                             : vec3(-2.0f + 4.0f * rng.uniform(), -1.0f + 4.0f * rng.uniform(), -2.0f + 4.0f * rng.uniform());
    const float uSelect = rng.uniform();
    const auto s = scene->lights().sample(*scene, x, uSelect, rng.uniform2(), GetParam());
    if (i < 20000) {
      ASSERT_TRUE(s.has_value());
    }
    if (!s) continue;
    ASSERT_TRUE(std::isfinite(s->pdf) && s->pdf > 0.0f);
    RayCounters c;
    SurfacePoint hit;
    ASSERT_TRUE(scene->intersect(x, s->wi, kInf, hit, c));
    if (glm::length(hit.p - s->point) > 1e-4f) {
      ASSERT_GE(i, 20000);  // from a random point, the other light may stand in front
      continue;
    }
    // Area sampling's cos_y is rounded once through the unit direction, once
    // through the distance: at grazing angles (random points) they differ in
    // the last bits, amplified by 1 / cos_y. The solid angle is one function
    // of (x, triangle) in both: the same bits.
    const float pdf = scene->lights().pdfTriangle(*scene, hit.triangle, x, s->point, s->normal, GetParam());
    const Triangle& t = scene->triangles[hit.triangle];
    const SphericalTriangle seen =
        sphericalTriangle(x, scene->positions[t.v[0]], scene->positions[t.v[1]], scene->positions[t.v[2]]);
    if (GetParam() == TriangleSampling::SolidAngle && LightSet::samplesBySolidAngle(seen)) {
      ASSERT_EQ(s->pdf, pdf);
      ASSERT_EQ(pdf, scene->lights().selectionProbabilityOfTriangle(hit.triangle) * float(1.0 / seen.solidAngle));
    } else {
      ASSERT_NEAR(s->pdf, pdf, (i < 20000 ? 1e-5f : 1e-3f) * s->pdf);
    }
    ASSERT_NEAR(s->pdf, scene->lights().pdfTriangle(*scene, hit.triangle, x, hit.p, hit.ng, GetParam()),
                1e-3f * s->pdf);
    ASSERT_EQ(s->Li, scene->materials[scene->triangles[hit.triangle].material].emission);
    ASSERT_LT(glm::length(s->normal - hit.ng), 1e-5f);
    ++checked;
  }
  EXPECT_GT(checked, 30000);
}

TEST_P(TriangleLightSampling, OneSidedEmitterGivesNoSampleFromBehind) {
  const Patch quad{vec3(-0.5f, 1.5f, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(2.0f)};
  const auto scene = buildScene({quad});
  const vec3 behind(0.1f, 3.0f, 0.2f);
  stats::Rng rng(0x5e3);
  for (int i = 0; i < 10000; ++i) {
    const float uSelect = rng.uniform();
    EXPECT_FALSE(scene->lights().sample(*scene, behind, uSelect, rng.uniform2(), GetParam()).has_value());
  }
  // From the front every sample exists.
  const vec3 front(0.1f, 0.0f, 0.2f);
  for (int i = 0; i < 1000; ++i) {
    const float uSelect = rng.uniform();
    EXPECT_TRUE(scene->lights().sample(*scene, front, uSelect, rng.uniform2(), GetParam()).has_value());
  }
}

TEST_P(TriangleLightSampling, TwoSidedEmitterSeenFromBehindSamplesFollowPdfTriangle) {
  Patch quad{vec3(-0.5f, 1.5f, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(2.0f, 1.0f, 0.5f)};
  quad.doubleSided = true;
  const auto scene = buildScene({quad});
  const vec3 behind(0.2f, 2.5f, 0.3f);
  PatchHistogram h({quad}, behind, 20);
  drawSamples(*scene, behind, h, 0x14, GetParam());
  const auto r = stats::chi2Test(h.observed(),
                                 h.expected([&](const vec3& w) { return lightPdf(*scene, behind, w, GetParam()); }, kSamples), kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST_P(TriangleLightSampling, FacingQuadSamplesFollowPdfTriangleOnASphereHistogram) {
  // The same as the first test on a histogram that knows nothing of the
  // emitter's shape: cones about the direction to its centre, expected
  // counts by adaptive quadrature of pdfTriangle (through Embree) across
  // the silhouette.
  const Patch quad{vec3(-0.5f, 1.5f, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(2.0f, 3.0f, 1.0f)};
  const auto scene = buildScene({quad});
  const vec3 x(0.3f, 0.0f, -0.2f);
  const vec3 axis = glm::normalize(quad.corner + 0.5f * (quad.u + quad.v) - x);
  // Widest angle to a corner, 5% margin; 12 rings of equal solid angle inside it.
  double cosMin = 1.0;
  for (const vec3& c : {quad.corner, quad.corner + quad.u, quad.corner + quad.v, quad.corner + quad.u + quad.v})
    cosMin = std::min(cosMin, double(glm::dot(axis, glm::normalize(c - x))));
  const double cone = 1.05 * (1.0 - cosMin);
  std::vector<double> edges{-1.0};
  for (int k = 0; k <= 12; ++k) edges.push_back(1.0 - cone * (1.0 - k / 12.0));
  stats::SphereHistogram h(edges, 24, axis);
  stats::Rng rng(0x15);
  for (int i = 0; i < kSamples; ++i) {
    const float uSelect = rng.uniform();
    const auto s = scene->lights().sample(*scene, x, uSelect, rng.uniform2(), GetParam());
    if (s)
      h.add(s->wi);
    else
      h.addFailure();
  }
  std::vector<double> observed = h.observed(),
                      expected = h.expectedAdaptive([&](const vec3& w) { return lightPdf(*scene, x, w, GetParam()); }, kSamples, 0.1, 150);
  stats::appendFailureCell(observed, expected, h.failures(), kSamples, 0.0);
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(PointLight, IsADeltaLightWhosePdfIsItsSelectionProbability) {
  const Patch quad{vec3(-0.5f, 1.5f, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(2.0f, 3.0f, 1.0f)};
  PunctualLight point;
  point.type = PunctualType::Point;
  point.position = vec3(1.0f, 2.0f, 0.5f);
  point.intensity = Color(4.0f, 2.0f, 1.0f);
  const auto scene = buildScene({quad}, {point});
  // Power: 4 pi lum(I) for the point light, pi A lum(Le) for the quad.
  const double pPoint = 4.0 * M_PI * luminance(point.intensity), pQuad = M_PI * 1.0 * luminance(quad.emission);
  const float expectedSelection = float(pPoint / (pPoint + pQuad));
  EXPECT_NEAR(scene->lights().selectionProbabilityOfPunctual(0), expectedSelection, 1e-6f);
  const vec3 x(0.3f, 0.0f, -0.2f);
  stats::Rng rng(0x9e1);
  const int n = 100000;
  int delta = 0;
  for (int i = 0; i < n; ++i) {
    const float uSelect = rng.uniform();
    const auto s = scene->lights().sample(*scene, x, uSelect, rng.uniform2(), TriangleSampling::Area);
    ASSERT_TRUE(s.has_value());
    if (!s->isDelta) continue;
    ++delta;
    const vec3 d = point.position - x;
    ASSERT_FLOAT_EQ(s->pdf, scene->lights().selectionProbabilityOfPunctual(0));
    ASSERT_NEAR(s->distance, glm::length(d), 1e-5f);
    ASSERT_LT(glm::length(s->wi - glm::normalize(d)), 1e-6f);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(s->Li[k], point.intensity[k] / glm::dot(d, d), 1e-6f);
    ASSERT_EQ(s->point, point.position);
  }
  const double q = expectedSelection;
  EXPECT_GE(stats::normalTwoSidedP((delta - n * q) / std::sqrt(n * q * (1 - q))), 0.01) << delta << " of " << n;
}

// A light of absurd but finite intensity, and a directional light over a
// scene so wide that pi r^2 overflows a float: their powers must stay finite
// (the selection distribution refuses an infinite weight), and their share of
// selection must be what the powers say.
TEST(LightSelection, PowersThatOverflowAFloatStayFinite) {
  const Patch quad{vec3(-0.5f, 1.5f, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(1.0f)};
  PunctualLight bright;
  bright.type = PunctualType::Point;
  bright.position = vec3(0.0f, 3.0f, 0.0f);
  bright.intensity = Color(1e38f);
  std::unique_ptr<Scene> scene;
  ASSERT_NO_THROW(scene = buildScene({quad}, {bright}));
  // 4 pi 1e38 against pi: the quad's share is about 2.5e-39, below float's
  // normal range; the point light's is 1 to float precision.
  EXPECT_FLOAT_EQ(scene->lights().selectionProbabilityOfPunctual(0), 1.0f);

  PunctualLight sun;
  sun.type = PunctualType::Directional;
  sun.direction = vec3(0, -1, 0);
  // A far-away quad makes the scene's radius about 8.7e14, so pi r^2 is
  // 2.4e30, and times this irradiance 2.4e40: past float's 3.4e38.
  sun.intensity = Color(1e10f);
  const Patch far{vec3(1e15f, 1e15f, 1e15f), vec3(1, 0, 0), vec3(0, 0, 1), false, Color(1.0f)};
  ASSERT_NO_THROW(scene = buildScene({quad, far}, {sun}));
  const float pSun = scene->lights().selectionProbabilityOfPunctual(0);
  EXPECT_TRUE(std::isfinite(pSun));
  EXPECT_FLOAT_EQ(pSun, 1.0f);
}

INSTANTIATE_TEST_SUITE_P(Modes, TriangleLightSampling,
                         ::testing::Values(TriangleSampling::Area, TriangleSampling::SolidAngle, TriangleSampling::Auto),
                         [](const auto& info) { return std::string(triangleSamplingName(info.param)); });

}  // namespace
}  // namespace tessera
