// Light-probe mappings (CONTRACT "Environment", seed DIGEST item 12):
//   latlong: s = 0.5 + atan2(d.x, -d.z) / (2 pi), t = acos(d.y) / pi, row 0 at the top;
//   angular: (u, v) = (d.x, d.y) acos(-d.z) / (pi sqrt(d.x^2 + d.y^2)),
//            s = (u + 1) / 2, t = (1 - v) / 2 (v up, forward = -Z);
//   probe rotation by +deg about +Y (right-handed: -Z turns towards -X).
// Every expectation here is computed from those formulas in double, written
// out again in this file, never with the renderer's own mapping code.
//
// Checked: the functions of probe_mapping.h (values, round trips, the
// Jacobian against finite differences and its integral 4 pi); what camera
// rays see (every texel of a probe whose texels all differ, for whole
// spheres of directions, with and without rotation); where a single marked
// texel appears in a rendered image, seen directly and in a Phong mirror.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <sstream>
#include <vector>

#include "render/integrator.h"
#include "render/probe_mapping.h"
#include "render/render.h"
#include "render/scene_builder.h"

namespace tessera {
namespace {

using dvec2 = glm::dvec2;
using dvec3 = glm::dvec3;

// ---- the contract's formulas, in double --------------------------------------

dvec2 contractImagePoint(ProbeMapping mapping, const dvec3& d) {
  if (mapping == ProbeMapping::LatLong)
    return {0.5 + std::atan2(d.x, -d.z) / (2.0 * M_PI), std::acos(std::clamp(d.y, -1.0, 1.0)) / M_PI};
  const double planar = std::sqrt(d.x * d.x + d.y * d.y);
  const double r = planar > 0 ? std::acos(std::clamp(-d.z, -1.0, 1.0)) / (M_PI * planar) : 0.0;
  return {0.5 * (d.x * r + 1.0), 0.5 * (1.0 - d.y * r)};
}

// The inverse: latlong phi = 2 pi (s - 0.5), theta = pi t; angular: angle
// from -Z = pi rho, around it atan2(v, u).
dvec3 contractDirection(ProbeMapping mapping, const dvec2& st) {
  if (mapping == ProbeMapping::LatLong) {
    const double phi = 2.0 * M_PI * (st.x - 0.5), theta = M_PI * st.y;
    return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
  }
  const double u = 2.0 * st.x - 1.0, v = 1.0 - 2.0 * st.y;
  const double rho = std::sqrt(u * u + v * v), angle = M_PI * rho, around = std::atan2(v, u);
  return {std::sin(angle) * std::cos(around), std::sin(angle) * std::sin(around), -std::cos(angle)};
}

// World direction -> probe direction for a probe rotated by deg about +Y
// (the inverse of the right-handed rotation R_y(deg)).
dvec3 worldToProbe(const dvec3& w, double deg) {
  const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  return {c * w.x - s * w.z, w.y, s * w.x + c * w.z};
}
dvec3 probeToWorld(const dvec3& p, double deg) {
  const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  return {c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
}

// ---- the contract's pinhole camera, in double -------------------------------

Camera lookAlong(const vec3& position, const dvec3& forward, float yfov) {
  Camera c;
  c.position = position;
  c.forward = glm::normalize(vec3(forward));
  const vec3 worldUp = std::abs(c.forward.y) > 0.99f ? vec3(0, 0, -1) : vec3(0, 1, 0);
  c.right = glm::normalize(glm::cross(c.forward, worldUp));
  c.up = glm::cross(c.right, c.forward);
  c.yfov = yfov;
  return c;
}

// Film position (x right, y down, in pixels) where a direction appears.
dvec2 project(const Camera& c, const dvec3& d, int width, int height) {
  const double z = glm::dot(d, dvec3(c.forward));
  const double sx = glm::dot(d, dvec3(c.right)) / z, sy = glm::dot(d, dvec3(c.up)) / z;
  const double tanHalf = std::tan(0.5 * double(c.yfov)), aspect = double(width) / height;
  return {(sx / (tanHalf * aspect) + 1.0) * 0.5 * width, (1.0 - sy / tanHalf) * 0.5 * height};
}

dvec3 filmDirection(const Camera& c, double x, double y, int width, int height) {
  const double tanHalf = std::tan(0.5 * double(c.yfov)), aspect = double(width) / height;
  const double sx = (2.0 * x / width - 1.0) * tanHalf * aspect, sy = (1.0 - 2.0 * y / height) * tanHalf;
  return glm::normalize(dvec3(c.forward) + sx * dvec3(c.right) + sy * dvec3(c.up));
}

// ---- probes -------------------------------------------------------------------

// Every texel a different colour: (x + 1, y + 1, 0.5) tells which texel a lookup used.
FloatImage labelledProbe(int width, int height) {
  FloatImage img;
  img.width = width;
  img.height = height;
  img.channels = 3;
  img.pixels.resize(size_t(width) * height * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      float* p = &img.pixels[(size_t(y) * width + x) * 3];
      p[0] = float(x + 1);
      p[1] = float(y + 1);
      p[2] = 0.5f;
    }
  return img;
}

// Black except one texel of radiance (0, 5, 0).
FloatImage markedProbe(int width, int height, int mx, int my) {
  FloatImage img;
  img.width = width;
  img.height = height;
  img.channels = 3;
  img.pixels.assign(size_t(width) * height * 3, 0.0f);
  img.pixels[(size_t(my) * width + mx) * 3 + 1] = 5.0f;
  return img;
}

Environment makeEnvironment(const FloatImage& img, ProbeMapping mapping, float rotationDeg) {
  EnvironmentOptions o;
  o.mapping = mapping;
  o.rotationDeg = rotationDeg;
  return Environment(img, o, "test probe");
}

struct MappingCase {
  ProbeMapping mapping;
  int width, height;
  int markX, markY;  // the marked texel, away from seams and poles
};
void PrintTo(const MappingCase& c, std::ostream* os) { *os << probeMappingName(c.mapping); }

std::vector<MappingCase> mappings() {
  return {{ProbeMapping::LatLong, 64, 32, 40, 12}, {ProbeMapping::Angular, 64, 64, 40, 24}};
}

// The texel centre's world direction by the contract.
dvec3 markedDirection(const MappingCase& c, double rotationDeg) {
  const dvec2 st((c.markX + 0.5) / c.width, (c.markY + 0.5) / c.height);
  return probeToWorld(contractDirection(c.mapping, st), rotationDeg);
}

// Which texel the contract says world direction w lands in; false when it is
// within `margin` texels of a texel edge (float rounding could go either way).
bool contractTexel(const MappingCase& c, const dvec3& w, double rotationDeg, int& x, int& y, double margin) {
  const dvec2 st = contractImagePoint(c.mapping, worldToProbe(glm::normalize(w), rotationDeg));
  const double fx = st.x * c.width, fy = st.y * c.height;
  auto nearEdge = [&](double f) { return std::abs(f - std::round(f)) < margin; };
  if (nearEdge(fx) || nearEdge(fy)) return false;
  x = std::clamp(int(std::floor(fx)), 0, c.width - 1);
  y = std::clamp(int(std::floor(fy)), 0, c.height - 1);
  return true;
}

class ProbeMappingTest : public ::testing::TestWithParam<MappingCase> {};

// ---- probe_mapping.h ------------------------------------------------------------

TEST(ProbeMappingFormulas, KnownDirectionsLandWhereTheContractSays) {
  auto expectAt = [](ProbeMapping m, vec3 d, double s, double t) {
    const vec2 st = directionToImage(m, glm::normalize(d));
    EXPECT_NEAR(st.x, s, 1e-6) << probeMappingName(m) << " d = " << d.x << " " << d.y << " " << d.z;
    EXPECT_NEAR(st.y, t, 1e-6) << probeMappingName(m) << " d = " << d.x << " " << d.y << " " << d.z;
  };
  // latlong: the centre column looks along -Z, +X a quarter turn to the right, +Y row 0.
  expectAt(ProbeMapping::LatLong, {0, 0, -1}, 0.5, 0.5);
  expectAt(ProbeMapping::LatLong, {1, 0, 0}, 0.75, 0.5);
  expectAt(ProbeMapping::LatLong, {-1, 0, 0}, 0.25, 0.5);
  expectAt(ProbeMapping::LatLong, {0, 1, -1}, 0.5, 0.25);
  expectAt(ProbeMapping::LatLong, {0, -1, -1}, 0.5, 0.75);
  expectAt(ProbeMapping::LatLong, {1, 0, 1}, 0.875, 0.5);
  // angular: forward in the centre, 90 degrees off at half the radius, v up.
  expectAt(ProbeMapping::Angular, {0, 0, -1}, 0.5, 0.5);
  expectAt(ProbeMapping::Angular, {1, 0, 0}, 0.75, 0.5);
  expectAt(ProbeMapping::Angular, {0, 1, 0}, 0.5, 0.25);
  expectAt(ProbeMapping::Angular, {0, -1, 0}, 0.5, 0.75);
  expectAt(ProbeMapping::Angular, {-1, 0, -1}, 0.5 - 0.125, 0.5);  // 45 degrees: a quarter of the radius
  const vec2 back = directionToImage(ProbeMapping::Angular, vec3(0, 0, 1));
  EXPECT_NEAR(glm::length(2.0f * back - vec2(1.0f)), 1.0f, 1e-6f) << "straight back is on the circumference";
}

TEST_P(ProbeMappingTest, DirectionToImageFollowsTheContractFormulaAndRoundTrips) {
  const ProbeMapping m = GetParam().mapping;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const double z = 2.0 * u(rng) - 1.0, phi = 2.0 * M_PI * u(rng), r = std::sqrt(1.0 - z * z);
    const dvec3 d(r * std::cos(phi), r * std::sin(phi), z);
    // Stay off the latlong seam (+Z) and poles, and the angular back point.
    if (m == ProbeMapping::LatLong && (std::abs(d.y) > 0.999 || (d.z > 0 && std::abs(d.x) < 1e-3))) continue;
    if (m == ProbeMapping::Angular && d.z > 0.999) continue;
    const dvec2 expected = contractImagePoint(m, d);
    const vec2 st = directionToImage(m, vec3(d));
    ASSERT_NEAR(st.x, expected.x, 2e-5) << i;
    ASSERT_NEAR(st.y, expected.y, 2e-5) << i;
    const std::optional<vec3> back = imageToDirection(m, st);
    ASSERT_TRUE(back.has_value()) << i;
    ASSERT_LT(glm::length(dvec3(*back) - d), 2e-4) << i;
    ++checked;
  }
  EXPECT_GT(checked, 19000);
  // And from the image side, on a grid of texel centres.
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) {
      const dvec2 st((i + 0.5) / 64, (j + 0.5) / 64);
      const std::optional<vec3> d = imageToDirection(m, vec2(st));
      if (m == ProbeMapping::Angular && glm::length(2.0 * st - 1.0) > 1.0) {
        EXPECT_FALSE(d.has_value()) << "outside the angular disk is no direction";
        continue;
      }
      ASSERT_TRUE(d.has_value());
      EXPECT_LT(glm::length(dvec3(*d) - contractDirection(m, st)), 1e-5);
      const vec2 again = directionToImage(m, *d);
      EXPECT_NEAR(again.x, st.x, 1e-4);
      EXPECT_NEAR(again.y, st.y, 1e-4);
    }
}

TEST_P(ProbeMappingTest, ImageJacobianIsTheAreaRatioAndIntegratesToFourPi) {
  const ProbeMapping m = GetParam().mapping;
  // dω/(ds dt) = |∂d/∂s x ∂d/∂t|, by central differences of the contract's inverse.
  const double h = 1e-5;
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 16; ++i) {
      const dvec2 st((i + 0.37) / 16, (j + 0.61) / 16);
      if (m == ProbeMapping::Angular && glm::length(2.0 * st - 1.0) > 0.98) continue;
      const dvec3 ds = (contractDirection(m, st + dvec2(h, 0)) - contractDirection(m, st - dvec2(h, 0))) / (2 * h);
      const dvec3 dt = (contractDirection(m, st + dvec2(0, h)) - contractDirection(m, st - dvec2(0, h))) / (2 * h);
      const double expected = glm::length(glm::cross(ds, dt));
      EXPECT_NEAR(imageJacobian(m, vec2(st)), expected, 1e-3 * expected + 1e-4) << st.x << " " << st.y;
    }
  // Midpoint rule over the unit square.
  const int n = 1024;
  double total = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) total += imageJacobian(m, vec2((i + 0.5f) / n, (j + 0.5f) / n));
  total /= double(n) * n;
  EXPECT_NEAR(total, 4.0 * M_PI, 2e-3 * 4.0 * M_PI);
  if (m == ProbeMapping::Angular) {
    EXPECT_EQ(imageJacobian(m, vec2(0.02f, 0.02f)), 0.0f) << "outside the disk";
  }
}

TEST(ProbeMappingDefaults, MappingFollowsTheAspectRatio) {
  EXPECT_EQ(Environment(labelledProbe(8, 4), {}, "2:1").mapping(), ProbeMapping::LatLong);
  EXPECT_EQ(Environment(labelledProbe(8, 8), {}, "1:1").mapping(), ProbeMapping::Angular);
}

// ---- what camera rays see ------------------------------------------------------

// Six 90-degree views cover the sphere; every ray's radiance is the texel
// the contract names (the labels say which one the renderer used).
void expectCameraRaysSeeContractTexels(const MappingCase& c, float rotationDeg) {
  SceneBuilder b;
  b.setEnvironment(makeEnvironment(labelledProbe(c.width, c.height), c.mapping, rotationDeg));
  const auto scene = b.build();
  const int size = 40;
  const dvec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  int checked = 0, wrong = 0;
  std::ostringstream firstWrong;
  for (const dvec3& axis : axes) {
    const Camera cam = lookAlong(vec3(0.0f), axis, float(M_PI / 2));
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        const Ray ray = cam.generateRay(i + 0.5f, j + 0.5f, size, size);
        const dvec3 w(ray.direction);
        if (c.mapping == ProbeMapping::Angular && worldToProbe(w, rotationDeg).z > 0.995) continue;  // the singular back point
        int tx, ty;
        if (!contractTexel(c, w, rotationDeg, tx, ty, 0.01)) continue;
        const PixelSampler pixel(SamplerKind::Independent, 1, 0);
        Sampler sampler(pixel, 0);
        PathCounters counters;
        const Color L = pathRadiance(*scene, IntegratorSettings{}, ray, sampler, counters);
        ++checked;
        if (L.r != float(tx + 1) || L.g != float(ty + 1) || L.b != 0.5f) {
          if (wrong++ == 0)
            firstWrong << "direction (" << w.x << ", " << w.y << ", " << w.z << "): expected texel (" << tx << ", "
                       << ty << "), got label (" << L.r - 1 << ", " << L.g - 1 << ", " << L.b << ")";
        }
      }
  }
  EXPECT_GT(checked, 6 * size * size * 9 / 10);
  EXPECT_EQ(wrong, 0) << wrong << " of " << checked << " rays saw the wrong texel; first: " << firstWrong.str();
}

TEST_P(ProbeMappingTest, CameraRaysSeeTheTexelTheContractNames) { expectCameraRaysSeeContractTexels(GetParam(), 0.0f); }

TEST_P(ProbeMappingTest, CameraRaysSeeTheTexelTheContractNamesWithProbeRotation) {
  expectCameraRaysSeeContractTexels(GetParam(), 30.0f);
  expectCameraRaysSeeContractTexels(GetParam(), -110.0f);
}

// ---- where a marked texel appears in a render ------------------------------------

// The green channel's sum over the image and its centroid; with the per-pixel
// variances of the mean, their standard deviations (the centroid's by the
// delta method: Var(c) = sum var_i |x_i - c|^2 / total^2).
struct Blob {
  dvec2 centroid{0.0};
  double total = 0.0;
  double totalSigma = 0.0, centroidSigma = 0.0;
};

Blob greenBlob(const std::vector<float>& rgb, int size, const std::vector<float>* variance = nullptr) {
  Blob b;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double g = rgb[(size_t(y) * size + x) * 3 + 1];
      b.total += g;
      b.centroid += g * dvec2(x + 0.5, y + 0.5);
    }
  if (b.total > 0) b.centroid /= b.total;
  if (variance && b.total > 0) {
    double vt = 0.0, vc = 0.0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const double v = (*variance)[(size_t(y) * size + x) * 3 + 1];
        const dvec2 d = dvec2(x + 0.5, y + 0.5) - b.centroid;
        vt += v;
        vc += v * glm::dot(d, d);
      }
    b.totalSigma = std::sqrt(vt);
    b.centroidSigma = std::sqrt(vc) / b.total;
  }
  return b;
}

// The image the contract predicts for camera rays: the marked texel's
// coverage of each pixel (16 x 16 sub-rays), times its radiance 5.
std::vector<float> predictedDirectImage(const MappingCase& c, const Camera& cam, int size, double rotationDeg) {
  std::vector<float> rgb(size_t(size) * size * 3, 0.0f);
  const int sub = 16;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      int inside = 0;
      for (int b = 0; b < sub; ++b)
        for (int a = 0; a < sub; ++a) {
          const dvec3 w = filmDirection(cam, x + (a + 0.5) / sub, y + (b + 0.5) / sub, size, size);
          int tx, ty;
          if (contractTexel(c, w, rotationDeg, tx, ty, 0.0) && tx == c.markX && ty == c.markY) ++inside;
        }
      rgb[(size_t(y) * size + x) * 3 + 1] = 5.0f * float(inside) / float(sub * sub);
    }
  return rgb;
}

void expectMarkedTexelSeenDirectly(const MappingCase& c, float rotationDeg) {
  const dvec3 m = markedDirection(c, rotationDeg);
  SceneBuilder b;
  b.setEnvironment(makeEnvironment(markedProbe(c.width, c.height, c.markX, c.markY), c.mapping, rotationDeg));
  // Aimed a few degrees off the texel, so that where it lands is a real prediction.
  const Camera cam = lookAlong(vec3(0.0f), glm::normalize(m + dvec3(0.06, -0.05, 0.04)), 0.8f);
  b.setCamera(cam);
  const auto scene = b.build();
  const int size = 32;
  RenderSettings s;
  s.width = s.height = size;
  s.spp = 64;
  s.seed = 5;
  s.sampler = SamplerKind::Independent;
  const Film film = renderImage(*scene, s, 16, 0);
  const std::vector<float> variance = film.varianceOfMean();
  const Blob seen = greenBlob(film.mean(), size, &variance);
  const Blob predicted = greenBlob(predictedDirectImage(c, cam, size, rotationDeg), size);
  const dvec2 centre = project(cam, m, size, size);
  SCOPED_TRACE(std::string(probeMappingName(c.mapping)) + " rotation " + std::to_string(rotationDeg));
  ASSERT_GT(predicted.total, 0.0);
  ASSERT_GT(seen.total, 0.0) << "the marked texel is not in view";
  // Where the texel's centre projects: within a pixel of the blob's centroid
  // (a texel spans about 4 pixels, so any error in the mapping's conventions
  // moves the blob by several; the centroid itself is 0.03 px noisy).
  EXPECT_LT(glm::length(seen.centroid - centre), 1.0) << seen.centroid.x << ", " << seen.centroid.y << " vs texel centre "
                                                       << centre.x << ", " << centre.y;
  // The jittered coverage against the predicted one: 4.5 sigma (per axis;
  // the length of a 2D normal offset exceeds 4.5 sigma with p = 4e-5), plus
  // what the 16 x 16 sub-ray prediction can be off by (0.02 px, 1%).
  EXPECT_LT(glm::length(seen.centroid - predicted.centroid), 4.5 * seen.centroidSigma + 0.02)
      << seen.centroid.x << ", " << seen.centroid.y << " vs " << predicted.centroid.x << ", " << predicted.centroid.y
      << ", sigma " << seen.centroidSigma;
  // The texel covers the solid angle the mapping gives it (the size of the blob).
  EXPECT_NEAR(seen.total, predicted.total, 4.5 * seen.totalSigma + 0.01 * predicted.total)
      << "sigma " << seen.totalSigma;
}

TEST_P(ProbeMappingTest, MarkedTexelAppearsWhereTheFormulaSaysForCameraRays) {
  expectMarkedTexelSeenDirectly(GetParam(), 0.0f);
}

TEST_P(ProbeMappingTest, ProbeRotationAboutYMovesTheMarkedTexel) {
  const MappingCase& c = GetParam();
  expectMarkedTexelSeenDirectly(c, 90.0f);
  expectMarkedTexelSeenDirectly(c, -45.0f);
  // Right-handed about +Y: a quarter turn takes the probe's forward (-Z) to -X.
  const dvec3 forward = probeToWorld(dvec3(0, 0, -1), 90.0);
  EXPECT_LT(glm::length(forward - dvec3(-1, 0, 0)), 1e-12);
  // Texel centres, looked up in world space through the rotated probe.
  const Environment env = makeEnvironment(labelledProbe(c.width, c.height), c.mapping, 90.0f);
  const int texels[][2] = {{c.markX, c.markY}, {c.width / 2, c.height / 2}, {c.width / 4, c.height / 3}};
  for (const auto& t : texels) {
    const dvec3 p = contractDirection(c.mapping, dvec2((t[0] + 0.5) / c.width, (t[1] + 0.5) / c.height));
    const Color L = env.eval(vec3(probeToWorld(p, 90.0)));
    EXPECT_EQ(L, Color(float(t[0] + 1), float(t[1] + 1), 0.5f)) << "texel " << t[0] << ", " << t[1];
  }
}

// In a mirror the marked texel appears where the camera sees the mirror
// image of its direction: for the plane y = 0, direction (m.x, -m.y, m.z).
TEST_P(ProbeMappingTest, MarkedTexelReflectsAtTheMirrorPoint) {
  const MappingCase& c = GetParam();
  const dvec3 m = markedDirection(c, 0.0);
  ASSERT_GT(m.y, 0.1) << "the marked texel must be above the horizon";
  const dvec3 mirrored(m.x, -m.y, m.z);
  for (Strategy strategy : {Strategy::Mis, Strategy::Bsdf}) {
    SceneBuilder b;
    Material mirror;
    mirror.kdFactor = Color(0.0f);
    mirror.ksConstant = Color(1.0f);
    mirror.exponent = 1e4f;
    b.addQuad(vec3(-100, 0, 100), vec3(200, 0, 0), vec3(0, 0, -200), b.addMaterial(mirror));  // facing +Y
    b.setEnvironment(makeEnvironment(markedProbe(c.width, c.height, c.markX, c.markY), c.mapping, 0.0f));
    const Camera cam = lookAlong(vec3(0, 1, 0), glm::normalize(mirrored + dvec3(-0.04, 0.03, 0.05)), 0.8f);
    b.setCamera(cam);
    const auto scene = b.build();
    const int size = 32;
    RenderSettings s;
    s.width = s.height = size;
    s.spp = 64;
    s.seed = 6;
    s.sampler = SamplerKind::Independent;
    s.integrator.strategy = strategy;
    const Film film = renderImage(*scene, s, 16, 0);
    const Blob seen = greenBlob(film.mean(), size);
    const dvec2 expected = project(cam, mirrored, size, size);
    SCOPED_TRACE(std::string(probeMappingName(c.mapping)) + " " + strategyName(strategy));
    ASSERT_GT(seen.total, 0.0) << "no reflection in view";
    // Within a pixel (the texel spans about 4): the lobe, 0.6 degrees wide, blurs
    // the reflection symmetrically about the mirror direction.
    EXPECT_LT(glm::length(seen.centroid - expected), 1.0)
        << seen.centroid.x << ", " << seen.centroid.y << " vs mirror point " << expected.x << ", " << expected.y;
    // Seen directly the texel would be far from there (the camera looks down).
    EXPECT_GT(glm::length(project(cam, m, size, size) - expected), 8.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Mappings, ProbeMappingTest, ::testing::ValuesIn(mappings()),
                         [](const auto& info) { return std::string(probeMappingName(info.param.mapping)); });

}  // namespace
}  // namespace tessera
