// MIS compensation for light probes (Karlik et al. 2019; environment.h): the
// compensated table samples what it says (chi-square, 1e6 samples, latlong
// and angular), its pdf is 0 exactly where luminance <= the mean, a uniform
// probe falls back to the full table, the light strategy never sees it, a
// furnace stays exact with it, MIS with and without it converges to the same
// image, and the wave loop keeps the bits of the one-path loop with it on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "render/environment.h"
#include "render/path_wave.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "one_path_reference.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr EnvironmentTable kFull = EnvironmentTable::Full;
constexpr EnvironmentTable kCompensated = EnvironmentTable::Compensated;

// A sky of uneven luminance (0.2 to 1, by a hash) with a small sun `sun`
// times brighter on a 2 x 2 block of texels: some sky lies above the mean,
// most below it, so the compensated table has both zeros and a spread.
FloatImage sunAndSky(int width, int height, float sun) {
  FloatImage img;
  img.width = width;
  img.height = height;
  img.channels = 3;
  img.pixels.resize(size_t(width) * height * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const uint32_t h = uint32_t(x * 73856093u) ^ uint32_t(y * 19349663u) ^ 0x5bd1e995u;
      float v = 0.2f + 0.8f * float((h >> 8) % 1000u) / 1000.0f;
      if (x >= width / 3 && x < width / 3 + 2 && y >= height / 3 && y < height / 3 + 2) v *= sun;
      const Color c = v * Color(1.0f, 0.9f, 0.7f);
      for (int k = 0; k < 3; ++k) img.pixels[(size_t(y) * width + x) * 3 + size_t(k)] = c[k];
    }
  return img;
}

Environment compensatedEnvironment(const FloatImage& img, ProbeMapping mapping, bool on = true,
                                   float rotationDeg = 0.0f) {
  EnvironmentOptions o;
  o.mapping = mapping;
  o.rotationDeg = rotationDeg;
  o.misCompensation = on;
  return Environment(img, o, "test probe");
}

// The centre of texel (x, y) as a direction in the probe's frame: latlong phi = (s - 1/2) 2 pi, theta = t pi; angular radius pi rho
// from forward -Z. nullopt outside the angular disk.
std::optional<vec3> texelCentre(ProbeMapping m, int x, int y, int width, int height) {
  const double s = (x + 0.5) / width, t = (y + 0.5) / height;
  if (m == ProbeMapping::LatLong) {
    const double phi = (s - 0.5) * 2.0 * M_PI, theta = t * M_PI;
    return vec3(float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)),
                float(-std::sin(theta) * std::cos(phi)));
  }
  const double u = 2.0 * s - 1.0, v = 1.0 - 2.0 * t, r = std::hypot(u, v);
  if (r >= 0.98) return std::nullopt;  // the rim: the back direction, where the map is singular
  if (r == 0.0) return vec3(0, 0, -1);
  const double a = M_PI * r;
  return vec3(float(std::sin(a) * u / r), float(std::sin(a) * v / r), float(-std::cos(a)));
}

struct TableCase {
  const char* name;
  ProbeMapping mapping;
  int width, height;
  float rotationDeg;
};
void PrintTo(const TableCase& c, std::ostream* os) { *os << c.name; }

const TableCase kTables[] = {
    {"LatLong32x16", ProbeMapping::LatLong, 32, 16, 0.0f},
    {"LatLong32x16Rotated37", ProbeMapping::LatLong, 32, 16, 37.0f},
    {"Angular24x24", ProbeMapping::Angular, 24, 24, 0.0f},
};

class CompensatedTable : public ::testing::TestWithParam<TableCase> {};
class CompensatedTableChi2 : public ::testing::TestWithParam<TableCase> {};

// Latlong only: the angular map's directions come from the same code for
// both tables (chi-square-tested in environment_sampling_test.cpp, in image
// space, where its singular rim can be left out); what compensation changes
// is the table. The cells are the texels split 2 x 2 in (phi, cos theta),
// written out here in double: the pdf is constant on each, so its expected
// count is n pdf(centre) x the cell's exact solid angle, with no quadrature.
TEST_P(CompensatedTableChi2, SamplesFollowItsPdfOverTheSphere) {
  const TableCase& c = GetParam();
  const Environment env = compensatedEnvironment(sunAndSky(c.width, c.height, 5.0f), c.mapping, true, c.rotationDeg);
  ASSERT_TRUE(env.hasCompensatedTable());
  constexpr int kSub = 2;
  const int nx = c.width * kSub, ny = c.height * kSub;
  const double rot = double(c.rotationDeg) * M_PI / 180.0, cr = std::cos(rot), sr = std::sin(rot);
  // Cell of a world direction: into the probe frame (undo the rotation about
  // +Y), then (s, t). A direction within float rounding of a texel edge may
  // fall on either side: left out (about 1e-4 of the samples, from cells
  // that have ~500 each, far below their noise).
  const auto cellOf = [&](const vec3& w) -> std::optional<size_t> {
    const glm::dvec3 d(cr * w.x - sr * w.z, w.y, sr * w.x + cr * w.z);
    const double sCoord = 0.5 + std::atan2(d.x, -d.z) / (2.0 * M_PI);
    const double tCoord = std::atan2(std::hypot(d.x, d.z), d.y) / M_PI;
    const double tx = sCoord * c.width, ty = tCoord * c.height;
    if (std::min(std::abs(tx - std::round(tx)), std::abs(ty - std::round(ty))) < 1e-4) return std::nullopt;
    const int x = std::clamp(int(sCoord * nx), 0, nx - 1), y = std::clamp(int(tCoord * ny), 0, ny - 1);
    return size_t(y) * nx + x;
  };
  const auto direction = [&](double sCoord, double tCoord) {
    const double phi = (sCoord - 0.5) * 2.0 * M_PI, theta = tCoord * M_PI;
    const glm::dvec3 p(std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi));
    return vec3(float(cr * p.x + sr * p.z), float(p.y), float(-sr * p.x + cr * p.z));
  };
  constexpr int kSamples = 1000000;
  std::vector<double> observed(size_t(nx) * ny, 0.0), expected(observed.size(), 0.0);
  stats::Rng rng(0xc0de + uint64_t(c.rotationDeg));
  int onEdges = 0;
  for (int i = 0; i < kSamples; ++i) {
    const std::optional<EnvironmentSample> s = env.sample(rng.uniform2(), kCompensated);
    ASSERT_TRUE(s.has_value()) << "a latlong sample never fails";
    if (const std::optional<size_t> cell = cellOf(s->direction)) {
      observed[*cell] += 1.0;
    } else {
      ++onEdges;
    }
  }
  EXPECT_LT(onEdges, kSamples / 1000);
  double total = 0.0;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const double solidAngle =
          2.0 * M_PI / nx * (std::cos(M_PI * y / ny) - std::cos(M_PI * (y + 1) / ny));
      const double pdf = env.pdf(direction((x + 0.5) / nx, (y + 0.5) / ny), kCompensated);
      expected[size_t(y) * nx + x] = (kSamples - onEdges) * pdf * solidAngle;
      total += pdf * solidAngle;
    }
  EXPECT_NEAR(total, 1.0, 1e-5) << "the pdf integrates to one";
  const auto r = stats::chi2Test(observed, expected, stats::sidakAlpha(0.01, 2));
  EXPECT_TRUE(r.passed) << c.name << "\n" << r.report;
}

INSTANTIATE_TEST_SUITE_P(Probes, CompensatedTableChi2, ::testing::Values(kTables[0], kTables[1]),
                         [](const auto& info) { return std::string(info.param.name); });

TEST_P(CompensatedTable, PdfIsZeroExactlyWhereLuminanceIsAtMostTheMean) {
  const TableCase& c = GetParam();
  const double rot = double(c.rotationDeg) * M_PI / 180.0, cr = std::cos(rot), sr = std::sin(rot);
  const Environment env = compensatedEnvironment(sunAndSky(c.width, c.height, 5.0f), c.mapping);
  ASSERT_TRUE(env.hasCompensatedTable());
  const double mean = env.compensationMean();
  int below = 0, above = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      std::optional<vec3> d = texelCentre(c.mapping, x, y, c.width, c.height);
      if (!d) continue;
      d = vec3(float(cr * d->x + sr * d->z), d->y, float(-sr * d->x + cr * d->z));  // the probe's rotation about +Y
      const Environment::Lookup full = env.lookup(*d, kFull), comp = env.lookup(*d, kCompensated);
      ASSERT_EQ(full.radiance, comp.radiance);
      const double lum = double(luminance(full.radiance));
      if (lum <= mean) {
        ++below;
        EXPECT_EQ(comp.pdf, 0.0f) << "texel (" << x << ", " << y << ") luminance " << lum << " <= mean " << mean;
      } else {
        ++above;
        EXPECT_GT(comp.pdf, 0.0f) << "texel (" << x << ", " << y << ") luminance " << lum << " > mean " << mean;
      }
      EXPECT_GT(full.pdf, 0.0f);  // the full table reaches every lit texel
    }
  // The probe is made to have both kinds in plenty.
  EXPECT_GT(below, 20);
  EXPECT_GT(above, 20);
}

TEST_P(CompensatedTable, SampleCarriesThePdfOfItsTable) {
  const TableCase& c = GetParam();
  const Environment env = compensatedEnvironment(sunAndSky(c.width, c.height, 5.0f), c.mapping, true, c.rotationDeg);
  stats::Rng rng(0x5a);
  for (int i = 0; i < 20000; ++i) {
    const vec2 u = rng.uniform2();
    const std::optional<EnvironmentSample> s = env.sample(u, kCompensated);
    if (!s) continue;
    const Environment::Lookup l = env.lookup(s->direction, kCompensated);
    // A direction within rounding of a texel edge may look up the neighbour:
    // only a neighbour of the same radiance is let off.
    if (!(l.radiance == s->radiance)) continue;
    ASSERT_GT(l.pdf, 0.0f);
    ASSERT_NEAR(s->pdf, l.pdf, 1e-3f * s->pdf);
  }
}

INSTANTIATE_TEST_SUITE_P(Probes, CompensatedTable, ::testing::ValuesIn(kTables),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(MisCompensation, OffBuildsNothing) {
  const FloatImage img = sunAndSky(32, 16, 5.0f);
  const Environment off = compensatedEnvironment(img, ProbeMapping::LatLong, false);
  const Environment on = compensatedEnvironment(img, ProbeMapping::LatLong, true);
  EXPECT_FALSE(off.hasCompensatedTable());
  EXPECT_TRUE(on.hasCompensatedTable());
  EXPECT_LT(off.memoryBytes(), on.memoryBytes());
  // Off, a request for the compensated table is the full one, bit for bit.
  stats::Rng rng(0x0ff);
  for (int i = 0; i < 1000; ++i) {
    const vec2 u = rng.uniform2();
    const auto a = off.sample(u, kFull), b = off.sample(u, kCompensated);
    ASSERT_EQ(a.has_value(), b.has_value());
    if (a) {
      ASSERT_EQ(std::memcmp(&*a, &*b, sizeof(EnvironmentSample)), 0);
    }
  }
  // The compensated integral is the excess over the mean, less than the whole.
  EXPECT_GT(on.integratedLuminance(kCompensated), 0.0f);
  EXPECT_LT(on.integratedLuminance(kCompensated), on.integratedLuminance(kFull));
  EXPECT_EQ(on.integratedLuminance(kFull), off.integratedLuminance(kFull));
}

// Nothing stands above the mean of a uniform probe: the compensated table is
// empty (pdf 0 everywhere, never sampled), so that under MIS BRDF sampling
// alone lights the scene; the full table is untouched.
TEST(MisCompensation, UniformProbeLeavesTheLightTechniqueNothing) {
  FloatImage ones;
  ones.channels = 3;
  for (ProbeMapping m : {ProbeMapping::LatLong, ProbeMapping::Angular}) {
    ones.width = 8;
    ones.height = m == ProbeMapping::LatLong ? 4 : 8;
    ones.pixels.assign(size_t(ones.width) * ones.height * 3, 0.7f);
    const Environment env = compensatedEnvironment(ones, m, true, 20.0f);
    EXPECT_FALSE(env.hasCompensatedTable()) << "nothing stands above the mean of a uniform probe";
    EXPECT_TRUE(env.compensatedTableIsEmpty());
    EXPECT_EQ(env.integratedLuminance(kCompensated), 0.0f);
    EXPECT_GT(env.integratedLuminance(kFull), 0.0f);
    stats::Rng rng(0x1f);
    int fullSamples = 0;
    for (int i = 0; i < 2000; ++i) {
      const vec3 w = rng.direction();
      ASSERT_EQ(env.pdf(w, kCompensated), 0.0f);
      ASSERT_FALSE(env.sample(rng.uniform2(), kCompensated));
      if (env.sample(rng.uniform2(), kFull)) ++fullSamples;
    }
    EXPECT_GT(fullSamples, 1000);
  }
  // A constant environment, too; and without the option nothing is empty.
  EnvironmentOptions o;
  o.misCompensation = true;
  ones.width = 2;
  ones.height = 1;
  ones.pixels.assign(6, 1.0f);
  EXPECT_TRUE(Environment(ones, o, "two texels").compensatedTableIsEmpty());
  EXPECT_FALSE(Environment(ones, {}, "two texels").compensatedTableIsEmpty());
}

// ---------------------------------------------------------------------------
// Renders.

struct RegionMean {
  double mean[3] = {0, 0, 0}, variance[3] = {0, 0, 0};
};

// Mean over the pixels of [x0, x1) x [y0, y1) and the variance of that mean.
RegionMean regionMean(const Film& film, int x0, int y0, int x1, int y1) {
  RegionMean r;
  size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x, ++n) {
      const size_t p = size_t(y) * film.width() + x;
      const double count = film.counts()[p];
      for (int k = 0; k < 3; ++k) {
        const double m = film.sums()[p * 3 + k] / count;
        r.mean[k] += m;
        r.variance[k] += std::max(0.0, (film.sumSquares()[p * 3 + k] - count * m * m) / (count - 1.0)) / count;
      }
    }
  for (int k = 0; k < 3; ++k) {
    r.mean[k] /= double(n);
    r.variance[k] /= double(n) * double(n);
  }
  return r;
}

RenderSettings settingsFor(Strategy strategy, int size, uint32_t spp, uint64_t seed) {
  RenderSettings s;
  s.width = s.height = size;
  s.spp = spp;
  s.seed = seed;
  s.sampler = SamplerKind::Independent;
  s.integrator.strategy = strategy;
  return s;
}

Material diffuse(const Color& kd) {
  Material m;
  m.kdFactor = kd;
  m.ksConstant = Color(0.0f);
  return m;
}

Material glossy() {
  Material m;
  m.kdFactor = Color(0.1f);
  m.ksConstant = Color(0.8f);
  m.exponent = 100.0f;
  return m;
}

// A large diffuse plate of albedo `albedo` facing +Y, filling a view from above.
std::unique_ptr<Scene> plateUnder(Environment env, float albedo) {
  SceneBuilder b;
  b.addQuad(vec3(-50, 0, 50), vec3(100, 0, 0), vec3(0, 0, -100), b.addMaterial(diffuse(Color(albedo))));
  b.setEnvironment(std::move(env));
  b.setCamera(Camera::lookAt(vec3(0, 2, 0), vec3(0, 0, 0), vec3(0, 0, -1), 0.6f));
  return b.build();
}

// A plate that sees only the upper hemisphere reflects albedo x its (uniform)
// radiance there, whatever lies below the horizon.
void expectPlateRenders(const Scene& scene, Strategy strategy, double expected, const std::string& what) {
  const Film film = renderImage(scene, settingsFor(strategy, 16, 64, 99), 16, 0);
  ASSERT_EQ(film.nonFinite(), 0u);
  const RegionMean r = regionMean(film, 0, 0, 16, 16);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(r.mean[k], expected, 4.5 * std::sqrt(r.variance[k]) + 1e-5 * expected)
        << what << " " << strategyName(strategy) << " channel " << k;
}

TEST(MisCompensationFurnace, UniformSkyStaysExact) {
  FloatImage ones;
  ones.width = 8;
  ones.height = 4;
  ones.channels = 3;
  ones.pixels.assign(8 * 4 * 3, 1.0f);
  const auto scene = plateUnder(compensatedEnvironment(ones, ProbeMapping::LatLong), 0.8f);
  for (Strategy s : {Strategy::Mis, Strategy::Light, Strategy::Bsdf}) expectPlateRenders(*scene, s, 0.8, "uniform sky");
}

TEST(MisCompensationFurnace, SkyBelowTheMeanIsLeftToBrdfSamplingAndStaysExact) {
  // Radiance 1 above the horizon, 3 below: the mean is 2, so the
  // compensated pdf is 0 over the whole sky the plate sees. MIS light
  // samples all go below the horizon (wasted), and BRDF sampling, with
  // weight 1 there, must carry the answer alone: 0.8 x 1.
  FloatImage img;
  img.width = 16;
  img.height = 8;
  img.channels = 3;
  img.pixels.resize(16 * 8 * 3);
  for (int y = 0; y < 8; ++y)
    for (int i = 0; i < 16 * 3; ++i) img.pixels[size_t(y) * 48 + i] = y < 4 ? 1.0f : 3.0f;
  Environment env = compensatedEnvironment(img, ProbeMapping::LatLong);
  ASSERT_TRUE(env.hasCompensatedTable());
  EXPECT_EQ(env.pdf(vec3(0, 1, 0), kCompensated), 0.0f);
  EXPECT_GT(env.pdf(vec3(0, 1, 0), kFull), 0.0f);
  const auto scene = plateUnder(std::move(env), 0.8f);
  for (Strategy s : {Strategy::Mis, Strategy::Light, Strategy::Bsdf}) expectPlateRenders(*scene, s, 0.8, "ground 3x sky");
}

// A diffuse and a glossy plate, side by side, tilted towards the camera,
// under a sky with a sun the glossy plate reflects towards it.
std::unique_ptr<Scene> sunSkyPlates(bool compensation) {
  SceneBuilder b;
  b.addQuad(vec3(-1.05f, 0, 0.5f), vec3(1, 0, 0), vec3(0, 0.5f, -1), b.addMaterial(diffuse(Color(0.8f, 0.5f, 0.3f))));
  b.addQuad(vec3(0.05f, 0, 0.5f), vec3(1, 0, 0), vec3(0, 0.5f, -1), b.addMaterial(glossy()));
  FloatImage sky = sunAndSky(64, 32, 400.0f);
  b.setEnvironment(compensatedEnvironment(sky, ProbeMapping::LatLong, compensation, 200.0f));
  b.setCamera(Camera::lookAt(vec3(0, 1.2f, 1.6f), vec3(0, 0.2f, 0), vec3(0, 1, 0), 0.9f));
  return b.build();
}

TEST(MisCompensationRender, AgreesWithMisWithoutItAndWithLightSampling) {
  const auto plain = sunSkyPlates(false), compensated = sunSkyPlates(true);
  ASSERT_TRUE(compensated->environment->hasCompensatedTable());
  constexpr int kSize = 32;
  const Film a = renderImage(*plain, settingsFor(Strategy::Mis, kSize, 256, 11), 16, 0);
  const Film b = renderImage(*compensated, settingsFor(Strategy::Mis, kSize, 256, 12), 16, 0);
  const Film c = renderImage(*compensated, settingsFor(Strategy::Light, kSize, 256, 13), 16, 0);
  for (const Film* f : {&a, &b, &c}) ASSERT_EQ(f->nonFinite(), 0u);
  // Left half: the diffuse plate, right half: the glossy one, and the whole.
  struct Region {
    const char* name;
    int x0, x1;
  };
  const Region regions[] = {{"diffuse half", 0, kSize / 2}, {"glossy half", kSize / 2, kSize}, {"whole", 0, kSize}};
  // 3 regions x 3 channels x 2 pairs: |z| < 4.5 each (p = 7e-6), 1.2e-4 together.
  for (const Region& reg : regions) {
    const RegionMean ra = regionMean(a, reg.x0, 0, reg.x1, kSize), rb = regionMean(b, reg.x0, 0, reg.x1, kSize),
                     rc = regionMean(c, reg.x0, 0, reg.x1, kSize);
    for (int k = 0; k < 3; ++k) {
      const double z1 = stats::zScore(rb.mean[k], rb.variance[k], ra.mean[k], ra.variance[k]);
      const double z2 = stats::zScore(rb.mean[k], rb.variance[k], rc.mean[k], rc.variance[k]);
      EXPECT_LT(std::abs(z1), 4.5) << reg.name << " channel " << k << ": mis+comp " << rb.mean[k] << " mis "
                                   << ra.mean[k];
      EXPECT_LT(std::abs(z2), 4.5) << reg.name << " channel " << k << ": mis+comp " << rb.mean[k] << " light "
                                   << rc.mean[k];
    }
  }
}

TEST(MisCompensationRender, OtherStrategiesNeverSeeTheCompensatedTable) {
  // The light strategy has no other technique: a table with zeros under lit
  // sky would be biased, so it must sample the full one, bit for bit.
  const auto plain = sunSkyPlates(false), compensated = sunSkyPlates(true);
  for (Strategy s : {Strategy::Light, Strategy::Bsdf}) {
    const RenderSettings settings = settingsFor(s, 16, 8, 5);
    const Film a = renderImage(*plain, settings, 16, 0), b = renderImage(*compensated, settings, 16, 0);
    EXPECT_EQ(std::memcmp(a.sums().data(), b.sums().data(), a.sums().size() * sizeof(double)), 0) << strategyName(s);
  }
}

TEST(MisCompensationLights, SelectionFollowsTheCompensatedIntegral) {
  // An area light beside the sky: under MIS the environment's share is its
  // excess over the mean; light sampling alone keeps its whole integral.
  SceneBuilder b;
  Material light;
  light.kdFactor = Color(0.0f);
  light.emission = Color(4.0f);
  b.addQuad(vec3(-0.5f, 2, -0.5f), vec3(1, 0, 0), vec3(0, 0, 1), b.addMaterial(light));
  b.addQuad(vec3(-2, 0, 2), vec3(4, 0, 0), vec3(0, 0, -4), b.addMaterial(diffuse(Color(0.5f))));
  b.setEnvironment(compensatedEnvironment(sunAndSky(32, 16, 5.0f), ProbeMapping::LatLong));
  const auto scene = b.build();
  const LightSet& lights = scene->lights();
  const Environment& env = *scene->environment;
  const float pFull = lights.selectionProbabilityOfEnvironment(kFull);
  const float pComp = lights.selectionProbabilityOfEnvironment(kCompensated);
  EXPECT_LT(pComp, pFull);
  // Odds against the (unchanged) area light scale with the integral.
  const double ratio = (pComp / (1.0 - pComp)) / (pFull / (1.0 - pFull));
  EXPECT_NEAR(ratio, env.integratedLuminance(kCompensated) / env.integratedLuminance(kFull), 1e-5 * ratio);
  // Every sample's pdf is the one the pdf functions give for its table.
  stats::Rng rng(0x11);
  int environmentSamples = 0;
  for (int i = 0; i < 5000; ++i) {
    const vec3 x(0.1f, 0.01f, -0.2f);
    const auto s = lights.sample(*scene, x, rng.uniform(), rng.uniform2(), kCompensated);
    if (!s) continue;
    if (std::isinf(s->distance)) {
      ++environmentSamples;
      ASSERT_NEAR(s->pdf, lights.pdfEnvironment(*scene, env.pdf(s->wi, kCompensated), kCompensated), 1e-3f * s->pdf);
    } else {
      // Either triangle of the quad: both have the same area and emission, so the same pdf.
      ASSERT_NEAR(s->pdf, lights.pdfTriangle(*scene, 0, x, s->point, s->normal, kCompensated), 1e-4f * s->pdf);
    }
  }
  EXPECT_GT(environmentSamples, 100);
}

// The white furnace (a sphere of albedo 0.8 in a uniform probe): with the
// empty compensated table MIS never samples the environment, so it is BRDF
// sampling exactly, the zero-variance estimator here, bit for bit, and traces
// no shadow rays.
TEST(MisCompensation, FurnaceUnderMisWithCompensationIsBrdfSampling) {
  FloatImage white;
  white.channels = 3;
  white.width = 16;
  white.height = 8;
  white.pixels.assign(size_t(white.width) * white.height * 3, 1.0f);
  auto sceneWith = [&](bool compensation) {
    SceneBuilder b;
    b.addSphere(vec3(0.0f), 1.0f, b.addMaterial(diffuse(Color(0.8f))));
    EnvironmentOptions o;
    o.misCompensation = compensation;
    b.setEnvironment(Environment(white, o, "white"));
    return b.build();
  };
  const auto compensated = sceneWith(true), plain = sceneWith(false);
  RenderSettings r;
  r.width = r.height = 16;
  r.spp = 16;
  r.camera = CameraOverride{vec3(0, 0, 3), vec3(0.0f), vec3(0, 1, 0), 40.0f};
  r.integrator.strategy = Strategy::Mis;
  PathCounters misRays, bsdfRays;
  const Film mis = renderImage(*compensated, r, 8, 1, {}, &misRays);
  r.integrator.strategy = Strategy::Bsdf;
  const Film bsdf = renderImage(*plain, r, 8, 1, {}, &bsdfRays);
  EXPECT_EQ(mis.sums(), bsdf.sums());
  EXPECT_EQ(misRays.rays.occluded, 0u);
  EXPECT_EQ(misRays.rays.intersect, bsdfRays.rays.intersect);
  // Without compensation MIS samples the probe, and is not BRDF sampling.
  r.integrator.strategy = Strategy::Mis;
  EXPECT_NE(renderImage(*plain, r, 8, 1).sums(), bsdf.sums());
}

// ---------------------------------------------------------------------------
// The wave loop with the option on: the bits of pathRadiance, one path at a time.

TEST(MisCompensationPathWave, TileSumsAreTheBitsOfOnePathAtATime) {
  SceneBuilder b;
  b.addQuad(vec3(-1, 0, 1), vec3(2, 0, 0), vec3(0, 0, -2), b.addMaterial(diffuse(Color(0.7f))));
  b.addQuad(vec3(-1, 0, -1), vec3(2, 0, 0), vec3(0, 2, 0), b.addMaterial(glossy()));
  Material light;
  light.kdFactor = Color(0.0f);
  light.emission = Color(6.0f, 5.0f, 4.0f);
  b.addQuad(vec3(-0.3f, 1.9f, -0.3f), vec3(0.6f, 0, 0), vec3(0, 0, 0.6f), b.addMaterial(light));
  b.addSphere(vec3(0.3f, 0.4f, -0.2f), 0.4f, b.addMaterial(glossy()), 12);
  b.setEnvironment(compensatedEnvironment(sunAndSky(16, 8, 50.0f), ProbeMapping::LatLong, true, 30.0f));
  Camera cam;
  cam.position = vec3(0, 1, 3.5f);
  cam.yfov = 0.9f;
  b.setCamera(cam);
  const auto scene = b.build();
  ASSERT_TRUE(scene->environment->hasCompensatedTable());

  for (Strategy strategy : {Strategy::Mis, Strategy::Light}) {
    RenderSettings s;
    s.width = 29;
    s.height = 19;
    s.seed = 3;
    s.integrator.strategy = strategy;
    s.integrator.rrStartDepth = 1;
    const Camera camera = cameraFor(*scene, s);
    const TileRect rect{2, 1, 27, 18};
    const SampleRange samples{0, 6};
    const TileResult wave = renderTile(*scene, camera, s, rect, samples);

    const TileResult alone = onePathAtATime(*scene, camera, s, rect, samples);
    ASSERT_EQ(wave.sum.size(), alone.sum.size());
    EXPECT_EQ(std::memcmp(wave.sum.data(), alone.sum.data(), alone.sum.size() * sizeof(double)), 0) << strategyName(strategy);
    EXPECT_EQ(wave.counters.rays.occluded, alone.counters.rays.occluded) << strategyName(strategy);
    EXPECT_GT(alone.counters.rays.occluded, 0u);
  }
}

}  // namespace
}  // namespace tessera
