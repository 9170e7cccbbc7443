// Spherical triangles (Arvo 1995): the solid angle a triangle subtends at a
// point, directions sampled uniformly inside it, and their density; then the
// light set's switch between area and solid-angle sampling. The solid angle
// is checked against a closed form and against quadrature of
// |cos_y| / d^2 over the triangle; the sampler by chi-square with 1e6
// samples on cells whose expected counts are the cells' solid angles.
#include "render/spherical_triangle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/lights.h"
#include "render/scene.h"
#include "render/scene_builder.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

using glm::dvec2;
using glm::dvec3;

constexpr int kSamples = 1000000;
// Chi-square runs in this file: facing, edge-on, tiny, near, very near.
constexpr int kChi2Runs = 5;
const double kAlpha = stats::sidakAlpha(0.01, kChi2Runs);

struct Tri {
  vec3 p0, p1, p2;
};

// Solid angle of (p0, p1, p2) from x by quadrature of |n.(y - x)| / |y - x|^3
// over the triangle, on the square (s, t) -> y = (1 - s) p0 + s (1 - t) p1 + s t p2
// (Jacobian 2 A s): nothing shared with the formulas under test.
double solidAngleByQuadrature(const dvec3& x, const Tri& t, double tolerance) {
  const dvec3 p0(t.p0), p1(t.p1), p2(t.p2);
  const dvec3 cross = glm::cross(p1 - p0, p2 - p0);
  const dvec3 n = glm::normalize(cross);
  const double twiceArea = glm::length(cross);
  return stats::integrateRectangle(
      [&](double s, double u) {
        const dvec3 y = (1.0 - s) * p0 + s * (1.0 - u) * p1 + s * u * p2, d = y - x;
        const double dist = glm::length(d);
        return std::abs(glm::dot(n, d)) / (dist * dist * dist) * twiceArea * s;
      },
      0.0, 1.0, 0.0, 1.0, tolerance, 4000);
}

TEST(SphericalTriangle, AnOctantSubtendsPiOverTwoEitherWayRound) {
  const vec3 x(0.25f, -0.5f, 2.0f);
  const vec3 e0 = x + vec3(3, 0, 0), e1 = x + vec3(0, 3, 0), e2 = x + vec3(0, 0, 3);
  EXPECT_NEAR(sphericalTriangle(x, e0, e1, e2).solidAngle, M_PI / 2, 1e-12);
  EXPECT_NEAR(sphericalTriangle(x, e0, e2, e1).solidAngle, M_PI / 2, 1e-12);
}

// Half a square seen from above one of its corners: by symmetry half of the
// square's atan(a^2 / (h sqrt(h^2 + 2 a^2))), from far away to a hair's
// breadth above it (where the solid angle approaches pi / 2).
TEST(SphericalTriangle, SolidAngleAboveACornerMatchesTheClosedForm) {
  for (float h : {1e3f, 10.0f, 1.0f, 1e-2f, 1e-4f, 1e-6f}) {
    const double a = 1.0, hd = double(h);
    const double expected = 0.5 * std::atan(a * a / (hd * std::sqrt(hd * hd + 2 * a * a)));
    const double omega = sphericalTriangle(vec3(0, 0, h), vec3(0, 0, 0), vec3(1, 0, 0), vec3(1, 1, 0)).solidAngle;
    EXPECT_NEAR(omega, expected, 1e-10 * expected) << "height " << h;
  }
}

TEST(SphericalTriangle, SolidAngleMatchesQuadratureOfCosOverDistanceSquared) {
  stats::Rng rng(0x5a1);
  for (int k = 0; k < 25; ++k) {
    const Tri t{rng.direction() * 2.0f, rng.direction() * 2.0f, rng.direction() * 2.0f};
    // Points from 0.3 to 3 triangle sizes away from the origin's neighbourhood.
    const vec3 x = rng.direction() * (0.5f + 4.0f * rng.uniform());
    const double omega = sphericalTriangle(x, t.p0, t.p1, t.p2).solidAngle;
    const double reference = solidAngleByQuadrature(dvec3(x), t, 1e-10);
    EXPECT_NEAR(omega, reference, 1e-7 * std::max(reference, 1e-3)) << "case " << k;
  }
}

TEST(SphericalTriangle, DegenerateViewsHaveZeroSolidAngleAndNoSample) {
  const vec3 p0(0, 0, 0), p1(1, 0, 0), p2(0, 1, 0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const vec3 points[] = {
      vec3(2, 2, 0),                // on the plane, beside the triangle (edge-on)
      vec3(0.2f, 0.2f, 0),          // on the triangle itself
      p1,                           // at a vertex
      vec3(0.5f, 0, 0),             // on an edge
      vec3(nan, 0, 1),              // not a point
      vec3(std::numeric_limits<float>::infinity(), 0, 1),
  };
  for (const vec3& x : points) {
    const SphericalTriangle t = sphericalTriangle(x, p0, p1, p2);
    EXPECT_EQ(t.solidAngle, 0.0) << x.x << " " << x.y << " " << x.z;
    EXPECT_FALSE(sampleSphericalTriangle(t, vec2(0.3f, 0.6f)).has_value());
  }
  // A triangle with collinear or repeated vertices.
  EXPECT_EQ(sphericalTriangle(vec3(0, 0, 1), p0, p1, vec3(2, 0, 0)).solidAngle, 0.0);
  EXPECT_EQ(sphericalTriangle(vec3(0, 0, 1), p0, p1, p1).solidAngle, 0.0);
}

TEST(SphericalTriangle, CornersOfTheSquareMapToTheVertices) {
  const vec3 x(0.1f, 0.2f, 1.0f), p0(0, 0, 0), p1(1, 0, 0), p2(0, 1, 0);
  const SphericalTriangle t = sphericalTriangle(x, p0, p1, p2);
  const auto at = [&](float ux, float uy) { return *sampleSphericalTriangle(t, vec2(ux, uy)); };
  // u.x = 0: the sub-triangle is the arc a-b; u.y = 0 is always b; (1, 1) is c.
  EXPECT_LT(glm::length(at(0.0f, 0.0f) - t.b), 1e-12);
  EXPECT_LT(glm::length(at(0.7f, 0.0f) - t.b), 1e-12);
  EXPECT_LT(glm::length(at(0.0f, 1.0f) - t.a), 1e-9);
  EXPECT_LT(glm::length(at(1.0f, 1.0f) - t.c), 1e-9);
}

// Cells: the trapezoids of an N x N grid on the square (s, t) of
// solidAngleByQuadrature, whose edges are straight on the triangle (lines
// through p0 and lines parallel to p1 p2), so that each cell's solid angle
// is that of two triangles, exactly. One more cell for directions that miss
// the triangle or samples that failed: expected count 0.
class TriangleHistogram {
 public:
  TriangleHistogram(const vec3& x, const Tri& t, int n) : x_(x), t_(t), n_(n), counts_(size_t(n) * n + 1, 0.0) {}

  void add(const dvec3& w) {
    const std::optional<dvec2> b = planeHit(w);
    const double tol = 1e-9;
    if (!b || b->x < -tol || b->y < -tol || b->x + b->y > 1.0 + tol) {
      counts_.back() += 1.0;
      return;
    }
    const double s = std::clamp(b->x + b->y, 0.0, 1.0), u = s > 0.0 ? std::clamp(b->y / s, 0.0, 1.0) : 0.0;
    const int i = std::min(n_ - 1, int(s * n_)), j = std::min(n_ - 1, int(u * n_));
    counts_[size_t(i) * n_ + j] += 1.0;
  }
  void addFailure() { counts_.back() += 1.0; }
  const std::vector<double>& observed() const { return counts_; }

  // Expected counts of `count` samples uniform in the solid angle.
  std::vector<double> expected(double count) const {
    std::vector<double> e(counts_.size(), 0.0);
    const auto point = [&](double s, double u) {
      const dvec3 p0(t_.p0), p1(t_.p1), p2(t_.p2);
      return vec3((1.0 - s) * p0 + s * (1.0 - u) * p1 + s * u * p2);
    };
    const auto omega = [&](const vec3& a, const vec3& b, const vec3& c) { return sphericalTriangle(x_, a, b, c).solidAngle; };
    double total = 0.0;
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j) {
        const double s0 = double(i) / n_, s1 = double(i + 1) / n_, u0 = double(j) / n_, u1 = double(j + 1) / n_;
        const vec3 a = point(s0, u0), b = point(s1, u0), c = point(s1, u1), d = point(s0, u1);
        // The first row's cells are triangles (a = d = p0).
        const double v = omega(a, b, c) + (i == 0 ? 0.0 : omega(a, c, d));
        e[size_t(i) * n_ + j] = v;
        total += v;
      }
    for (size_t k = 0; k + 1 < e.size(); ++k) e[k] *= count / total;
    return e;
  }

 private:
  // Barycentrics (b1, b2) where x + s w meets the plane, s > 0.
  std::optional<dvec2> planeHit(const dvec3& w) const {
    const dvec3 p0(t_.p0), e1 = dvec3(t_.p1) - p0, e2 = dvec3(t_.p2) - p0, o = dvec3(x_) - p0;
    const dvec3 n = glm::cross(e1, e2);
    const double denom = glm::dot(n, w);
    if (denom == 0.0) return std::nullopt;
    const double s = -glm::dot(n, o) / denom;
    if (!(s > 0.0)) return std::nullopt;
    const dvec3 q = o + s * w;
    const double uu = glm::dot(e1, e1), uv = glm::dot(e1, e2), vv = glm::dot(e2, e2), qu = glm::dot(q, e1),
                 qv = glm::dot(q, e2), det = uu * vv - uv * uv;
    return dvec2((qu * vv - qv * uv) / det, (qv * uu - qu * uv) / det);
  }
  vec3 x_;
  Tri t_;
  int n_;
  std::vector<double> counts_;
};

void expectUniformInSolidAngle(const vec3& x, const Tri& t, uint64_t seed, double minOmega, double maxOmega) {
  const SphericalTriangle st = sphericalTriangle(x, t.p0, t.p1, t.p2);
  ASSERT_GT(st.solidAngle, minOmega);
  ASSERT_LT(st.solidAngle, maxOmega);
  TriangleHistogram h(x, t, 16);
  stats::Rng rng(seed);
  for (int i = 0; i < kSamples; ++i) {
    const std::optional<dvec3> w = sampleSphericalTriangle(st, rng.uniform2());
    if (!w) {
      h.addFailure();
      continue;
    }
    ASSERT_NEAR(glm::length(*w), 1.0, 1e-9);  // unit far below float precision
    h.add(*w);
  }
  const auto r = stats::chi2Test(h.observed(), h.expected(kSamples), kAlpha);
  EXPECT_TRUE(r.passed) << "solid angle " << st.solidAngle << "\n" << r.report;
}

TEST(SphericalTriangleSampling, FacingTriangleIsUniformInSolidAngle) {
  expectUniformInSolidAngle(vec3(0.1f, -0.3f, 0.2f), {vec3(-1, 1, -1), vec3(1.5f, 1.2f, -0.5f), vec3(0.2f, 0.8f, 1.4f)},
                            0x101, 0.1, 3.0);
}

TEST(SphericalTriangleSampling, TriangleSeenNearlyEdgeOnIsUniformInSolidAngle) {
  // 2 cm above the plane of a triangle 1 to 3 m away: a sliver of ~2e-3 sr.
  expectUniformInSolidAngle(vec3(0.0f, 0.3f, 0.02f), {vec3(1, 0, 0), vec3(3, 0, 0), vec3(2, 1, 0)}, 0x102, 1e-4, 1e-2);
}

TEST(SphericalTriangleSampling, TinyTriangleIsUniformInSolidAngle) {
  // A 2 mm triangle 1 m away, ~2e-6 sr: just above LightSet's kMinSolidAngle.
  expectUniformInSolidAngle(vec3(0.0f), {vec3(1.0f, 0.0f, 0.0f), vec3(1.0f, 2e-3f, 0.0f), vec3(1.0f, 0.0f, 2e-3f)},
                            0x103, LightSet::kMinSolidAngle, 1e-5);
}

TEST(SphericalTriangleSampling, NearBigTriangleIsUniformInSolidAngle) {
  // 1 mm above a 4 m triangle: nearly the whole hemisphere.
  expectUniformInSolidAngle(vec3(0.3f, 0.001f, 0.2f), {vec3(-2, 0, -2), vec3(0, 0, 2), vec3(2, 0, -2)}, 0x104, 6.0,
                            2 * M_PI);
}

TEST(SphericalTriangleSampling, AtTheEdgeOfItsDomainNearBigTriangleIsUniformInSolidAngle) {
  // Closer still: the solid angle just below LightSet's kMaxSolidAngle.
  const Tri t{vec3(-2, 0, -2), vec3(0, 0, 2), vec3(2, 0, -2)};
  const vec3 x(0.3f, 3e-5f, 0.2f);
  expectUniformInSolidAngle(x, t, 0x105, 2 * M_PI - 1e-3, LightSet::kMaxSolidAngle);
}

// ∫ pdf dω over the whole sphere, by adaptive quadrature on cones around the
// direction to the triangle's centroid: 1. (Not for slivers, which slip
// between the quadrature's nodes; the chi-square tests cover those.)
TEST(SphericalTriangleSampling, PdfIntegratesToOneOverTheSphere) {
  struct Case {
    vec3 x;
    Tri t;
  };
  const Case cases[] = {
      {vec3(0.1f, -0.3f, 0.2f), {vec3(-1, 1, -1), vec3(1.5f, 1.2f, -0.5f), vec3(0.2f, 0.8f, 1.4f)}},
      {vec3(0.0f, 0.3f, 0.4f), {vec3(1, 0, 0), vec3(3, 0, 0), vec3(2, 1, 0)}},
      {vec3(0.3f, 0.05f, 0.2f), {vec3(-2, 0, -2), vec3(0, 0, 2), vec3(2, 0, -2)}},
  };
  for (const Case& c : cases) {
    const SphericalTriangle st = sphericalTriangle(c.x, c.t.p0, c.t.p1, c.t.p2);
    const vec3 axis = glm::normalize((c.t.p0 + c.t.p1 + c.t.p2) / 3.0f - c.x);
    // Fine rings inside the cone that holds the triangle (5% margin), one bin outside it.
    double cosMin = 1.0;
    for (const vec3& p : {c.t.p0, c.t.p1, c.t.p2})
      cosMin = std::min(cosMin, double(glm::dot(axis, glm::normalize(p - c.x))));
    const double cone = std::min(2.0, 1.05 * (1.0 - cosMin));
    std::vector<double> edges;
    if (cone < 2.0) edges.push_back(-1.0);
    for (int k = 0; k <= 24; ++k) edges.push_back(1.0 - cone * (1.0 - k / 24.0));
    const stats::SphereHistogram h(edges, 32, axis);
    const double integral = h.integrateAdaptive([&](const vec3& w) { return sphericalTrianglePdf(st, dvec3(w)); },
                                                 1e-4, 2000);
    EXPECT_NEAR(integral, 1.0, 2e-3) << "solid angle " << st.solidAngle;
  }
}

// ---------------------------------------------------------------------------
// The light set's switch, through a scene with one emissive triangle.

std::unique_ptr<Scene> oneEmitter(const Tri& t, bool doubleSided) {
  SceneBuilder b;
  Material m;
  m.kdFactor = Color(0.0f);
  m.emission = Color(1.0f, 2.0f, 3.0f);
  m.doubleSided = doubleSided;
  b.addMesh({t.p0, t.p1, t.p2}, {}, {}, {0, 1, 2}, b.addMaterial(m));
  return b.build();
}

// pdf of area sampling for the point y seen from x: d^2 / (A cos_y).
double areaPdf(const vec3& x, const Tri& t, const vec3& y) {
  const dvec3 cross = glm::cross(dvec3(t.p1 - t.p0), dvec3(t.p2 - t.p0));
  const dvec3 d = dvec3(y) - dvec3(x);
  const double dist = glm::length(d);
  return dist * dist / (0.5 * glm::length(cross) * std::abs(glm::dot(glm::normalize(cross), d / dist)));
}

TEST(LightSetSwitch, SolidAngleSamplingWhereTheTriangleIsNeitherTinyNorAroundX) {
  const Tri t{vec3(-2, 0, -2), vec3(2, 0, -2), vec3(0, 0, 2)};  // in y = 0, emitting on both sides
  const auto scene = oneEmitter(t, true);
  const LightSet& lights = scene->lights();
  const vec3 y(0.1f, 0.0f, -0.3f), ny(0, 1, 0);
  struct Case {
    vec3 x;
    bool bySolidAngle;
  };
  const Case cases[] = {
      {vec3(0.2f, 0.5f, 0.1f), true},       // near, above the middle
      {vec3(0.2f, -1e-3f, 0.1f), true},     // 1 mm below it
      {vec3(0.2f, 1e-6f, 0.1f), false},     // a micrometre above it: the triangle is (almost) a hemisphere
      {vec3(0.0f, 5e3f, 0.0f), false},      // 5 km away: tiny
      {vec3(30.0f, 0.05f, 0.0f), true},     // far beside it, nearly edge-on, but not tiny
      {vec3(30.0f, 0.0f, 0.0f), false},     // exactly edge-on
  };
  for (const Case& c : cases) {
    const SphericalTriangle st = sphericalTriangle(c.x, t.p0, t.p1, t.p2);
    EXPECT_EQ(LightSet::samplesBySolidAngle(st), c.bySolidAngle) << c.x.y << ": " << st.solidAngle;
    const float area = lights.pdfTriangle(*scene, 0, c.x, y, ny, TriangleSampling::Area);
    const float solid = lights.pdfTriangle(*scene, 0, c.x, y, ny, TriangleSampling::SolidAngle);
    if (c.x.y != 0.0f) {
      EXPECT_NEAR(area, areaPdf(c.x, t, y), 1e-5 * area);
    }
    if (c.bySolidAngle) {
      EXPECT_NEAR(solid, 1.0 / st.solidAngle, 1e-6 / st.solidAngle);
    } else {
      EXPECT_EQ(solid, area);
    }
  }
}

// No NaN or infinite pdf from any shading point, however degenerate its view
// of the light: a sample is either nothing or has a finite positive pdf, and
// pdfTriangle is finite wherever the emitter could be hit.
TEST(LightSetSwitch, DegenerateViewsGiveFiniteWeightsOrNoSample) {
  const Tri t{vec3(-1, 0, -1), vec3(1, 0, -1), vec3(0, 0, 1)};
  for (bool twoSided : {false, true}) {
    const auto scene = oneEmitter(t, twoSided);
    const vec3 points[] = {vec3(0.1f, 0.0f, 0.1f), vec3(3, 0, 0), t.p0, vec3(0, 0, -1), vec3(0.1f, 1e-7f, 0.1f),
                           vec3(0.1f, -1e-7f, 0.1f), vec3(0.1f, 1e-30f, 0.1f), vec3(2, 1e-6f, 0), vec3(0, 1e8f, 0),
                           vec3(1e-3f, 1e-3f, -1.0f)};
    stats::Rng rng(0x5e7);
    for (TriangleSampling mode : {TriangleSampling::Area, TriangleSampling::SolidAngle})
      for (const vec3& x : points)
        for (int i = 0; i < 2000; ++i) {
          const auto s = scene->lights().sample(*scene, x, rng.uniform(), rng.uniform2(), mode);
          if (!s) continue;
          ASSERT_TRUE(std::isfinite(s->pdf) && s->pdf > 0.0f) << triangleSamplingName(mode) << " " << x.y;
          ASSERT_TRUE(isFinite(s->Li) && std::isfinite(s->distance) && std::isfinite(glm::dot(s->wi, s->wi)));
          const float p = scene->lights().pdfTriangle(*scene, 0, x, s->point, s->normal, mode);
          ASSERT_TRUE(std::isfinite(p)) << triangleSamplingName(mode) << " " << x.y;
        }
  }
}

}  // namespace
}  // namespace tessera
