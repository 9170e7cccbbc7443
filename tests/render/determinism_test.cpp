// Determinism (render.h, film.h, CONTRACT "Guarantees"): a sample is a pure
// function of (seed, pixel, sample index, dimension) and every pixel sums its
// passes in one order, so the image is the same bits whatever the thread
// count, the tile size, the tile order, and whether it was rendered in one
// call or tile by tile and pass by pass; its EXR holds the same pixel bits.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "render/image_io.h"
#include "render/render.h"
#include "render/scene_builder.h"

namespace tessera {
namespace {

namespace fs = std::filesystem;

// Not square and not a multiple of the tile sizes: edge tiles are partial.
constexpr int kWidth = 40, kHeight = 24;
constexpr uint32_t kSpp = 6;  // passes of 1, 1, 2, 2 samples

// Everything the integrator can meet: an open box with an area light, a
// glossy sphere, a point light and a sky.
std::unique_ptr<Scene> busyScene() {
  SceneBuilder b;
  Material white;
  white.kdFactor = Color(0.7f);
  Material red;
  red.kdFactor = Color(0.7f, 0.2f, 0.2f);
  Material glossy;
  glossy.kdFactor = Color(0.2f);
  glossy.ksConstant = Color(0.6f);
  glossy.exponent = 50.0f;
  Material light;
  light.kdFactor = Color(0.0f);
  light.emission = Color(8.0f, 7.0f, 6.0f);
  const uint32_t w = b.addMaterial(white), r = b.addMaterial(red), g = b.addMaterial(glossy),
                 l = b.addMaterial(light);
  b.addQuad(vec3(-1, 0, 1), vec3(2, 0, 0), vec3(0, 0, -2), w);   // floor
  b.addQuad(vec3(-1, 0, -1), vec3(2, 0, 0), vec3(0, 2, 0), w);   // back wall
  b.addQuad(vec3(-1, 0, 1), vec3(0, 0, -2), vec3(0, 2, 0), r);   // left wall
  b.addQuad(vec3(-0.3f, 1.9f, -0.3f), vec3(0.6f, 0, 0), vec3(0, 0, 0.6f), l);  // facing down
  b.addSphere(vec3(0.3f, 0.4f, -0.2f), 0.4f, g, 16);
  PunctualLight p;
  p.position = vec3(0.6f, 1.2f, 0.5f);
  p.intensity = Color(1.0f, 2.0f, 3.0f);
  b.addPunctualLight(p);
  b.setEnvironment(Environment::constant(Color(0.2f, 0.3f, 0.4f)));
  Camera cam;
  cam.position = vec3(0, 1, 3.5f);
  cam.yfov = 0.7f;
  b.setCamera(cam);
  return b.build();
}

RenderSettings settingsFor(SamplerKind sampler, uint64_t seed = 42) {
  RenderSettings s;
  s.width = kWidth;
  s.height = kHeight;
  s.spp = kSpp;
  s.seed = seed;
  s.sampler = sampler;
  return s;
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Films equal bit for bit: sums, sums of squares, counts and the mean.
void expectSameFilm(const Film& a, const Film& b, const std::string& what) {
  ASSERT_EQ(a.width(), b.width()) << what;
  ASSERT_EQ(a.height(), b.height()) << what;
  EXPECT_TRUE(sameBits(a.sums(), b.sums())) << what << ": sums differ";
  EXPECT_TRUE(sameBits(a.sumSquares(), b.sumSquares())) << what << ": sums of squares differ";
  EXPECT_TRUE(sameBits(a.counts(), b.counts())) << what << ": counts differ";
  EXPECT_TRUE(sameBits(a.mean(), b.mean())) << what << ": means differ";
  EXPECT_EQ(a.nonFinite(), b.nonFinite()) << what;
}

std::string samplerLabel(SamplerKind k) { return k == SamplerKind::Sobol ? "sobol" : "independent"; }

// A fresh directory under $TESSERA_TEST_TMP (or /tmp), removed again however the test ends.
struct ScratchDirectory {
  fs::path path;
  ScratchDirectory() {
    const char* env = std::getenv("TESSERA_TEST_TMP");
    const fs::path base = env && *env ? fs::path(env) : fs::path("/tmp");
    path = base / ("determinism_test_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~ScratchDirectory() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

class Determinism : public ::testing::TestWithParam<SamplerKind> {};

TEST_P(Determinism, SameBitsForAnyThreadCountAndTileSize) {
  const auto scene = busyScene();
  const RenderSettings s = settingsFor(GetParam());
  PathCounters first{};
  const Film reference = renderImage(*scene, s, 8, 1, {}, &first);
  EXPECT_EQ(reference.minSamples(), kSpp);
  EXPECT_EQ(first.paths, uint64_t(kWidth) * kHeight * kSpp);
  for (int threads : {1, 2})
    for (int tile : {8, 16, 64}) {
      PathCounters counters{};
      const Film film = renderImage(*scene, s, tile, threads, {}, &counters);
      const std::string what = samplerLabel(GetParam()) + ", " + std::to_string(threads) + " thread(s), tile " +
                               std::to_string(tile);
      expectSameFilm(film, reference, what);
      EXPECT_EQ(counters.paths, first.paths) << what;
      EXPECT_EQ(counters.rays.intersect, first.rays.intersect) << what;
      EXPECT_EQ(counters.rays.occluded, first.rays.occluded) << what;
    }
}

TEST_P(Determinism, PassByPassTileByTileAccumulationEqualsRenderImage) {
  const auto scene = busyScene();
  const RenderSettings s = settingsFor(GetParam());
  std::vector<Film> previews;
  const Film whole = renderImage(*scene, s, 16, 2, [&](const Film& f, const RenderProgress&) { previews.push_back(f); });

  const std::vector<SampleRange> passes = passSchedule(kSpp);
  ASSERT_EQ(passes.size(), 4u);
  EXPECT_EQ(passes[0].begin, 0u);
  EXPECT_EQ(passes[0].end, 1u);
  EXPECT_EQ(passes[1].end, 2u);
  EXPECT_EQ(passes[2].end, 4u);
  EXPECT_EQ(passes[3].end, kSpp);
  ASSERT_EQ(previews.size(), passes.size());

  // Another tile size, tiles in reverse order.
  const Camera camera = scene->cameraFor(kWidth, kHeight);
  std::vector<TileRect> tiles = tileGrid(kWidth, kHeight, 12);
  std::reverse(tiles.begin(), tiles.end());
  Film manual(kWidth, kHeight);
  for (size_t p = 0; p < passes.size(); ++p) {
    for (const TileRect& t : tiles) manual.add(renderTile(*scene, camera, s, t, passes[p]));
    expectSameFilm(manual, previews[p], "after pass " + std::to_string(p));
  }
  expectSameFilm(manual, whole, samplerLabel(GetParam()) + ", tile by tile");
}

TEST_P(Determinism, ExrFilesHoldTheSamePixelBits) {
  const auto scene = busyScene();
  const RenderSettings s = settingsFor(GetParam());
  const ScratchDirectory scratch;
  const fs::path& dir = scratch.path;
  std::vector<fs::path> files;
  std::vector<float> firstMean;
  for (int threads : {1, 2})
    for (int tile : {8, 16, 64}) {
      const Film film = renderImage(*scene, s, tile, threads);
      if (firstMean.empty()) firstMean = film.mean();
      const fs::path path =
          dir / (samplerLabel(GetParam()) + "_t" + std::to_string(threads) + "_tile" + std::to_string(tile) + ".exr");
      writeExr(path.string(), film.toExr(true));
      files.push_back(path);
    }
  const FloatImage first = readImageFile(files[0].string());
  ASSERT_EQ(first.width, kWidth);
  ASSERT_EQ(first.height, kHeight);
  ASSERT_EQ(first.channels, 7);  // R, G, B, variance.R, variance.G, variance.B, samples
  // The EXR's RGB is the film's mean, exactly (32-bit float, lossless).
  for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p)
    for (int k = 0; k < 3; ++k) {
      const float a = first.pixels[p * 7 + k], b = firstMean[p * 3 + k];
      ASSERT_EQ(std::memcmp(&a, &b, sizeof(float)), 0) << "pixel " << p << " channel " << k;
    }
  // One of the other channels (the reader orders them R, G, B, then by name) is the sample count.
  int samplesChannel = -1;
  for (int c = 3; c < 7 && samplesChannel < 0; ++c) {
    bool all = true;
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) all = all && first.pixels[p * 7 + c] == float(kSpp);
    if (all) samplesChannel = c;
  }
  EXPECT_GE(samplesChannel, 3) << "no channel holds the sample count " << kSpp;
  for (size_t i = 1; i < files.size(); ++i) {
    const FloatImage img = readImageFile(files[i].string());
    EXPECT_EQ(img.channels, first.channels);
    EXPECT_TRUE(sameBits(img.pixels, first.pixels)) << files[i] << " differs from " << files[0];
  }
}

TEST_P(Determinism, TheSeedAndTheSamplerChangeTheImage) {
  // The checks above would pass for a renderer that ignored its samples; this one would not.
  const auto scene = busyScene();
  const Film a = renderImage(*scene, settingsFor(GetParam(), 42), 16, 2);
  const Film b = renderImage(*scene, settingsFor(GetParam(), 43), 16, 2);
  const SamplerKind other = GetParam() == SamplerKind::Sobol ? SamplerKind::Independent : SamplerKind::Sobol;
  const Film c = renderImage(*scene, settingsFor(other, 42), 16, 2);
  EXPECT_FALSE(sameBits(a.sums(), b.sums()));
  EXPECT_FALSE(sameBits(a.sums(), c.sums()));
  size_t differing = 0;
  for (size_t i = 0; i < a.sums().size(); ++i) differing += a.sums()[i] != b.sums()[i];
  // Pixels that see only the sky are exact whatever the seed; the box's are noisy.
  EXPECT_GT(differing, a.sums().size() / 4) << "the pixels of the box should change with the seed";
}

INSTANTIATE_TEST_SUITE_P(Samplers, Determinism, ::testing::Values(SamplerKind::Sobol, SamplerKind::Independent),
                         [](const auto& info) { return samplerLabel(info.param); });

}  // namespace
}  // namespace tessera
