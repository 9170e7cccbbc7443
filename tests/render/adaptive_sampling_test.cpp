// Target-error rendering (adaptive_sampling.h, film.h's PassError): the
// half-film estimate's formula, the stopping rule, the offline render's
// bits under any thread count and tile order, and the claim that stopping
// each half on the other half's estimate leaves the image unbiased where
// stopping on its own estimate does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "render/adaptive_sampling.h"
#include "render/render.h"
#include "render/sampler.h"
#include "render/scene_builder.h"

namespace tessera {
namespace {

TileResult constantPass(const TileRect& rect, SampleRange samples, const std::vector<double>& perSample) {
  TileResult t;
  t.rect = rect;
  t.samples = samples;
  for (size_t p = 0; p < rect.pixelCount(); ++p)
    for (int k = 0; k < 3; ++k) {
      const double v = perSample[p * 3 + k];
      t.sum.push_back(v * samples.count());
      t.sumSquares.push_back(v * v * samples.count());
    }
  return t;
}

std::vector<uint32_t> passEnds(const std::vector<SampleRange>& passes) {
  std::vector<uint32_t> ends;
  for (const SampleRange& p : passes) ends.push_back(p.end);
  return ends;
}

// A target-error job's passes: doubling to 16, then each size twice, so a
// tile stops at most 1.5x past what it needs; every pass a power-of-two
// block of sample indices aligned to its size (a whole Sobol net).
TEST(PassSchedule, AfterSixteenSamplesATargetErrorJobsPassesGrowByHalvesAndThirds) {
  EXPECT_EQ(passEnds(passSchedule(200)), (std::vector<uint32_t>{1, 2, 4, 8, 16, 32, 64, 128, 200}));
  EXPECT_EQ(passEnds(passSchedule(200, PassGrowth::Fine)),
            (std::vector<uint32_t>{1, 2, 4, 8, 16, 24, 32, 48, 64, 96, 128, 192, 200}));
  for (uint32_t spp : {1u, 7u, 16u, 17u, 1000u, 1u << 20}) {
    const std::vector<SampleRange> passes = passSchedule(spp, PassGrowth::Fine);
    uint32_t done = 0;
    for (size_t i = 0; i < passes.size(); ++i) {
      ASSERT_EQ(passes[i].begin, done);
      const uint32_t n = passes[i].count();
      ASSERT_GT(n, 0u);
      if (i + 1 < passes.size()) {  // the last is cut to reach spp
        EXPECT_EQ(n & (n - 1), 0u) << "a power of two";
        EXPECT_EQ(passes[i].begin % n, 0u) << "aligned to its size";
        if (passes[i].end >= 16) {
          EXPECT_LE(passes[i + 1].end, passes[i].end * 3 / 2) << "at most 1.5x a step";
        }
      }
      done = passes[i].end;
    }
    EXPECT_EQ(done, spp);
  }
  EXPECT_EQ(passSchedule(1u << 20, PassGrowth::Fine).size(), 37u);
}

TEST(PassError, IsTheHalfFilmDifferenceOfEachPixelWeighedAsRelMse) {
  // 2x1 pixels: pixel (0,0) is half 0, (1,0) half 1. Passes of 3 then 1 samples.
  const TileRect rect{0, 0, 2, 1};
  Film film(2, 1);
  const std::vector<double> first = {1, 2, 3, 0, 0, 0}, second = {2, 2, 1, 5, 0, 0};
  const PassError none = film.add(constantPass(rect, {0, 3}, first)).at(0);  // one block
  EXPECT_FALSE(none.known(0));
  EXPECT_FALSE(none.known(1));
  const PassError e = film.add(constantPass(rect, {3, 4}, second)).at(0);
  ASSERT_TRUE(e.known(0) && e.known(1));
  auto term = [](double a, double b) {
    const double nA = 3, nB = 1, n = 4, mean = (nA * a + nB * b) / n;
    return (a - b) * (a - b) * nA * nB / (n * n) / (mean * mean + 1e-2);
  };
  EXPECT_DOUBLE_EQ(e.mean(0), (term(1, 2) + term(2, 2) + term(3, 1)) / 3);
  EXPECT_DOUBLE_EQ(e.mean(1), (term(0, 5) + term(0, 0) + term(0, 0)) / 3);
}

TEST(PassError, OfAHalfThatStoppedCountsItsRenderedPassesNotTheImages) {
  const TileRect rect{0, 0, 2, 1};
  Film film(2, 1, true);
  const std::vector<double> a = {1, 1, 1, 1, 1, 1}, b = {3, 3, 3, 3, 3, 3};
  film.add(constantPass(rect, {0, 1}, a));
  const std::vector<CountedHalves> halfOne = {CountedHalves{{true, false}}};  // the tile's one block: half 1 stopped
  film.add(constantPass(rect, {1, 2}, a), halfOne);
  const PassError e = film.add(constantPass(rect, {2, 4}, b), halfOne).at(0);
  // Both halves were rendered the same: the same estimate, from 2 samples of 1 against 2 of 3.
  EXPECT_DOUBLE_EQ(e.mean(0), e.mean(1));
  EXPECT_DOUBLE_EQ(e.mean(1), 4.0 * 0.25 / (4.0 + 1e-2));
  // The image holds half 1's first pass only.
  EXPECT_EQ(film.samples(0, 0), 4u);
  EXPECT_EQ(film.samples(1, 0), 1u);
  EXPECT_FLOAT_EQ(film.mean()[3], 1.0f);
  EXPECT_FLOAT_EQ(film.mean()[0], 2.0f);
  EXPECT_THROW(Film(2, 1).add(constantPass(rect, {0, 1}, a), halfOne), std::invalid_argument);
  EXPECT_THROW(film.add(constantPass(rect, {4, 5}, a), {halfOne[0], halfOne[0]}), std::invalid_argument)
      << "one entry a block";
}

TEST(HalfPixels, CountTheCheckerboardOfAnyRectangle) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const int x0 = int(rng() % 9), y0 = int(rng() % 9);
    const TileRect r{x0, y0, x0 + 1 + int(rng() % 9), y0 + 1 + int(rng() % 9)};
    uint32_t count[2] = {0, 0};
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) ++count[pixelHalf(x, y)];
    EXPECT_EQ(halfPixels(r, 0), count[0]);
    EXPECT_EQ(halfPixels(r, 1), count[1]);
  }
}

TEST(StoppingRule, EachHalfStopsOnTheOtherHalfsRateWithinItsAllowance) {
  StoppingRule rule;
  rule.targetError = 1e-3;
  const TileRect rect{0, 0, 8, 8}, strip{0, 0, 4, 4};  // 32 and 8 pixels a half
  PassError e;
  e.terms[0] = e.terms[1] = 96;
  e.sum[0] = 5e-4 * 96;  // after 16 samples: 3.1e-5 a sample
  e.sum[1] = 2e-3 * 96;  // 1.25e-4 a sample
  TileProgress t(rect);  // one block
  const BlockProgress& block = t.blocks.at(0);
  applyPass(t, rect, {e}, rule.minSamples, rule);
  EXPECT_TRUE(block.active[0] && block.active[1]) << "nothing stops before the allowance is chosen";
  rule.allowance[0] = rule.allowance[1] = 1e-4;
  applyPass(t, rect, {e}, rule.minSamples / 2, rule);
  EXPECT_TRUE(block.active[0] && block.active[1]) << "nothing stops below the minimum";
  applyPass(t, rect, {e}, rule.minSamples, rule);
  EXPECT_TRUE(block.active[0]) << "half 0 decides on half 1's rate, 1.25e-4 a sample";
  EXPECT_FALSE(block.active[1]) << "half 1 decides on half 0's, 3.1e-5";
  EXPECT_EQ(block.counted[1], 3u);
  EXPECT_FLOAT_EQ(block.error[1], 2e-3f);
  e.sum[1] = 1e-3 * 96;  // 3.1e-5 a sample after 32
  applyPass(t, rect, {e}, rule.minSamples * 2, rule);
  EXPECT_TRUE(t.stopped());
  EXPECT_EQ(t.rendered, 4u);
  EXPECT_EQ(block.counted[0], 4u) << "half 0 counts the pass that stopped it";
  EXPECT_EQ(block.counted[1], 3u) << "half 1 no longer counts";
  EXPECT_FLOAT_EQ(block.error[1], 2e-3f) << "its own estimate stays at its last counted pass";
  EXPECT_FLOAT_EQ(block.latest[1], 1e-3f);
  EXPECT_FALSE(wantsPass(t, 10));

  TileProgress small(strip);  // the other half has too few pixels to decide on: no stop
  e.sum[0] = e.sum[1] = 0.0;
  applyPass(small, strip, {e}, 1000, rule);
  EXPECT_TRUE(small.blocks[0].active[0] && small.blocks[0].active[1]);

  TileProgress fixed(rect);  // no target: every pass, both halves
  applyPass(fixed, rect, {e}, 1000, StoppingRule{});
  EXPECT_TRUE(fixed.blocks[0].active[0] && fixed.blocks[0].active[1]);
  EXPECT_TRUE(wantsPass(fixed, 2));
  EXPECT_FALSE(wantsPass(fixed, 1));
}

// The allowance puts samples where they lower the image's error most: n in
// proportion to s, so that e / n is about the same everywhere, at the
// largest lambda whose predicted mean error, with each half stopping at the
// pass end (16, 32, 64, ...) where s^2 / n^2 <= lambda, is the target.
TEST(StoppingRule, TheAllowanceMakesTheMeanErrorTheTarget) {
  const std::vector<std::pair<double, double>> halves = {{32, 0.01}, {32, 0.09}};
  // s = 0.1 and 0.3: at lambda = 2.5e-5 they want 20 and 60 samples, stop
  // at 32 and 64, errors 3.1e-4 and 1.4e-3: mean 8.6e-4.
  const std::vector<uint32_t> doubling = stopPoints(passSchedule(1024), 16);  // 16, 32, 64, ..., 1024
  EXPECT_NEAR(predictedError(halves, 2.5e-5, doubling), (0.01 / 32 + 0.09 / 64) / 2, 1e-15);
  const double lambda = allowanceFor(halves, 1e-3, doubling);
  EXPECT_LE(predictedError(halves, lambda, doubling), 1e-3);
  EXPECT_GT(predictedError(halves, lambda * 1.001, doubling), 1e-3) << "the largest such lambda";
  // Within the target, and just: the noisier half at 64 and the other at 16
  // (1.4e-3 and 6.3e-4, mean 1.02e-3) misses it, 64 and 32 meets it.
  EXPECT_NEAR(predictedError(halves, lambda, doubling), (0.01 / 32 + 0.09 / 64) / 2, 1e-15);
  EXPECT_EQ(allowanceFor({{32, 100.0}}, 1e-3, doubling), 0.0) << "out of reach: every half to the cap";
  EXPECT_EQ(predictedError({{32, 100.0}}, 0.0, stopPoints(passSchedule(1000), 16)), 100.0 / 1000)
      << "the cap ends the schedule";
  EXPECT_GT(allowanceFor({{32, 1e-4}}, 1e-3, doubling), 1e-4 / (16.0 * 16.0)) << "met at the minimum";
  // A target-error job's finer schedule stops each half nearer what it
  // wants: 20 and 60 samples stop at 24 and 64.
  const std::vector<uint32_t> fine = stopPoints(passSchedule(1024, PassGrowth::Fine), 16);
  EXPECT_NEAR(predictedError(halves, 2.5e-5, fine), (0.01 / 24 + 0.09 / 64) / 2, 1e-15);
  // Choosing it from the tiles reads each half's variance off the other half.
  StoppingRule rule;
  rule.targetError = 1e-3;
  const std::vector<TileRect> rects = {{0, 0, 8, 8}, {8, 0, 16, 8}};
  std::vector<TileProgress> tiles = {TileProgress(rects[0]), TileProgress(rects[1])};
  tiles[0].blocks[0].latest[0] = tiles[0].blocks[0].latest[1] = float(0.01 / 16);
  tiles[1].blocks[0].latest[0] = tiles[1].blocks[0].latest[1] = float(0.09 / 16);
  chooseAllowance(rule, tiles, [&](size_t i) { return rects[i]; }, doubling);
  EXPECT_NEAR(rule.allowance[0], lambda, lambda * 1e-5);
  EXPECT_NEAR(rule.allowance[1], lambda, lambda * 1e-5);
}

// The allowance's predicted error sums over sorted halves in O(stops log
// halves); here against the sum taken half by half.
TEST(StoppingRule, ThePredictedErrorIsEachHalfsErrorAtItsStop) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::pair<double, double>> halves;
  for (int i = 0; i < 300; ++i) halves.emplace_back(1 + int(rng() % 40), std::pow(10.0, -4.0 + 4.0 * unit(rng)));
  const std::vector<uint32_t> stops = stopPoints(passSchedule(1000, PassGrowth::Fine), 16);
  for (double lambda : {0.0, 1e-9, 1e-7, 3e-6, 1e-4, 1.0}) {
    double error = 0.0, pixels = 0.0;
    for (const auto& [p, v] : halves) {
      uint32_t n = stops.back();
      for (uint32_t stop : stops)
        if (lambda > 0 && v <= lambda * double(stop) * stop) {
          n = stop;
          break;
        }
      error += p * v / n;
      pixels += p;
    }
    EXPECT_NEAR(predictedError(halves, lambda, stops), error / pixels, 1e-12 * error / pixels) << lambda;
  }
}

// The same blocks held by tiles of 8 or of 16 pixels: the same allowance,
// to the bit (the halves are summed in one order whatever the tiles).
TEST(StoppingRule, TheAllowanceIsTheSameBitsWhateverTilesHoldTheBlocks) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> latest(2 * 64);  // 64 blocks of a 64x64 image, two halves each
  for (float& l : latest) l = std::pow(10.0f, -5.0f + 3.0f * unit(rng));
  auto allowance = [&](int tileSize) {
    const std::vector<TileRect> tiles = tileGrid(64, 64, tileSize);
    std::vector<TileProgress> progress(tiles.begin(), tiles.end());
    for (size_t i = 0; i < tiles.size(); ++i)
      forEachDecisionBlock(tiles[i], [&](size_t b, const TileRect& r) {
        const size_t block = size_t(r.y0 / 8) * 8 + size_t(r.x0 / 8);
        for (int h = 0; h < 2; ++h) progress[i].blocks[b].latest[h] = latest[block * 2 + size_t(h)];
      });
    StoppingRule rule;
    rule.targetError = 1e-3;
    chooseAllowance(rule, progress, [&](size_t i) { return tiles[i]; },
                    stopPoints(passSchedule(1024, PassGrowth::Fine), rule.minSamples));
    return std::vector<double>{rule.allowance[0], rule.allowance[1]};
  };
  const std::vector<double> eight = allowance(8);
  EXPECT_GT(eight[0], 0.0);
  EXPECT_EQ(allowance(16), eight);
  EXPECT_EQ(allowance(32), eight);
  EXPECT_EQ(allowance(64), eight);
}

TEST(StoppingRule, ExpectsATileToStopWhereItsEstimateFallingAsOneOverNMeetsItsAllowance) {
  const std::vector<SampleRange> passes = passSchedule(1024);  // ends 1, 2, 4, ..., 1024
  StoppingRule rule;
  rule.targetError = 1e-3;
  const TileRect rect{0, 0, 8, 8};
  TileProgress t(rect);  // one block
  BlockProgress& block = t.blocks.at(0);
  EXPECT_EQ(expectedStop(block, rect, 0, passes, rule), 16u) << "nothing known: the minimum";
  t.rendered = 5;  // 16 samples
  // Before the allowance, n = s^2 / target:
  block.latest[0] = 3.5e-3f;  // half 1 decides on half 0's: 16 x 3.5 = 56 -> the pass ending at 64
  block.latest[1] = 1.5e-3f;  // half 0 on half 1's: 24 -> 32
  EXPECT_EQ(expectedStop(block, rect, 16, passes, rule), 64u) << "the tile goes on until its last half stops";
  block.active[1] = false;
  EXPECT_EQ(expectedStop(block, rect, 16, passes, rule), 32u);
  // With it, n = s / sqrt(lambda): s^2 = 16 x 1.5e-3 = 0.024, lambda 1e-6 -> 155 -> 256.
  rule.allowance[0] = rule.allowance[1] = 1e-6;
  EXPECT_EQ(expectedStop(block, rect, 16, passes, rule), 256u);
  rule.allowance[0] = rule.allowance[1] = -1.0;
  block.latest[1] = 1.0f;
  EXPECT_EQ(expectedStop(block, rect, 16, passes, rule), 1024u) << "capped by the schedule";
  EXPECT_EQ(expectedStop(block, rect, 16, passes, StoppingRule{}), 1024u) << "no target: the whole schedule";
  const std::vector<TileRect> rects = {{0, 0, 8, 8}, {8, 0, 16, 8}};
  const std::vector<TileProgress> tiles = {t, TileProgress(rects[1])};
  EXPECT_EQ(expectedStop(BlockProgress{}, TileRect{0, 0, 1, 1}, 0, passes, rule), 1024u)
      << "a 1x1 tile's half cannot stop: it runs to the cap";
  // Tile 0 has 1008 samples to go, tile 1 (not started) 16: over equal areas, 512 a pixel.
  EXPECT_DOUBLE_EQ(remainingSamples(tiles, [&](size_t i) { return rects[i]; }, passes, rule), 512.0);
}

std::unique_ptr<Scene> smallBox() {
  SceneBuilder b;
  Material white;
  white.kdFactor = Color(0.7f);
  Material light;
  light.kdFactor = Color(0.0f);
  light.emission = Color(12.0f);
  const uint32_t w = b.addMaterial(white), l = b.addMaterial(light);
  b.addQuad(vec3(-1, 0, 1), vec3(2, 0, 0), vec3(0, 0, -2), w);
  b.addQuad(vec3(-1, 0, -1), vec3(2, 0, 0), vec3(0, 2, 0), w);
  b.addQuad(vec3(-0.2f, 1.9f, -0.2f), vec3(0.4f, 0, 0), vec3(0, 0, 0.4f), l);
  b.addSphere(vec3(0.3f, 0.4f, -0.2f), 0.4f, w, 12);
  Camera cam;
  cam.position = vec3(0, 1, 3.5f);
  cam.yfov = 0.7f;
  b.setCamera(cam);
  return b.build();
}

RenderSettings targetSettings() {
  RenderSettings s;
  s.width = 40;
  s.height = 24;
  s.spp = 1024;
  s.seed = 5;
  s.stopping.targetError = 2e-3;
  return s;
}

TEST(TargetErrorRender, IsTheSameBitsOnAnyThreadsAndInAnyTileOrder) {
  const auto scene = smallBox();
  const RenderSettings s = targetSettings();
  RenderReport report;
  const Film one = renderImage(*scene, s, 8, 1, {}, nullptr, &report);
  const Film two = renderImage(*scene, s, 8, 2);
  EXPECT_EQ(one.sums(), two.sums());
  EXPECT_EQ(one.counts(), two.counts());
  EXPECT_EQ(report.reason, StopReason::TargetError);
  std::vector<uint32_t> counts = one.counts();
  std::sort(counts.begin(), counts.end());
  EXPECT_LT(counts.front(), counts.back()) << "the tiles should stop at different passes";
  EXPECT_LT(counts.back(), s.spp);

  // By hand, tile by tile in reverse order within each pass.
  const Camera camera = cameraFor(*scene, s);
  const std::vector<TileRect> tiles = tileGrid(s.width, s.height, 8);
  const std::vector<SampleRange> passes = passSchedule(s.spp, PassGrowth::Fine);
  Film manual(s.width, s.height, true);
  std::vector<TileProgress> progress(tiles.begin(), tiles.end());
  StoppingRule rule = s.stopping;
  for (size_t p = 0; p < passes.size(); ++p) {
    for (size_t i = tiles.size(); i-- > 0;) {
      if (!wantsPass(progress[i], passes.size())) continue;
      const TileResult r = renderTile(*scene, camera, s, tiles[i], passes[p]);
      applyPass(progress[i], tiles[i], manual.add(r, progress[i].countedNext()), passes[p].end, rule);
    }
    if (p == allowancePass(passes, rule)) {
      chooseAllowance(rule, progress, [&](size_t i) { return tiles[i]; }, stopPoints(passes, rule.minSamples));
      for (size_t i = 0; i < tiles.size(); ++i) decideStops(progress[i], tiles[i], passes[p].end, rule);
    }
  }
  EXPECT_EQ(manual.sums(), one.sums());
  EXPECT_EQ(manual.counts(), one.counts());
}

// Decisions are per 8x8 block of the image's grid and the allowance is
// summed in a canonical order: any tile size that is a multiple of 8 gives
// the same image, though its tiles hold several blocks that stop apart (and
// are then not rendered).
TEST(TargetErrorRender, IsTheSameBitsWithAnyTileSizeOfWholeBlocks) {
  const auto scene = smallBox();
  const RenderSettings s = targetSettings();
  RenderReport report;
  const Film eight = renderImage(*scene, s, 8, 2);
  const Film sixteen = renderImage(*scene, s, 16, 2, {}, nullptr, &report);
  EXPECT_EQ(renderImage(*scene, s, 24, 2).sums(), eight.sums());
  EXPECT_EQ(sixteen.sums(), eight.sums());
  EXPECT_EQ(sixteen.counts(), eight.counts());
  // Some 16-pixel tile holds blocks that stopped at different passes.
  bool apart = false;
  for (const TileRect& t : report.tiles)  // the same half of its left and right blocks
    for (int y = t.y0; y < t.y1 && t.width() == 16; ++y) apart = apart || sixteen.samples(t.x0, y) != sixteen.samples(t.x0 + 8, y);
  EXPECT_TRUE(apart) << "the blocks of a tile should stop apart";
}

// A task renders only the blocks its mask names: the others are zeros and
// cost no paths, the live ones are the whole tile's bits.
TEST(TargetErrorRender, OnlyTheLiveBlocksOfATileAreRendered) {
  const auto scene = smallBox();
  RenderSettings s = targetSettings();
  const Camera camera = cameraFor(*scene, s);
  const TileRect tile{8, 8, 24, 24};  // blocks 0 1 / 2 3
  const TileResult whole = renderTile(*scene, camera, s, tile, {0, 4});
  const TileResult live = renderLiveBlocks(*scene, camera, s, tile, {0, 4}, std::string(1, '\x05'));  // 0 and 2
  EXPECT_EQ(live.counters.paths, whole.counters.paths / 2);
  for (int y = tile.y0; y < tile.y1; ++y)
    for (int x = tile.x0; x < tile.x1; ++x) {
      const size_t i = (size_t(y - tile.y0) * 16 + size_t(x - tile.x0)) * 3;
      const bool isLive = x < 16;  // the left column of blocks
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(live.sum[i + k], isLive ? whole.sum[i + k] : 0.0);
        EXPECT_EQ(live.sumSquares[i + k], isLive ? whole.sumSquares[i + k] : 0.0);
      }
    }
  EXPECT_EQ(renderLiveBlocks(*scene, camera, s, tile, {0, 4}, "").sum, whole.sum) << "empty: every block";
}

TEST(TargetErrorRender, TheReportedEstimateIsTheTilesAndMeetsTheTarget) {
  const auto scene = smallBox();
  const RenderSettings s = targetSettings();
  RenderReport report;
  renderImage(*scene, s, 8, 0, {}, nullptr, &report);
  ASSERT_EQ(report.progress.size(), report.tiles.size());
  double sum = 0, pixels = 0;
  for (size_t i = 0; i < report.tiles.size(); ++i)
    forEachDecisionBlock(report.tiles[i], [&](size_t b, const TileRect& r) {
      for (int h = 0; h < 2; ++h) {
        sum += report.progress[i].blocks[b].error[h] * double(halfPixels(r, h));
        pixels += halfPixels(r, h);
      }
    });
  EXPECT_NEAR(report.errorEstimate, sum / pixels, 1e-9);
  // Each half stopped on the other's estimate: its own is near the target, not far above.
  EXPECT_LT(report.errorEstimate, 2.0 * s.stopping.targetError);
}

// The estimate against the true error, where the truth is known without a
// reference: inside a closed sphere whose walls emit 0.5 and reflect half,
// every pixel's radiance is 1 (furnace_test.cpp's case (b); the square of
// the tessellation's small bias is checked to be under 2% of the error).
// With i.i.d. samples the half-film estimate is unbiased: estimated / true
// within 0.85-1.18, about four standard deviations of the ratio over 4096
// gray pixels at a kurtosis of 3-5. With Sobol samples the difference of the
// two half-films overestimates by what stratification gains, and the bound is
// issue 15's: 0.67-1.5.
struct EstimateCase {
  SamplerKind sampler;
  uint32_t spp;
  double low, high;
  const char* name;
};

class ErrorEstimate : public ::testing::TestWithParam<EstimateCase> {};

TEST_P(ErrorEstimate, AgreesWithTheTrueErrorOfAKnownImage) {
  const EstimateCase& c = GetParam();
  SceneBuilder b;
  Material m;
  m.kdFactor = Color(0.5f);
  m.ksConstant = Color(0.0f);
  m.emission = Color(0.5f);
  m.doubleSided = false;
  b.addSphere(vec3(0.0f), 1.0f, b.addMaterial(m), 48, /*inward=*/true);
  Camera cam;
  cam.yfov = 1.2f;
  b.setCamera(cam);
  const auto scene = b.build();
  double estimated = 0.0, truth = 0.0;
  for (uint64_t seed : {11u, 12u}) {
    RenderSettings s;
    s.width = s.height = 64;
    s.spp = c.spp;
    s.seed = seed;
    s.sampler = c.sampler;
    RenderReport report;
    const Film film = renderImage(*scene, s, 32, 0, {}, nullptr, &report);
    ASSERT_GT(report.errorEstimate, 0.0);
    estimated += report.errorEstimate;
    const std::vector<float> mean = film.mean();
    double sq = 0.0, average = 0.0;
    for (float v : mean) {
      sq += (double(v) - 1.0) * (double(v) - 1.0) / (1.0 + 1e-2);
      average += v;
    }
    truth += sq / double(mean.size());
    average /= double(mean.size());
    EXPECT_LT((average - 1.0) * (average - 1.0), 0.02 * sq / double(mean.size())) << "the image is not 1 enough";
  }
  const double ratio = estimated / truth;
  EXPECT_GT(ratio, c.low) << c.name << ": estimated " << estimated / 2 << ", true " << truth / 2;
  EXPECT_LT(ratio, c.high) << c.name << ": estimated " << estimated / 2 << ", true " << truth / 2;
}

INSTANTIATE_TEST_SUITE_P(Samplers, ErrorEstimate,
                         ::testing::Values(EstimateCase{SamplerKind::Independent, 16, 0.85, 1.18, "independent_16"},
                                           EstimateCase{SamplerKind::Independent, 64, 0.85, 1.18, "independent_64"},
                                           EstimateCase{SamplerKind::Sobol, 16, 0.67, 1.5, "sobol_16"},
                                           EstimateCase{SamplerKind::Sobol, 64, 0.67, 1.5, "sobol_64"}),
                         [](const ::testing::TestParamInfo<EstimateCase>& i) { return std::string(i.param.name); });

// The unbiasedness of the rule, on synthetic tiles whose every pixel draws
// i.i.d. samples from one skewed distribution: 40 with probability 1/40,
// else 0 (mean 1, variance 39), the shape of a caustic or a firefly.
// Stopping a half on its own estimate stops it where its own samples look
// converged, and a pixel whose last pass found a bright sample looks so (its
// squared mean, which the estimate divides by, rose with it): its mean comes
// out biased. Stopping it on the other half's estimate and allowance does not
// look at its own samples. 64 replicates of an image of 64 tiles of 8x8; z
// from the spread of the replicates' means.
constexpr double kSyntheticTarget = 0.2;  // about 28 samples a pixel
constexpr uint64_t kSyntheticOdds = 40;

struct SyntheticImage {
  double mean = 0, samplesPerPixel = 0;
};

SyntheticImage syntheticImage(uint64_t seed, bool decideOnOwnHalf, double target) {
  constexpr int kTile = 8, kTilesPerSide = 8, kSize = kTile * kTilesPerSide;
  const std::vector<TileRect> tiles = tileGrid(kSize, kSize, kTile);
  const std::vector<SampleRange> passes = passSchedule(1024, PassGrowth::Fine);
  StoppingRule rule;
  rule.targetError = target;
  Film film(kSize, kSize, true);
  std::vector<TileProgress> progress(tiles.begin(), tiles.end());
  for (size_t p = 0; p < passes.size(); ++p) {
    for (size_t i = 0; i < tiles.size(); ++i) {
      if (!wantsPass(progress[i], passes.size())) continue;
      TileResult r;
      r.rect = tiles[i];
      r.samples = passes[p];
      for (int y = r.rect.y0; y < r.rect.y1; ++y)
        for (int x = r.rect.x0; x < r.rect.x1; ++x) {
          // A pixel's samples depend only on (seed, pixel, sample index), as the renderer's do.
          double sum = 0, sumSq = 0;
          for (uint32_t k = r.samples.begin; k < r.samples.end; ++k) {
            const uint64_t h = mix64(seed * 0x9e3779b97f4a7c15ull ^ mix64((uint64_t(y * kSize + x) << 32) | k));
            const double v = (h % kSyntheticOdds) == 0 ? double(kSyntheticOdds) : 0.0;
            sum += v;
            sumSq += v * v;
          }
          for (int c = 0; c < 3; ++c) {
            r.sum.push_back(sum);
            r.sumSquares.push_back(sumSq);
          }
        }
      const std::vector<PassError> e = film.add(r, progress[i].countedNext());
      if (!decideOnOwnHalf) {
        applyPass(progress[i], tiles[i], e, passes[p].end, rule);
        continue;
      }
      // The tempting rule: each half on its own estimate (its allowance too).
      std::vector<PassError> own = e;
      for (PassError& o : own) {
        std::swap(o.sum[0], o.sum[1]);
        std::swap(o.terms[0], o.terms[1]);
      }
      applyPass(progress[i], tiles[i], own, passes[p].end, rule);
    }
    if (p == allowancePass(passes, rule)) {
      chooseAllowance(rule, progress, [&](size_t i) { return tiles[i]; }, stopPoints(passes, rule.minSamples));
      for (size_t i = 0; i < tiles.size(); ++i) decideStops(progress[i], tiles[i], passes[p].end, rule);
    }
  }
  SyntheticImage out;
  const std::vector<float> m = film.mean();
  for (size_t i = 0; i < m.size(); i += 3) out.mean += m[i];
  out.mean /= double(m.size() / 3);
  for (uint32_t c : film.counts()) out.samplesPerPixel += c;
  out.samplesPerPixel /= double(film.counts().size());
  return out;
}

double zOfReplicates(bool decideOnOwnHalf, double& samplesPerPixel, double target = kSyntheticTarget) {
  constexpr int kReplicates = 64;
  double sum = 0, sumSq = 0;
  samplesPerPixel = 0;
  for (int r = 0; r < kReplicates; ++r) {
    const SyntheticImage img = syntheticImage(uint64_t(1000 + r), decideOnOwnHalf, target);
    sum += img.mean;
    sumSq += img.mean * img.mean;
    samplesPerPixel += img.samplesPerPixel / kReplicates;
  }
  const double mean = sum / kReplicates;
  const double var = (sumSq - kReplicates * mean * mean) / (kReplicates - 1);
  return (mean - 1.0) / std::sqrt(var / kReplicates);
}

TEST(TargetErrorRender, StoppingOnTheOtherHalfLeavesTheMeanUnbiased) {
  double spp = 0;
  const double z = zOfReplicates(false, spp);
  // 4 sigma: two-sided p = 6e-5 for an unbiased rule.
  EXPECT_LT(std::abs(z), 4.0) << "mean samples per pixel " << spp;
  EXPECT_GT(spp, 20.0) << "the target should need more than the minimum";
  EXPECT_LT(spp, 1000.0) << "the target should be met before the cap";
  double ownSpp = 0;
  const double ownZ = zOfReplicates(true, ownSpp);
  // The control: the same test finds the bias of stopping on a half's own samples.
  EXPECT_GT(std::abs(ownZ), 6.0) << "deciding on the half's own estimate should be biased (z " << ownZ << ")";
}

}  // namespace
}  // namespace tessera
