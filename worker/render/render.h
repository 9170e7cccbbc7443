#pragma once
// The render API: one function renders a tile rectangle over a sample range
// and returns per-pixel sums and sums of squares. A whole image is every tile
// of every pass of passSchedule(spp), accumulated in that order into a Film,
// so the offline render, any thread count, any tile size and the distributed
// service produce the same bits.
#include <cstdint>
#include <functional>
#include <vector>

#include "film.h"
#include "integrator.h"
#include "sampler.h"
#include "scene.h"

namespace tessera {

struct RenderSettings {
  int width = 512, height = 512;
  uint32_t spp = 64;
  uint64_t seed = 0;
  SamplerKind sampler = SamplerKind::Sobol;
  IntegratorSettings integrator;
};

struct TileRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // half-open [x0, x1) x [y0, y1)
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  size_t pixelCount() const { return size_t(width()) * size_t(height()); }
};

struct SampleRange {
  uint32_t begin = 0, end = 0;  // sample indices [begin, end)
  uint32_t count() const { return end - begin; }
};

struct TileResult {
  TileRect rect;
  SampleRange samples;
  std::vector<double> sum, sumSquares;  // 3 per pixel, row-major within the tile
  uint64_t nonFinite = 0;               // samples dropped because they were NaN or Inf
  PathCounters counters;
};

// Progressive passes of 1, 1, 2, 4, 8, ... samples per pixel (the last one cut
// to reach spp): a whole-image preview exists after the first sample.
std::vector<SampleRange> passSchedule(uint32_t spp);
std::vector<TileRect> tileGrid(int width, int height, int tileSize);

TileResult renderTile(const Scene& scene, const Camera& camera, const RenderSettings& settings, const TileRect& rect,
                      SampleRange samples);

struct RenderProgress {
  size_t passIndex, passCount;
  uint32_t samplesDone;
};

// Renders every pass on `threads` threads (0 = all cores).
// `counters`, if given, receives the rays and paths traced.
Film renderImage(const Scene& scene, const RenderSettings& settings, int tileSize, int threads,
                 const std::function<void(const Film&, const RenderProgress&)>& onPass = {},
                 PathCounters* counters = nullptr);

}  // namespace tessera
