// MIS sample allocation (technique_allocation.h): a light sample with
// probability q at each vertex, the balance heuristic counting it as q
// samples. Checked here:
//  - every fixed q is unbiased (q = 0 too, without delta lights), against
//    q = 1, within 4.5 standard errors per quadrant and channel;
//  - the wave and the one-path loop give the same bits and the same pilot
//    records at every q;
//  - the pilot's prediction of each q's variance matches the variance
//    measured by rendering at that q (direct light only, where the estimate
//    has no approximation), within 6% (measured: 0.994 to 1.001 for q = 0,
//    1/4, 1/2; TESSERA_ALLOCATION_VERBOSE=1 prints the ratios);
//  - the chooser keeps q = 1 unless another q is clearly better per cost,
//    never picks 0 with delta lights;
//  - adaptive renders are bit-identical for any thread count and any tile
//    size that is a multiple of the block, trace fewer shadow rays where
//    BRDF sampling does well, and are unbiased (also stability_test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "render/path_wave.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "render/technique_allocation.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSize = 16;

Material diffuse(const Color& kd) {
  Material m;
  m.kdFactor = kd;
  m.ksConstant = Color(0.0f);
  return m;
}

Material glossy(float exponent) {
  Material m;
  m.kdFactor = Color(0.05f);
  m.ksConstant = Color(0.7f);
  m.exponent = exponent;
  return m;
}

// A diffuse floor, a glossy plate and a glossy wall under a large area light,
// with a dim uniform sky; optionally a point light too.
std::unique_ptr<Scene> panelRoom(bool pointLight, bool sky = true) {
  SceneBuilder b;
  b.addQuad(vec3(-2, 0, 2), vec3(4, 0, 0), vec3(0, 0, -4), b.addMaterial(diffuse(Color(0.6f))));
  b.addQuad(vec3(-0.8f, 0.01f, 0.8f), vec3(1.6f, 0, 0), vec3(0, 0, -1.6f), b.addMaterial(glossy(60.0f)));
  b.addQuad(vec3(-2, 0, -1.5f), vec3(4, 0, 0), vec3(0, 2, 0), b.addMaterial(glossy(400.0f)));
  Material panel;
  panel.kdFactor = Color(0.0f);
  panel.emission = Color(3.0f, 2.8f, 2.5f);
  b.addQuad(vec3(-1.5f, 1.5f, -1.5f), vec3(3, 0, 0), vec3(0, 0, 3), b.addMaterial(panel));  // facing down
  if (pointLight) {
    PunctualLight p;
    p.type = PunctualType::Point;
    p.position = vec3(0.7f, 0.8f, 0.6f);
    p.intensity = Color(0.8f);
    b.addPunctualLight(p);
  }
  if (sky) {
    FloatImage img;
    img.channels = 3;
    img.width = 16;
    img.height = 8;
    img.pixels.assign(size_t(img.width) * img.height * 3, 0.2f);
    b.setEnvironment(Environment(img, {}, "sky"));
  }
  b.setCamera(Camera::lookAt(vec3(0, 1.2f, 2.5f), vec3(0, 0.3f, -0.5f), vec3(0, 1, 0), 0.9f));
  return b.build();
}

// An overcast sky made of one emitter: a 40 m panel 1.2 m above glossy
// plates, the case where BRDF sampling alone beats MIS per unit of cost.
std::unique_ptr<Scene> overcast() {
  SceneBuilder b;
  b.addQuad(vec3(-3, 0, 3), vec3(6, 0, 0), vec3(0, 0, -6), b.addMaterial(glossy(30.0f)));
  b.addQuad(vec3(-1, 0.01f, 1), vec3(2, 0, 0), vec3(0, 0, -2), b.addMaterial(glossy(200.0f)));
  Material panel;
  panel.kdFactor = Color(0.0f);
  panel.emission = Color(2.0f);
  b.addQuad(vec3(-20, 1.2f, -20), vec3(40, 0, 0), vec3(0, 0, 40), b.addMaterial(panel));  // facing down
  b.setCamera(Camera::lookAt(vec3(0, 1.0f, 3.0f), vec3(0, 0, 0), vec3(0, 1, 0), 0.8f));
  return b.build();
}

struct Image {
  std::vector<double> mean, var;  // per pixel and channel; var of the mean
};

// Every pixel at a fixed q, independent samples, one path at a time.
Image renderAt(const Scene& scene, const IntegratorSettings& integrator, float q, uint32_t spp, uint64_t seed) {
  const Camera camera = scene.cameraFor(kSize, kSize);
  const ImagePlane plane = camera.imagePlane(kSize, kSize);
  Image im;
  im.mean.assign(kSize * kSize * 3, 0.0);
  im.var.assign(im.mean.size(), 0.0);
  PathCounters counters;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const PixelSampler pixel(SamplerKind::Independent, seed, uint32_t(y * kSize + x));
      double sum[3] = {0, 0, 0}, squares[3] = {0, 0, 0};
      for (uint32_t i = 0; i < spp; ++i) {
        Sampler sampler(pixel, i);
        const vec2 jitter = sampler.get2D();
        const Color L = pathRadiance(scene, integrator, plane.ray(float(x) + jitter.x, float(y) + jitter.y), sampler,
                                     counters, q);
        for (int k = 0; k < 3; ++k) {
          sum[k] += L[k];
          squares[k] += double(L[k]) * L[k];
        }
      }
      for (int k = 0; k < 3; ++k) {
        const size_t o = size_t(y * kSize + x) * 3 + size_t(k);
        im.mean[o] = sum[k] / spp;
        im.var[o] = std::max(0.0, squares[k] / spp - im.mean[o] * im.mean[o]) / (spp - 1);
      }
    }
  return im;
}

void expectSameMeans(const Image& a, const Image& ref, const std::string& what) {
  const int h = kSize / 2;
  for (int qy = 0; qy < 2; ++qy)
    for (int qx = 0; qx < 2; ++qx)
      for (int k = 0; k < 3; ++k) {
        double m = 0, v = 0, mr = 0, vr = 0;
        for (int y = qy * h; y < (qy + 1) * h; ++y)
          for (int x = qx * h; x < (qx + 1) * h; ++x) {
            const size_t o = size_t(y * kSize + x) * 3 + size_t(k);
            m += a.mean[o];
            v += a.var[o];
            mr += ref.mean[o];
            vr += ref.var[o];
          }
        const double z = stats::zScore(m, v, mr, vr);
        EXPECT_LT(std::abs(z), 4.5) << what << ": quadrant " << qx << "," << qy << " channel " << k << ": " << m
                                    << " vs " << mr << " (z = " << z << ")";
      }
}

IntegratorSettings misSettings() {
  IntegratorSettings s;
  s.strategy = Strategy::Mis;
  s.rrStartDepth = 1;  // roulette in the MIS weights at once
  return s;
}

TEST(TechniqueAllocation, EveryFixedRateIsUnbiased) {
  for (bool point : {false, true}) {
    const auto scene = panelRoom(point);
    const IntegratorSettings s = misSettings();
    const Image ref = renderAt(*scene, s, 1.0f, 512, 1);
    for (float q : {0.0f, 0.25f, 0.5f}) {
      if (point && q == 0.0f) continue;  // BRDF sampling cannot find a point light
      expectSameMeans(renderAt(*scene, s, q, 512, 2), ref,
                      std::string(point ? "with a point light" : "area light and sky") + ", q = " + std::to_string(q));
    }
    // The power heuristic counts the light technique as q samples too.
    IntegratorSettings power = s;
    power.heuristic = MisHeuristic::Power;
    expectSameMeans(renderAt(*scene, power, 0.5f, 512, 3), ref, "power heuristic, q = 0.5");
  }
}

// Without delta lights, q = 0 is BRDF sampling: the same bits.
TEST(TechniqueAllocation, RateZeroIsBrdfSampling) {
  const auto scene = panelRoom(false);
  IntegratorSettings bsdf = misSettings();
  bsdf.strategy = Strategy::Bsdf;
  const Image a = renderAt(*scene, misSettings(), 0.0f, 16, 5), b = renderAt(*scene, bsdf, 1.0f, 16, 5);
  EXPECT_EQ(a.mean, b.mean);
}

TEST(TechniqueAllocation, WaveAndOnePathGiveTheSameBitsAndRecords) {
  const auto scene = panelRoom(true);
  const IntegratorSettings s = misSettings();
  const Camera camera = scene->cameraFor(kSize, kSize);
  const ImagePlane plane = camera.imagePlane(kSize, kSize);
  for (float q : {0.25f, 1.0f}) {
    const size_t n = kSize * kSize;
    std::vector<PixelSampler> pixels;
    pixels.reserve(n);
    std::vector<Sampler> samplers;
    std::vector<PathState> paths;
    std::vector<TechniqueRecord> waveRecords(n), aloneRecords(n);
    std::vector<Color> alone;
    PathCounters counters;
    for (size_t i = 0; i < n; ++i) {
      pixels.emplace_back(SamplerKind::Sobol, 9, uint32_t(i));
      Sampler one(pixels[i], 3);
      const vec2 jitter = one.get2D();
      const Ray ray = plane.ray(float(i % kSize) + jitter.x, float(i / kSize) + jitter.y);
      alone.push_back(pathRadiance(*scene, s, ray, one, counters, q, &aloneRecords[i]));
      samplers.emplace_back(pixels[i], 3);
      samplers.back().get2D();
      paths.emplace_back(ray);
      paths.back().lightSampleProbability = q;
      paths.back().record = &waveRecords[i];
    }
    traceWave(*scene, s, paths.data(), samplers.data(), n, counters);
    int recorded = 0;
    for (size_t i = 0; i < n; ++i) {
      ASSERT_EQ(std::memcmp(&paths[i].radiance, &alone[i], sizeof(Color)), 0) << "q " << q << " path " << i;
      ASSERT_EQ(waveRecords[i].moment, aloneRecords[i].moment) << "q " << q << " path " << i;
      ASSERT_EQ(waveRecords[i].shadowRays, aloneRecords[i].shadowRays);
      ASSERT_EQ(waveRecords[i].extensions, aloneRecords[i].extensions);
      if (aloneRecords[i].moment[3] > 0.0) ++recorded;
    }
    EXPECT_GT(recorded, int(n / 2));
  }
}

// The sum over the pixels of the variance of one sample's luminance at q,
// and, given a record, what the pilot's records say for every q.
double luminanceVariance(const Scene& scene, const IntegratorSettings& s, float q, uint32_t spp, uint64_t seed,
                         std::array<double, kAllocationCandidates>* moments = nullptr) {
  const Camera camera = scene.cameraFor(kSize, kSize);
  const ImagePlane plane = camera.imagePlane(kSize, kSize);
  PathCounters counters;
  double total = 0.0;
  for (int p = 0; p < kSize * kSize; ++p) {
    const PixelSampler pixel(SamplerKind::Independent, seed, uint32_t(p));
    double sum = 0, squares = 0;
    TechniqueRecord record;
    for (uint32_t i = 0; i < spp; ++i) {
      Sampler sampler(pixel, i);
      const vec2 jitter = sampler.get2D();
      const Ray ray = plane.ray(float(p % kSize) + jitter.x, float(p / kSize) + jitter.y);
      const float l = luminance(pathRadiance(scene, s, ray, sampler, counters, q, moments ? &record : nullptr));
      sum += l;
      squares += double(l) * l;
    }
    total += (squares - sum * sum / spp) / (spp - 1);
    if (moments)
      for (int c = 0; c < kAllocationCandidates; ++c) (*moments)[size_t(c)] += record.moment[size_t(c)] / spp;
  }
  return total;
}

// Direct light only (paths end at their second vertex), where the pilot's
// prediction of each q's variance has no approximation in it.
TEST(TechniqueAllocation, PilotPredictsTheVarianceOfEachRate) {
  const auto scene = panelRoom(false, /*sky=*/false);
  IntegratorSettings s = misSettings();
  s.maxDepth = 1;
  constexpr uint32_t kSpp = 2048;
  std::array<double, kAllocationCandidates> moments{};
  const double atOne = luminanceVariance(*scene, s, 1.0f, kSpp, 21, &moments);
  for (int c = 0; c < kAllocationCandidates - 1; ++c) {
    const float q = kAllocationQ[size_t(c)];
    const double predicted = atOne + moments[size_t(c)] - moments[kAllocationCandidates - 1];
    const double measured = luminanceVariance(*scene, s, q, kSpp, 22 + uint64_t(c));
    if (std::getenv("TESSERA_ALLOCATION_VERBOSE")) std::printf("q = %.2f: predicted / measured %.4f\n", q, predicted / measured);
    EXPECT_NEAR(predicted / measured, 1.0, 0.06) << "q = " << q << ": predicted " << predicted << ", measured "
                                                 << measured << " (at q = 1: " << atOne << ")";
  }
}

TEST(TechniqueAllocation, ChooserKeepsEvenSamplingUnlessAnotherRateIsClearlyBetter) {
  BlockPilot b;
  b.samples = 2;
  b.extensions = 2 * 64 * 2.0;  // two extension rays a path
  b.shadowRays = 2 * 64 * 1.0;  // one shadow ray a path
  b.variance = 1.0;
  // The light technique adds only variance: BRDF sampling alone, cheaper too.
  b.moment = {2 * 0.8, 2 * 0.9, 2 * 0.95, 2 * 1.0};
  EXPECT_EQ(chooseLightSampleProbability(b), 0.0f);
  // ... unless delta lights need it.
  b.deltaLights = true;
  EXPECT_GT(chooseLightSampleProbability(b), 0.0f);
  b.deltaLights = false;
  // A small light: BRDF sampling alone is far worse.
  b.moment = {2 * 50.0, 2 * 3.0, 2 * 2.0, 2 * 1.0};
  EXPECT_EQ(chooseLightSampleProbability(b), 1.0f);
  // Equal variance: BRDF sampling alone saves a third of the cost, more than the margin.
  b.moment = {2.0, 2.0, 2.0, 2.0};
  EXPECT_EQ(chooseLightSampleProbability(b), 0.0f);
  // Variance 1.3x worse, which the saving of a shadow ray at 1.0 extension
  // ray's price repays (1.3 x 2/3 < 0.95) and at callgrind's 0.6 would not
  // (1.3 x 2/2.6 > 0.95): switch. This pins the price.
  b.moment = {2 * 1.3, 2 * 1.2, 2 * 1.1, 2 * 1.0};
  EXPECT_EQ(chooseLightSampleProbability(b), 0.0f);
  // Worse variance that the saving does not repay (1.6 x 2/3 > 1): stay.
  b.moment = {2 * 1.6, 2 * 1.4, 2 * 1.2, 2 * 1.0};
  EXPECT_EQ(chooseLightSampleProbability(b), 1.0f);
  // No pilot: stay.
  EXPECT_EQ(chooseLightSampleProbability(BlockPilot{}), 1.0f);
}

RenderSettings adaptiveSettings() {
  RenderSettings r;
  r.width = 40;
  r.height = 24;
  r.spp = 24;
  r.seed = 4;
  r.integrator = misSettings();
  r.integrator.allocation = MisAllocation::Adaptive;
  // Area sampling of the panel, under which the pilot finds blocks where
  // fewer light samples pay (by solid angle they pay everywhere on overcast).
  r.integrator.triangleSampling = TriangleSampling::Area;
  return r;
}

TEST(TechniqueAllocation, AdaptiveRendersAreBitIdenticalForAnyThreadsAndBlockAlignedTiles) {
  const auto scene = overcast();
  const RenderSettings r = adaptiveSettings();
  PathCounters adaptiveRays, evenRays;
  const Film a = renderImage(*scene, r, 16, 1, {}, &adaptiveRays);
  const Film b = renderImage(*scene, r, 32, 2);
  const Film c = renderImage(*scene, r, 8, 0);
  EXPECT_EQ(a.sums(), b.sums());
  EXPECT_EQ(a.sums(), c.sums());
  EXPECT_EQ(a.sumSquares(), b.sumSquares());
  RenderSettings even = r;
  even.integrator.allocation = MisAllocation::Even;
  const Film e = renderImage(*scene, even, 16, 0, {}, &evenRays);
  EXPECT_NE(a.sums(), e.sums()) << "some block should have left even sampling";
  EXPECT_LT(adaptiveRays.rays.occluded, evenRays.rays.occluded);
  // Other strategies ignore the option.
  RenderSettings light = r, lightEven = even;
  light.integrator.strategy = lightEven.integrator.strategy = Strategy::Light;
  EXPECT_EQ(renderImage(*scene, light, 16, 0).sums(), renderImage(*scene, lightEven, 16, 0).sums());
}

// Ranges too short for a pilot stay even: the first passes (1, 1, 2 samples).
// On overcast, where a range long enough for the pilot does leave even sampling.
TEST(TechniqueAllocation, ShortRangesStayEven) {
  const auto scene = overcast();
  RenderSettings r = adaptiveSettings(), even = adaptiveSettings();
  even.integrator.allocation = MisAllocation::Even;
  const Camera camera = cameraFor(*scene, r);
  const TileRect rect{0, 0, 16, 16};
  const SampleRange shortRange{2, 2 + kAllocationMinRange - 1}, longRange{4, 4 + 2 * kAllocationMinRange};
  EXPECT_EQ(renderTile(*scene, camera, r, rect, shortRange).sum, renderTile(*scene, camera, even, rect, shortRange).sum);
  EXPECT_NE(renderTile(*scene, camera, r, rect, longRange).sum, renderTile(*scene, camera, even, rect, longRange).sum);
}

}  // namespace
}  // namespace tessera
