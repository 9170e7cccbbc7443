// Stability of every strategy on the speed-against-accuracy suite
// (tests/scenes/suite.py -> BUILD/scenes/suite/, the scenes bench/accuracy/
// charts). Each suite scene is loaded from its glTF (plus its probe) and
// rendered in-process at 24 x 24 with SamplerKind::Independent, so that the
// per-pixel variance of the mean that the Film reports is a valid error bar.
//
// For every scene (light_leak apart) and strategy (bsdf, light, mis balance,
// mis power, mis with adaptive allocation; the unbiasedness check also mis
// with Russian roulette from the first vertex):
//  1. finite: Film::nonFinite() == 0 and every pixel finite;
//  2. unbiased: the image mean, and the means of its four quadrants, lie
//     within kSigmas standard errors of a MIS reference with another seed and
//     more samples (both images' variances in the error bar). The weak
//     strategies get more samples where their rare events (a tiny light, the
//     sun) would otherwise be seen too seldom for the variance estimate to
//     hold. The punctual scene has delta lights only: BRDF sampling cannot
//     find them (docs/rendering.md, Sampling strategies), so bsdf must be exactly black
//     there instead;
//  3. convergent at rate 1/N: relMSE = mean((x - ref)^2 / (ref^2 + 0.01)),
//     less the reference's own share (its variance of the mean, an unbiased
//     correction for independent images), averaged over kSeeds seeds at
//     every power of two from 4 to 64 spp (the passes of one render), has a
//     log-log slope in [-1.3, -0.7] where the estimator's variance is finite
//     and the rare events that dominate it are sampled often enough at these
//     counts to estimate it (the exceptions are listed with their reasons;
//     the jackknife standard error of the checked slopes over the seeds is
//     0.01 .. 0.12, of the exempt ones 0.1 .. 2);
//  4. MIS efficiency at equal samples (64 spp, the same seeds for every
//     strategy, so that estimators that coincide, as mis and light do with
//     delta lights only, give the same numbers): relMSE of mis
//     (either heuristic) at most 1.1x the better single strategy's (light's
//     with delta lights only), and less than half the worse one's on the
//     scenes built for one technique to fail. On the furnace BRDF sampling
//     is a zero-variance estimator, which no weighting of it with a second
//     sampled technique can match (Veach's bound, thesis theorem 9.2, allows
//     the balance heuristic an additive (1/2) mu^2 per sample over it, 48x
//     bsdf's relMSE here): it holds because the probes are loaded with MIS
//     compensation, as the CLI and the service load them, whose table of a
//     uniform probe is empty, so that mis is BRDF sampling there.
// Two scenes get checks of their own: light_leak (a closed box, every light
// outside, the sun probe included) must be exactly black inside for every
// strategy, and brightly lit once a wall is taken away; bad_geometry's
// zero-area emitters must never be chosen by light sampling. A third leak
// check looks at a concave edge through a camera zoomed to a few float ulps.
//
// Significance: kSigmas = 4.5 (two-sided p = 6.8e-6 per check); the file
// makes 11 x 6 x 5 x 3 = 990 such checks (minus punctual's bsdf), 7e-3 for
// all together. Seeds are fixed, so a run is deterministic (bit-identical
// renders whatever the thread count). Run time: 40-60 s on the 2-core
// development machine (ctest runs each TEST in its own process, so each test
// renders its own reference). TESSERA_STABILITY_VERBOSE=1 prints the
// measurements.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "render/environment.h"
#include "render/gltf_loader.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "stats/statistics.h"

namespace tessera {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 24;
constexpr double kSigmas = 4.5;
constexpr int kSeeds = 8;
// Check 4: MIS at most this many times the better single strategy's relMSE.
constexpr double kMisBound = 1.1;
constexpr uint32_t kLadderMin = 4, kLadderMax = 64;

std::string scenesDir() {
  const char* v = std::getenv("TESSERA_SCENES_DIR");
  return (v && *v ? std::string(v) : std::string("scenes")) + "/suite";
}

// Calibration only: shifts every seed of the convergence test.
uint64_t seedOffset() {
  const char* v = std::getenv("TESSERA_STABILITY_SEED_OFFSET");
  return v && *v ? std::strtoull(v, nullptr, 10) : 0;
}

bool verbose() {
  const char* v = std::getenv("TESSERA_STABILITY_VERBOSE");
  return v && *v && std::string(v) != "0";
}

struct StrategyCase {
  const char* name;
  Strategy strategy;
  MisHeuristic heuristic;
  int rrStartDepth = 3;
  MisAllocation allocation = MisAllocation::Even;
};

const std::vector<StrategyCase>& strategies() {
  static const std::vector<StrategyCase> all = {{"bsdf", Strategy::Bsdf, MisHeuristic::Balance},
                                                {"light", Strategy::Light, MisHeuristic::Balance},
                                                {"mis", Strategy::Mis, MisHeuristic::Balance},
                                                {"mis_power", Strategy::Mis, MisHeuristic::Power},
                                                {"mis_adaptive", Strategy::Mis, MisHeuristic::Balance, 3,
                                                 MisAllocation::Adaptive}};
  return all;
}

// The unbiasedness check adds Russian roulette from the first vertex on (the
// seed's loop): the roulette probability is part of both MIS weights, which a
// mistake there would break at every vertex instead of only the deep ones.
const std::vector<StrategyCase>& unbiasedStrategies() {
  static const std::vector<StrategyCase> all = [] {
    std::vector<StrategyCase> v = strategies();
    v.push_back({"mis_rr0", Strategy::Mis, MisHeuristic::Balance, 0});
    return v;
  }();
  return all;
}

struct SuiteCase {
  std::string name;
  std::string probe;       // file in the suite folder, or empty
  bool deltaLightsOnly;    // bsdf must be black
  bool oneTechniqueFails;  // mis must beat the worse single strategy
  // spp per strategy for the unbiasedness check (bsdf, light, mis, mis_power):
  // enough that the rare events of the weak strategies are sampled many times.
  uint32_t unbiasedSpp[4];
  // Strategies whose convergence slope is not checked, and why.
  std::vector<std::pair<std::string, std::string>> slopeExempt;
};

void PrintTo(const SuiteCase& c, std::ostream* os) { *os << c.name; }

const std::vector<SuiteCase>& suite() {
  // Why some slopes are not checked at this size and sample count (measured:
  // over 8 seeds their jackknife standard error is 0.1 .. 2, against 0.01 ..
  // 0.1 for the others):
  const std::string subPixel =
      "sub-pixel features at 24 x 24: the r = 0.03 light seen directly covers ~1% of a pixel and its highlights in "
      "the sharp plates a few %, so relMSE at <= 64 spp is a rare-event estimate";
  static const std::vector<SuiteCase> all = {
      {"veach", "", false, true, {1024, 256, 128, 128},
       {{"bsdf", subPixel}, {"light", subPixel}, {"mis", subPixel}, {"mis_power", subPixel}}},
      {"sun_sky", "sun_sky.hdr", false, true, {4096, 128, 128, 128},
       {{"bsdf", "the sun (1.3e-3 sr) takes ~2e-4 of the BRDF samples: most pixels never see it at <= 64 spp"},
        {"light", "the sun has ~96% of the environment table: the sky in the glossy sphere's lobe is rarely drawn"}}},
      {"furnace", "uniform.pfm", false, true, {128, 128, 128, 128}, {}},
      {"punctual", "", true, false, {16, 128, 128, 128}, {{"bsdf", "black: delta lights only"}}},
      {"many_lights", "", false, true, {1024, 128, 128, 128}, {}},
      {"indirect_gap", "", false, false, {256, 128, 128, 128}, {}},
      {"caustic", "", false, false, {256, 256, 256, 256}, {}},
      {"bad_geometry", "", false, true, {256, 128, 128, 128},
       {{"light", "infinite variance: the light's edge lies on the wall, where cos cos / d^2 is unbounded (MIS bounds "
                  "it by the BRDF pdf)"}}},
      {"near_lights", "", false, true, {256, 1024, 128, 128},
       {{"light", "by power, about 1 light sample in 20 goes to the 200 small lights near the camera, which make "
                  "the image: a rare-event estimate at <= 64 spp (the light tree's case, light_tree_test)"}}},
      {"big_near_light", "", false, false, {256, 128, 128, 128}, {}},
      {"overcast", "", false, true, {128, 1024, 128, 128},
       {{"light", "area sampling of a 1600 m^2 panel: a sample lands in a glossy lobe's patch of it rarely and then "
                  "carries ~1e3 times the mean, a rare-event estimate at <= 64 spp"}}},
  };
  return all;
}

std::unique_ptr<Scene> loadSuiteScene(const std::string& name, const std::string& probe,
                                      const std::function<void(SceneBuilder&)>& edit = {}) {
  const std::string dir = scenesDir();
  const std::string path = dir + "/" + name + ".gltf";
  if (!fs::exists(path)) {
    ADD_FAILURE() << path << " is missing: build the 'scenes' target (tests/scenes/make_scenes.py)";
    return nullptr;
  }
  SceneBuilder builder;
  loadGltfFile(path, builder);
  // As the CLI and the service load it: with the MIS-compensated table,
  // which only strategy mis samples (the others keep the full one).
  EnvironmentOptions options;
  options.misCompensation = true;
  if (!probe.empty()) builder.setEnvironment(Environment::load(dir + "/" + probe, options));
  if (edit) edit(builder);
  return builder.build();
}

RenderSettings settingsFor(const StrategyCase& s, uint32_t spp, uint64_t seed, int size = kSize) {
  RenderSettings r;
  r.width = r.height = size;
  r.spp = spp;
  r.seed = seed;
  r.sampler = SamplerKind::Independent;
  r.integrator.strategy = s.strategy;
  r.integrator.heuristic = s.heuristic;
  r.integrator.rrStartDepth = s.rrStartDepth;
  r.integrator.allocation = s.allocation;
  return r;
}

// Per-pixel means and variances of the mean, 3 per pixel.
struct Image {
  std::vector<double> mean, var;
  uint64_t nonFinite = 0;
};

Image imageOf(const Film& film) {
  Image im;
  const size_t n = film.sums().size();
  im.mean.resize(n);
  im.var.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double c = film.counts()[i / 3];
    im.mean[i] = film.sums()[i] / c;
    im.var[i] = c > 1 ? std::max(0.0, (film.sumSquares()[i] - c * im.mean[i] * im.mean[i]) / (c - 1.0)) / c : 0.0;
  }
  im.nonFinite = film.nonFinite();
  return im;
}

// Renders and, if `ladder` is given, records the image after every pass (1, 2, 4, ... spp).
Image render(const Scene& scene, const RenderSettings& settings, std::vector<std::pair<uint32_t, Image>>* ladder = nullptr) {
  const Film film = renderImage(scene, settings, 8, 0, [&](const Film& f, const RenderProgress& p) {
    if (ladder) ladder->push_back({p.samplesDone, imageOf(f)});
  });
  return imageOf(film);
}

Image referenceFor(const Scene& scene, uint32_t spp, uint64_t seed) {
  return render(scene, settingsFor(strategies()[2], spp, seed));
}

// The z statistics of an image's mean against a reference's, per channel,
// over the whole image and each quadrant.
struct RegionZ {
  double z;
  std::string where;
};
std::vector<RegionZ> regionZScores(const Image& im, const Image& ref) {
  std::vector<RegionZ> out;
  const int h = kSize / 2;
  const int regions[5][4] = {{0, 0, kSize, kSize}, {0, 0, h, h}, {h, 0, kSize, h}, {0, h, h, kSize}, {h, h, kSize, kSize}};
  for (const auto& r : regions)
    for (int ch = 0; ch < 3; ++ch) {
      double m = 0, v = 0, mr = 0, vr = 0;
      for (int y = r[1]; y < r[3]; ++y)
        for (int x = r[0]; x < r[2]; ++x) {
          const size_t i = (size_t(y) * kSize + x) * 3 + ch;
          m += im.mean[i];
          v += im.var[i];
          mr += ref.mean[i];
          vr += ref.var[i];
        }
      const double n = double(r[2] - r[0]) * (r[3] - r[1]);
      std::ostringstream where;
      where << "region [" << r[0] << "," << r[2] << ")x[" << r[1] << "," << r[3] << ") channel " << ch << ": "
            << m / n << " +- " << std::sqrt(v) / n << " vs reference " << mr / n << " +- " << std::sqrt(vr) / n;
      out.push_back({stats::zScore(m / n, v / (n * n), mr / n, vr / (n * n)), where.str()});
    }
  return out;
}

double relMSE(const Image& x, const Image& ref, bool subtractReferenceNoise) {
  double sum = 0.0;
  for (size_t i = 0; i < x.mean.size(); ++i) {
    const double d = x.mean[i] - ref.mean[i];
    sum += (d * d - (subtractReferenceNoise ? ref.var[i] : 0.0)) / (ref.mean[i] * ref.mean[i] + 0.01);
  }
  return sum / double(x.mean.size());
}

// Least-squares slope of log y against log x.
double logLogSlope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = double(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double lx = std::log(x[i]), ly = std::log(std::max(y[i], 1e-300));
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

class SuiteStability : public ::testing::TestWithParam<SuiteCase> {};

// 1 + 2: finite and unbiased.
TEST_P(SuiteStability, EveryStrategyIsFiniteAndUnbiased) {
  const SuiteCase& c = GetParam();
  const auto start = std::chrono::steady_clock::now();
  const auto scene = loadSuiteScene(c.name, c.probe);
  ASSERT_TRUE(scene);
  const Image ref = referenceFor(*scene, 1024, 900001);
  EXPECT_EQ(ref.nonFinite, 0u) << "reference";
  for (size_t k = 0; k < unbiasedStrategies().size(); ++k) {
    const StrategyCase& s = unbiasedStrategies()[k];
    const uint32_t spp = c.unbiasedSpp[k < 4 ? k : 2];  // mis_adaptive, mis_rr0: as many as mis
    const Image im = render(*scene, settingsFor(s, spp, 101 + k));
    EXPECT_EQ(im.nonFinite, 0u) << c.name << " " << s.name << ": non-finite samples";
    double maxValue = 0.0;
    for (double v : im.mean) {
      ASSERT_TRUE(std::isfinite(v)) << c.name << " " << s.name;
      maxValue = std::max(maxValue, v);
    }
    if (c.deltaLightsOnly && s.strategy == Strategy::Bsdf) {
      // Delta lights: only light sampling can find them (docs/rendering.md, Sampling strategies).
      EXPECT_EQ(maxValue, 0.0) << c.name << ": bsdf must be black with delta lights only";
      continue;
    }
    // Whole image and quadrants, per channel.
    double worst = 0.0;
    std::string worstWhere;
    for (const RegionZ& rz : regionZScores(im, ref)) {
      EXPECT_LT(std::abs(rz.z), kSigmas) << c.name << " " << s.name << " is biased: " << rz.where << " (z = " << rz.z
                                         << ")";
      if (std::abs(rz.z) > std::abs(worst)) {
        worst = rz.z;
        worstWhere = rz.where;
      }
    }
    if (verbose())
      std::printf("%-13s %-10s spp %5u  worst z %+6.2f  max %.3g  (%s)\n", c.name.c_str(), s.name, spp,
                  worst, maxValue, worstWhere.c_str());
  }
  if (verbose()) std::printf("%s: %.1f s\n", c.name.c_str(), seconds(start));
}

// 3 + 4: convergence rate and MIS efficiency.
TEST_P(SuiteStability, ErrorFallsAsOneOverSamplesAndMisIsEfficient) {
  const SuiteCase& c = GetParam();
  const auto start = std::chrono::steady_clock::now();
  const auto scene = loadSuiteScene(c.name, c.probe);
  ASSERT_TRUE(scene);
  const Image ref = referenceFor(*scene, 1024, 900002);
  std::vector<double> atMax(strategies().size());
  for (size_t k = 0; k < strategies().size(); ++k) {
    const StrategyCase& s = strategies()[k];
    std::vector<double> spp;
    std::vector<std::vector<double>> perSeed(kSeeds);  // relMSE at each spp, per seed
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::vector<std::pair<uint32_t, Image>> ladder;
      const Image im = render(*scene, settingsFor(s, kLadderMax, seedOffset() + 1000 + seed), &ladder);
      EXPECT_EQ(im.nonFinite, 0u) << c.name << " " << s.name;
      for (const auto& [n, image] : ladder) {
        if (n < kLadderMin) continue;
        if (seed == 0) spp.push_back(n);
        perSeed[seed].push_back(relMSE(image, ref, true));
      }
    }
    auto meanOver = [&](int skip) {
      std::vector<double> m(spp.size(), 0.0);
      for (int seed = 0; seed < kSeeds; ++seed)
        if (seed != skip)
          for (size_t j = 0; j < spp.size(); ++j) m[j] += perSeed[seed][j] / (kSeeds - (skip >= 0 ? 1 : 0));
      return m;
    };
    const std::vector<double> sum = meanOver(-1);
    const double slope = logLogSlope(spp, sum);
    // Jackknife standard error of the slope over the seeds (printed, for the record).
    double jack = 0.0, jackMean = 0.0;
    std::vector<double> slopes;
    for (int skip = 0; skip < kSeeds; ++skip) slopes.push_back(logLogSlope(spp, meanOver(skip)));
    for (double v : slopes) jackMean += v / kSeeds;
    for (double v : slopes) jack += (v - jackMean) * (v - jackMean);
    const double slopeSE = std::sqrt(jack * (kSeeds - 1) / kSeeds);
    atMax[k] = sum.back();
    std::string exempt;
    for (const auto& [name, why] : c.slopeExempt)
      if (name == s.name) exempt = why;
    if (verbose()) {
      std::printf("%-13s %-10s slope %+5.2f +- %4.2f  relMSE", c.name.c_str(), s.name, slope, slopeSE);
      for (double v : sum) std::printf(" %.3g", v);
      std::printf("%s%s\n", exempt.empty() ? "" : "  exempt: ", exempt.c_str());
    }
    if (exempt.empty()) {
      EXPECT_GE(slope, -1.3) << c.name << " " << s.name;
      EXPECT_LE(slope, -0.7) << c.name << " " << s.name;
    }
  }

  // 4. MIS at equal samples (kLadderMax spp, the same seeds).
  const double bsdf = atMax[0], light = atMax[1];
  std::ostringstream table;
  table << "relMSE at " << kLadderMax << " spp: bsdf " << bsdf << ", light " << light << ", mis " << atMax[2]
        << ", mis_power " << atMax[3] << ", mis_adaptive " << atMax[4];
  if (verbose()) std::printf("%-13s %s\n", c.name.c_str(), table.str().c_str());
  // Delta lights only: bsdf is black, mis and light are the same estimator.
  const double best = c.deltaLightsOnly ? light : std::min(bsdf, light);
  const double worse = std::max(bsdf, light);
  for (size_t k = 2; k < strategies().size(); ++k) {
    const std::string who = c.name + " " + strategies()[k].name + ": " + table.str();
    EXPECT_LE(atMax[k], kMisBound * best) << who;
    // The scenes built for one technique to fail: mis at least 2x better than it.
    if (c.oneTechniqueFails) {
      EXPECT_LT(2.0 * atMax[k], worse) << who;
    }
  }
  if (verbose()) std::printf("%s: %.1f s\n", c.name.c_str(), seconds(start));
}

INSTANTIATE_TEST_SUITE_P(Suite, SuiteStability, ::testing::ValuesIn(suite()),
                         [](const ::testing::TestParamInfo<SuiteCase>& info) { return info.param.name; });

// MIS compensation (environment.h) on sun_sky: the environment's table left
// to the sun, the sky to BRDF sampling. At equal samples (64 spp, the seeds
// of check 4) MIS with it must be no worse than MIS without it (measured
// -12% to -16% here over seed offsets 0 to 600, -15% at 128 x 128), and
// stay within check 4's bound of the better single strategy.
TEST(SuiteStabilityMisCompensation, SunSkyMisWithCompensationIsNoWorseThanWithout) {
  const std::string probe = scenesDir() + "/sun_sky.hdr";
  const auto plain =
      loadSuiteScene("sun_sky", "", [&](SceneBuilder& b) { b.setEnvironment(Environment::load(probe, {})); });
  const auto compensated = loadSuiteScene("sun_sky", "", [&](SceneBuilder& b) {
    EnvironmentOptions o;
    o.misCompensation = true;
    b.setEnvironment(Environment::load(probe, o));
  });
  ASSERT_TRUE(plain && compensated);
  ASSERT_TRUE(compensated->environment->hasCompensatedTable());
  const Image ref = referenceFor(*plain, 1024, 900002);
  // Mean relMSE over the seeds at 64 spp, of strategy k on `scene`.
  auto meanRelMSE = [&](const Scene& scene, size_t k) {
    double sum = 0.0;
    for (int seed = 0; seed < kSeeds; ++seed)
      sum += relMSE(render(scene, settingsFor(strategies()[k], kLadderMax, seedOffset() + 1000 + seed)), ref,
                    true);
    return sum / kSeeds;
  };
  const double bsdf = meanRelMSE(*plain, 0), light = meanRelMSE(*plain, 1);
  const double mis = meanRelMSE(*plain, 2), misComp = meanRelMSE(*compensated, 2);
  std::ostringstream table;
  table << "relMSE at " << kLadderMax << " spp: bsdf " << bsdf << ", light " << light << ", mis " << mis
        << ", mis with compensation " << misComp;
  if (verbose()) std::printf("sun_sky %s\n", table.str().c_str());
  EXPECT_LE(misComp, mis) << table.str();
  EXPECT_LE(misComp, kMisBound * std::min(bsdf, light)) << table.str();
}

// ---------------------------------------------------------------------------
// light_leak: a closed box, the camera inside, every light outside (an area
// light 0.1 mm above the lid, a point light 0.5 mm off the +x wall at a
// corner, a spot, a directional light, and the sun probe). Any shadow ray that
// slips through an edge or a corner, any spawn offset that lands outside,
// shows up as a non-zero pixel: the image must be exactly 0.

uint32_t litPixels(const Image& im, double& maxValue) {
  uint32_t lit = 0;
  maxValue = 0.0;
  for (size_t p = 0; p < im.mean.size() / 3; ++p) {
    const double m = std::max({im.mean[3 * p], im.mean[3 * p + 1], im.mean[3 * p + 2]});
    if (m != 0.0) ++lit;
    maxValue = std::max(maxValue, m);
  }
  return lit;
}

TEST(SuiteLightLeak, ClosedBoxWithEveryLightOutsideIsExactlyBlackInside) {
  for (const std::string probe : {"", "sun_sky.hdr"}) {
    const auto scene = loadSuiteScene("light_leak", probe);
    ASSERT_TRUE(scene);
    for (size_t k = 0; k < strategies().size(); ++k) {
      const Image im = render(*scene, settingsFor(strategies()[k], 64, 7 + k));
      double maxValue = 0.0;
      const uint32_t lit = litPixels(im, maxValue);
      EXPECT_EQ(im.nonFinite, 0u) << strategies()[k].name;
      EXPECT_EQ(lit, 0u) << "light leaks into the closed box: " << strategies()[k].name
                         << (probe.empty() ? "" : " with the probe") << ", " << lit << " pixels lit, max " << maxValue;
    }
  }
}

// The same box seen through a camera zoomed onto the inside of its (+x, -y)
// edge (a 24 px image about 2e-7 m tall: a few float ulps), so that many
// camera rays hit the wall exactly on the line it shares with the floor.
// Without Scene::insideTriangle this lit 12..208 of 576 pixels (values up to
// 21): a hit point that rounds onto the shared edge was offset along its own
// wall's normal only, the spawned ray started exactly on the floor's plane,
// met the floor at t ~ 0 from below and continued outside the box.
TEST(SuiteLightLeak, NoLeakWhereTheWallsMeetInAConcaveEdge) {
  auto zoom = [](SceneBuilder& b) {
    Camera c;
    c.position = vec3(0.5f, -0.5f, -0.5f);
    c.forward = glm::normalize(vec3(1.0f, -1.0f, -0.5f) - c.position);
    c.right = glm::normalize(glm::cross(c.forward, vec3(0, 1, 0)));
    c.up = glm::cross(c.right, c.forward);
    c.yfov = 3e-7f;
    b.setCamera(c);
  };
  for (const std::string probe : {"", "sun_sky.hdr"}) {
    const auto scene = loadSuiteScene("light_leak", probe, zoom);
    ASSERT_TRUE(scene);
    for (size_t k = 0; k < strategies().size(); ++k) {
      const Image im = render(*scene, settingsFor(strategies()[k], 16, 11 + k));
      double maxValue = 0.0;
      const uint32_t lit = litPixels(im, maxValue);
      EXPECT_EQ(lit, 0u) << "light leaks through the edge: " << strategies()[k].name
                         << (probe.empty() ? "" : " with the probe") << ", " << lit << " pixels lit, max " << maxValue;
    }
  }
}

// The check above is only worth something if the lights outside would light
// the inside: without its +x wall the same box is bright, for every light set.
TEST(SuiteLightLeak, OpeningTheBoxLetsTheLightIn) {
  auto removeWall = [](SceneBuilder& b) {
    Scene& s = b.scene();
    const size_t before = s.triangles.size();
    s.triangles.erase(std::remove_if(s.triangles.begin(), s.triangles.end(),
                                     [&](const Triangle& t) { return s.materials[t.material].name == "leak_wall_px"; }),
                      s.triangles.end());
    ASSERT_EQ(before - s.triangles.size(), 2u) << "the +x wall is two triangles";
  };
  for (const std::string probe : {"", "sun_sky.hdr"}) {
    const auto scene = loadSuiteScene("light_leak", probe, removeWall);
    ASSERT_TRUE(scene);
    const Image im = render(*scene, settingsFor(strategies()[2], 16, 3));
    double maxValue = 0.0;
    const uint32_t lit = litPixels(im, maxValue);
    double mean = 0.0;
    for (double v : im.mean) mean += v / double(im.mean.size());
    EXPECT_GT(lit, uint32_t(kSize * kSize * 9 / 10)) << (probe.empty() ? "no probe" : "probe");
    EXPECT_GT(mean, 0.1) << (probe.empty() ? "no probe" : "probe");
  }
}

// ---------------------------------------------------------------------------
// bad_geometry's zero-area emitters (collinear, repeated vertices) must never
// be chosen by light sampling (their pdf 1 / area would be infinite), and
// every other emitter must be.
TEST(SuiteBadGeometry, ZeroAreaEmittersAreNeverSampledAndEveryOtherEmitterIs) {
  const auto scene = loadSuiteScene("bad_geometry", "");
  ASSERT_TRUE(scene);
  size_t degenerate = 0, sampled = 0;
  for (uint32_t t = 0; t < scene->triangles.size(); ++t) {
    if (!scene->materials[scene->triangles[t].material].isEmissive()) continue;
    const float p = scene->lights().selectionProbabilityOfTriangle(t);
    if (scene->triangleArea(t) > 0.0f) {
      EXPECT_GT(p, 0.0f) << "emissive triangle " << t << ", area " << scene->triangleArea(t);
      ++sampled;
    } else {
      EXPECT_EQ(p, 0.0f) << "zero-area emissive triangle " << t;
      ++degenerate;
    }
  }
  // Three made on purpose, and the pole triangles of the spherical light.
  EXPECT_GE(degenerate, 3u) << "tests/scenes/suite.py makes three zero-area emitters";
  EXPECT_GT(sampled, 100u);
}

// ---------------------------------------------------------------------------
// big_near_light: a panel light centimetres above the floor, a glossy plate
// under it, a wall beside it that sees it edge-on. Sampling its triangles by
// solid angle (--triangle-sampling solid_angle) changes the light technique's
// pdf, and so both MIS weights: light and mis must keep the mean of a MIS
// reference (area sampling) in the whole image and its quadrants, and the
// light technique's relMSE at equal samples must fall by at least half where
// area sampling's d^2 / (A cos_y) explodes.
TEST(SuiteBigNearLight, SolidAngleSamplingKeepsTheMeanAndAtLeastHalvesTheLightTechniquesError) {
  const auto scene = loadSuiteScene("big_near_light", "");
  ASSERT_TRUE(scene);
  const Image ref = referenceFor(*scene, 1024, 900003);
  double lightError[2] = {0.0, 0.0};
  for (const size_t k : {size_t(1), size_t(2)})  // light, mis
    for (const TriangleSampling mode : {TriangleSampling::Area, TriangleSampling::SolidAngle}) {
      const std::string who = std::string(strategies()[k].name) + " " + triangleSamplingName(mode);
      RenderSettings settings = settingsFor(strategies()[k], 128, 301 + 10 * k + int(mode));
      settings.integrator.triangleSampling = mode;
      const Image im = render(*scene, settings);
      EXPECT_EQ(im.nonFinite, 0u) << who;
      for (const RegionZ& rz : regionZScores(im, ref))
        EXPECT_LT(std::abs(rz.z), kSigmas) << who << ": " << rz.where << " (z = " << rz.z << ")";
      const double e = relMSE(im, ref, true);
      if (k == 1) lightError[int(mode)] = e;
      if (verbose()) std::printf("big_near_light %-22s relMSE at 128 spp %.3g\n", who.c_str(), e);
    }
  EXPECT_LT(2.0 * lightError[1], lightError[0])
      << "light technique's relMSE: area " << lightError[0] << ", solid angle " << lightError[1];
}

}  // namespace
}  // namespace tessera
