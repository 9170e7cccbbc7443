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
#include "tiling.h"

namespace tessera {

struct RenderSettings {
  int width = 512, height = 512;
  uint32_t spp = 64;
  uint64_t seed = 0;
  SamplerKind sampler = SamplerKind::Sobol;
  IntegratorSettings integrator;
};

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
