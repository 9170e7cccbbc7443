// Direct lighting against closed forms (seed DIGEST items 2-4), every strategy.
//
// The camera looks obliquely at a large diffuse plane of albedo rho (nothing
// else in view). With maxDepth = 1 only direct light counts, so a pixel's
// expected value is the average over its footprint of rho / pi * E(x), the
// irradiance at the point x seen through it:
//  - a uniform sky of radiance L: E = pi L at every point of a plane with
//    nothing above it (the finite quad changes nothing: each point of it
//    sees the whole upper hemisphere of sky), so every pixel is rho L;
//  - a polygonal emitter of radiance Le (a square, a disk), parallel to the
//    plane at height h and facing it: E from Lambert's polygon formula
//    E = Le / 2 sum_i angle(a_i, a_i+1) (n . unit(a_i x a_i+1)), a_i = v_i - x,
//    exact for any polygon above the horizon. It reproduces the closed forms
//    at the point below the centre (checked below): the disk of radius r,
//    E = pi Le r^2 / (h^2 + r^2), and the square of half side s,
//    E = 4 Le X / sqrt(1 + X^2) atan(X / sqrt(1 + X^2)), X = s / h;
//  - a point light of intensity I at height h: E = I cos / d^2 = I h / d^3,
//    I / h^2 below it. The bsdf strategy cannot find a delta light: 0;
//  - a glossy Phong plane (seed item 8) under the uniform sky: L (kd + ks A(beta)),
//    A(beta) = integral over the upper hemisphere of (e + 2) / (2 pi) cos^e(alpha)
//    cos(theta_i) dw_i for a viewer at beta from the normal (1 at beta = 0;
//    less at grazing angles, where the lobe dips below the surface), by
//    quadrature in double.
// The footprint average is a 6 x 6 midpoint rule over the pixel, in double,
// with the pinhole camera of the contract (pixel i right, j down).
//
// Tolerances: pixel means are of i.i.d. samples (SamplerKind::Independent);
// we test the whole image, sum(mean - expected) against its variance
// sum(varianceOfMean), at 4.5 sigma (two-sided p = 7e-6), and each 4 x 4 pixel
// block at 5 sigma (p = 6e-7 per block, 36 blocks). A floor of 1e-5 relative
// covers float rounding where the variance is almost zero (light sampling of
// a point light varies only with the jitter).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "render/render.h"
#include "render/scene_builder.h"

namespace tessera {
namespace {

using dvec3 = glm::dvec3;

constexpr double kImageSigmas = 4.5;
constexpr double kBlockSigmas = 5.0;
constexpr double kRoundingRelative = 1e-5;
constexpr int kSize = 24;
constexpr int kBlock = 4;
constexpr int kFootprint = 6;  // sub-rays per pixel side for the expected value

struct StrategyCase {
  Strategy strategy;
  MisHeuristic heuristic;
  std::string name;
  TriangleSampling triangles = TriangleSampling::Area;
};
void PrintTo(const StrategyCase& c, std::ostream* os) { *os << c.name; }

std::vector<StrategyCase> strategies() {
  return {{Strategy::Bsdf, MisHeuristic::Balance, "bsdf"},
          {Strategy::Light, MisHeuristic::Balance, "light"},
          {Strategy::Mis, MisHeuristic::Balance, "mis_balance"},
          {Strategy::Mis, MisHeuristic::Power, "mis_power"},
          // Emissive triangles sampled by solid angle: another light technique, the same answers.
          {Strategy::Light, MisHeuristic::Balance, "light_solid_angle", TriangleSampling::SolidAngle},
          {Strategy::Mis, MisHeuristic::Balance, "mis_balance_solid_angle", TriangleSampling::SolidAngle}};
}

// The project's look-at camera with +Y up.
Camera lookAt(const vec3& position, const vec3& target, float yfov) {
  return Camera::lookAt(position, target, vec3(0, 1, 0), yfov);
}

// The contract's pinhole camera, in double: the ray through film point (x, y).
dvec3 cameraDirection(const Camera& c, double x, double y, int width, int height) {
  const double tanHalf = std::tan(0.5 * double(c.yfov));
  const double aspect = double(width) / double(height);
  const double sx = (2.0 * x / width - 1.0) * tanHalf * aspect;
  const double sy = (1.0 - 2.0 * y / height) * tanHalf;
  return glm::normalize(dvec3(c.forward) + sx * dvec3(c.right) + sy * dvec3(c.up));
}

// Irradiance at x (normal n) from a uniform polygon of radiance Le whose
// vertices are all above x's horizon (Lambert's formula).
double polygonIrradiance(const std::vector<dvec3>& vertices, const dvec3& x, const dvec3& n, double Le) {
  double sum = 0.0;
  for (size_t i = 0; i < vertices.size(); ++i) {
    const dvec3 a = glm::normalize(vertices[i] - x), b = glm::normalize(vertices[(i + 1) % vertices.size()] - x);
    const dvec3 c = glm::cross(a, b);
    const double len = glm::length(c);
    if (len <= 0.0) continue;
    const double angle = std::atan2(len, glm::dot(a, b));
    sum += angle * glm::dot(n, c / len);
  }
  return 0.5 * Le * std::abs(sum);
}

// Expected pixel means for a camera looking at the plane y = 0, given the
// radiance leaving each plane point.
std::vector<double> expectedImage(const Camera& cam, const std::function<dvec3(const dvec3&)>& radianceAt) {
  std::vector<double> e(size_t(kSize) * kSize * 3, 0.0);
  for (int j = 0; j < kSize; ++j)
    for (int i = 0; i < kSize; ++i) {
      dvec3 acc(0.0);
      for (int b = 0; b < kFootprint; ++b)
        for (int a = 0; a < kFootprint; ++a) {
          const dvec3 d = cameraDirection(cam, i + (a + 0.5) / kFootprint, j + (b + 0.5) / kFootprint, kSize, kSize);
          const dvec3 o(cam.position);
          const double t = -o.y / d.y;
          acc += radianceAt(o + t * d);
        }
      acc /= double(kFootprint * kFootprint);
      for (int k = 0; k < 3; ++k) e[(size_t(j) * kSize + i) * 3 + k] = acc[k];
    }
  return e;
}

// Pixel means and variances of the mean, in double from the film's sums.
void pixelStatistics(const Film& film, std::vector<double>& mean, std::vector<double>& var) {
  const size_t n = film.sums().size();
  mean.assign(n, 0.0);
  var.assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const double c = film.counts()[i / 3];
    mean[i] = film.sums()[i] / c;
    var[i] = std::max(0.0, (film.sumSquares()[i] - c * mean[i] * mean[i]) / (c - 1.0)) / c;
  }
}

// The image-level and block-level z tests of the header comment.
void expectMatches(const Film& film, const std::vector<double>& expected) {
  ASSERT_EQ(film.nonFinite(), 0u);
  std::vector<double> mean, var;
  pixelStatistics(film, mean, var);
  for (int k = 0; k < 3; ++k) {
    double diff = 0.0, v = 0.0, total = 0.0;
    for (size_t p = 0; p < size_t(kSize) * kSize; ++p) {
      diff += mean[p * 3 + k] - expected[p * 3 + k];
      v += var[p * 3 + k];
      total += expected[p * 3 + k];
    }
    const double slack = kImageSigmas * std::sqrt(v) + kRoundingRelative * std::abs(total);
    EXPECT_LE(std::abs(diff), slack) << "channel " << k << ": image sum " << diff + total << ", expected " << total
                                     << ", sigma " << std::sqrt(v);
    for (int by = 0; by < kSize; by += kBlock)
      for (int bx = 0; bx < kSize; bx += kBlock) {
        double bd = 0.0, bv = 0.0, bt = 0.0;
        for (int y = by; y < by + kBlock; ++y)
          for (int x = bx; x < bx + kBlock; ++x) {
            const size_t i = (size_t(y) * kSize + x) * 3 + k;
            bd += mean[i] - expected[i];
            bv += var[i];
            bt += expected[i];
          }
        const double bslack = kBlockSigmas * std::sqrt(bv) + kRoundingRelative * std::abs(bt);
        EXPECT_LE(std::abs(bd), bslack) << "channel " << k << ", block at (" << bx << ", " << by << "): sum "
                                        << bd + bt << ", expected " << bt << ", sigma " << std::sqrt(bv);
      }
  }
}

RenderSettings directSettings(const StrategyCase& c, uint32_t spp, uint64_t seed) {
  RenderSettings s;
  s.width = s.height = kSize;
  s.spp = spp;
  s.seed = seed;
  s.sampler = SamplerKind::Independent;
  s.integrator.strategy = c.strategy;
  s.integrator.heuristic = c.heuristic;
  s.integrator.triangleSampling = c.triangles;
  s.integrator.maxDepth = 1;  // direct light only
  return s;
}

// A 40 m x 40 m quad at y = 0 facing +Y: it fills every view below.
void addGround(SceneBuilder& b, const Color& rho) {
  Material m;
  m.kdFactor = rho;
  m.ksConstant = Color(0.0f);
  b.addQuad(vec3(-20, 0, 20), vec3(40, 0, 0), vec3(0, 0, -40), b.addMaterial(m));
}

// Emitter material: emits, reflects nothing.
uint32_t addEmitterMaterial(SceneBuilder& b, const Color& Le) {
  Material m;
  m.kdFactor = Color(0.0f);
  m.emission = Le;
  return b.addMaterial(m);
}

// A horizontal polygon at height h facing down (clockwise seen from above).
void addDownFacingPolygon(SceneBuilder& b, const std::vector<dvec3>& ring, uint32_t material) {
  std::vector<vec3> p;
  std::vector<uint32_t> idx;
  dvec3 centre(0.0);
  for (const dvec3& v : ring) centre += v;
  centre /= double(ring.size());
  p.push_back(vec3(centre));
  for (const dvec3& v : ring) p.push_back(vec3(v));
  for (uint32_t i = 0; i < ring.size(); ++i) {
    const uint32_t a = 1 + i, c = 1 + (i + 1) % uint32_t(ring.size());
    // The ring runs counter-clockwise seen from above (+Y): (0, a, c) faces up, (0, c, a) down.
    idx.insert(idx.end(), {0, c, a});
  }
  b.addMesh(p, {}, {}, idx, material);
}

std::vector<dvec3> squareRing(double halfSide, double h) {
  // Counter-clockwise seen from +Y: x -> -z.
  return {dvec3(-halfSide, h, halfSide), dvec3(halfSide, h, halfSide), dvec3(halfSide, h, -halfSide),
          dvec3(-halfSide, h, -halfSide)};
}

std::vector<dvec3> diskRing(double radius, double h, int segments) {
  std::vector<dvec3> ring;
  for (int i = 0; i < segments; ++i) {
    const double phi = 2.0 * M_PI * i / segments;
    ring.emplace_back(radius * std::cos(phi), h, -radius * std::sin(phi));  // counter-clockwise from +Y
  }
  return ring;
}

// ---------------------------------------------------------------------------

TEST(DirectLightingOracle, PolygonFormulaMatchesTheDiskAndSquareClosedForms) {
  const double h = 1.0, Le = 3.0, r = 0.3, s = 0.25;
  const dvec3 below(0.0), up(0, 1, 0);
  const double disk = M_PI * Le * r * r / (h * h + r * r);
  EXPECT_NEAR(polygonIrradiance(diskRing(r, h, 4096), below, up, Le), disk, 1e-6 * disk);
  const double X = s / h, q = std::sqrt(1.0 + X * X);
  const double square = 4.0 * Le * X / q * std::atan(X / q);
  EXPECT_NEAR(polygonIrradiance(squareRing(s, h), below, up, Le), square, 1e-12 * square);
  // Far away a polygon acts like a point source of intensity Le A cos.
  const double far = 50.0;
  EXPECT_NEAR(polygonIrradiance(squareRing(s, far), below, up, Le), Le * 4 * s * s / (far * far), 1e-6 * Le);
}

class DirectLighting : public ::testing::TestWithParam<StrategyCase> {};

TEST_P(DirectLighting, DiffusePlaneUnderUniformSkyReflectsAlbedoTimesSky) {
  const Color rho(0.2f, 0.5f, 0.8f), sky(1.0f, 2.0f, 0.5f);
  SceneBuilder b;
  addGround(b, rho);
  b.setEnvironment(Environment::constant(sky));
  const Camera cam = lookAt(vec3(0, 2, 2), vec3(0, 0, 0), 0.8f);
  b.setCamera(cam);
  const auto scene = b.build();
  const Film film = renderImage(*scene, directSettings(GetParam(), 32, 11), 16, 0);
  const std::vector<double> expected =
      expectedImage(cam, [&](const dvec3&) { return dvec3(rho) * dvec3(sky); });
  expectMatches(film, expected);
}

TEST_P(DirectLighting, SquareEmitterAbovePlaneGivesFormFactorIrradiance) {
  const Color rho(0.6f, 0.4f, 0.9f);
  const double h = 1.0, halfSide = 0.25, Le = 4.0;
  SceneBuilder b;
  addGround(b, rho);
  const std::vector<dvec3> ring = squareRing(halfSide, h);
  addDownFacingPolygon(b, ring, addEmitterMaterial(b, Color(float(Le))));
  // Every camera ray points downwards, so none meets the emitter.
  const Camera cam = lookAt(vec3(0, 0.6f, 1.2f), vec3(0, 0, 0), 0.6f);
  b.setCamera(cam);
  const auto scene = b.build();
  const Film film = renderImage(*scene, directSettings(GetParam(), 64, 12), 16, 0);
  const std::vector<double> expected = expectedImage(cam, [&](const dvec3& x) {
    return dvec3(rho) / M_PI * polygonIrradiance(ring, x, dvec3(0, 1, 0), Le);
  });
  expectMatches(film, expected);
}

TEST_P(DirectLighting, DiskEmitterAbovePlaneGivesFormFactorIrradiance) {
  const Color rho(0.5f);
  const double h = 0.8, radius = 0.3, Le = 5.0;
  SceneBuilder b;
  addGround(b, rho);
  const std::vector<dvec3> ring = diskRing(radius, h, 64);
  addDownFacingPolygon(b, ring, addEmitterMaterial(b, Color(float(Le))));
  const Camera cam = lookAt(vec3(0.3f, 0.5f, 1.0f), vec3(0, 0, 0), 0.6f);
  b.setCamera(cam);
  const auto scene = b.build();
  const Film film = renderImage(*scene, directSettings(GetParam(), 64, 13), 16, 0);
  const std::vector<double> expected = expectedImage(cam, [&](const dvec3& x) {
    return dvec3(rho) / M_PI * polygonIrradiance(ring, x, dvec3(0, 1, 0), Le);
  });
  expectMatches(film, expected);
  // The 64-gon is within 0.2% of the disk it approximates, below its centre.
  const double disk = M_PI * Le * radius * radius / (h * h + radius * radius);
  EXPECT_NEAR(polygonIrradiance(ring, dvec3(0.0), dvec3(0, 1, 0), Le), disk, 2e-3 * disk);
}

TEST_P(DirectLighting, PointLightGivesIntensityOverDistanceSquared) {
  const Color rho(0.7f, 0.5f, 0.3f);
  const double h = 0.7;
  const Color I(2.0f, 1.0f, 3.0f);
  SceneBuilder b;
  addGround(b, rho);
  PunctualLight light;
  light.type = PunctualType::Point;
  light.position = vec3(0.0f, float(h), 0.0f);
  light.intensity = I;
  b.addPunctualLight(light);
  const Camera cam = lookAt(vec3(0, 0.5f, 1.0f), vec3(0, 0, 0), 0.6f);
  b.setCamera(cam);
  const auto scene = b.build();
  const Film film = renderImage(*scene, directSettings(GetParam(), 16, 14), 16, 0);
  if (GetParam().strategy == Strategy::Bsdf) {
    // BRDF-sampled rays never hit a point: the image is black.
    ASSERT_EQ(film.nonFinite(), 0u);
    for (double v : film.sums()) ASSERT_EQ(v, 0.0);
    return;
  }
  const dvec3 lightPos(light.position);
  const std::vector<double> expected = expectedImage(cam, [&](const dvec3& x) {
    const dvec3 d = lightPos - x;
    const double dist = glm::length(d);
    return dvec3(rho) / M_PI * dvec3(I) * (h / (dist * dist * dist));
  });
  expectMatches(film, expected);
  // The pixel next to the image centre looks within 0.03 m of the point below
  // the light, where the radiance is rho / pi I / h^2 to 0.5%.
  std::vector<double> mean, var;
  pixelStatistics(film, mean, var);
  const size_t centre = (size_t(kSize / 2) * kSize + kSize / 2) * 3;
  for (int k = 0; k < 3; ++k) {
    const double closedForm = rho[k] / M_PI * I[k] / (h * h);
    EXPECT_NEAR(mean[centre + k], closedForm, 0.01 * closedForm) << "channel " << k;
  }
}

// A(beta) of the header comment on a table of beta, by the midpoint rule in
// the lobe's frame (alpha from the mirror direction R, phi around it).
class PhongAlbedoTable {
 public:
  explicit PhongAlbedoTable(double e) {
    for (int b = 0; b <= kSteps; ++b) values_[b] = integrate(e, 0.5 * M_PI * b / kSteps);
  }
  double operator()(double beta) const {
    const double f = std::clamp(beta / (0.5 * M_PI), 0.0, 1.0) * kSteps;
    const int i = std::min(int(f), kSteps - 1);
    return values_[i] + (f - i) * (values_[i + 1] - values_[i]);
  }
  static double integrate(double e, double beta) {
    const dvec3 n(0, 0, 1), wo(std::sin(beta), 0, std::cos(beta));
    const dvec3 R = 2.0 * glm::dot(n, wo) * n - wo;
    const dvec3 T = glm::normalize(glm::cross(R, dvec3(0, 1, 0))), B = glm::cross(R, T);
    const int na = 400, np = 400;
    // Only wi.z = cos(theta_i) matters: cos(alpha) R.z + sin(alpha) (cos(phi) T.z + sin(phi) B.z).
    std::vector<double> aroundZ(np);
    for (int p = 0; p < np; ++p) {
      const double phi = 2.0 * M_PI * (p + 0.5) / np;
      aroundZ[p] = std::cos(phi) * T.z + std::sin(phi) * B.z;
    }
    double sum = 0.0;
    for (int a = 0; a < na; ++a) {
      const double alpha = 0.5 * M_PI * (a + 0.5) / na, ca = std::cos(alpha), sa = std::sin(alpha);
      const double lobe = (e + 2.0) / (2.0 * M_PI) * std::pow(ca, e) * sa;
      double ring = 0.0;
      for (int p = 0; p < np; ++p) ring += std::max(0.0, ca * R.z + sa * aroundZ[p]);
      sum += lobe * ring;
    }
    return sum * (0.5 * M_PI / na) * (2.0 * M_PI / np);
  }

 private:
  static constexpr int kSteps = 360;
  double values_[kSteps + 1];
};

TEST(DirectLightingOracle, PhongLobeIntegralIsOneAtNormalIncidence) {
  // (e + 2) / (2 pi) integral cos^(e+1) dw = 1 when R = n.
  for (double e : {1.0, 20.0, 300.0}) EXPECT_NEAR(PhongAlbedoTable::integrate(e, 0.0), 1.0, 2e-4) << e;
  EXPECT_LT(PhongAlbedoTable::integrate(20.0, 1.3), 0.5) << "at grazing angles the lobe is cut by the horizon";
}

TEST_P(DirectLighting, GlossyPhongPlaneUnderUniformSkyReflectsTheLobeIntegral) {
  const Color kd(0.1f, 0.05f, 0.2f), ks(0.6f, 0.7f, 0.5f), sky(1.0f, 0.8f, 0.6f);
  const float e = 20.0f;
  SceneBuilder b;
  Material m;
  m.kdFactor = kd;
  m.ksConstant = ks;
  m.exponent = e;
  b.addQuad(vec3(-20, 0, 20), vec3(40, 0, 0), vec3(0, 0, -40), b.addMaterial(m));
  b.setEnvironment(Environment::constant(sky));
  // Viewing angles from about 30 to 85 degrees off the normal.
  const Camera cam = lookAt(vec3(0, 1, 1.6f), vec3(0, 0, 0), 0.9f);
  b.setCamera(cam);
  const auto scene = b.build();
  const Film film = renderImage(*scene, directSettings(GetParam(), 256, 15), 16, 0);
  const PhongAlbedoTable albedo(e);
  const dvec3 eye(cam.position);
  const std::vector<double> expected = expectedImage(cam, [&](const dvec3& x) {
    const double beta = std::acos(std::clamp(glm::normalize(eye - x).y, -1.0, 1.0));
    return dvec3(sky) * (dvec3(kd) + dvec3(ks) * albedo(beta));
  });
  expectMatches(film, expected);
}

INSTANTIATE_TEST_SUITE_P(Strategies, DirectLighting, ::testing::ValuesIn(strategies()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace tessera
