#pragma once
// The render API: one function renders a tile rectangle over a sample range
// and returns per-pixel sums and sums of squares. A whole image is every tile
// of every pass of passSchedule(spp), accumulated in that order into a Film,
// so the offline render, any thread count, any tile size and the distributed
// service produce the same bits (a target-error render's, any tile size that
// is a multiple of 8: it decides per 8x8 block).
#include <atomic>
#include <cstdint>
#include <string>
#include <functional>
#include <optional>
#include <vector>

#include "adaptive_sampling.h"
#include "film.h"
#include "integrator.h"
#include "sampler.h"
#include "scene.h"
#include "tiling.h"

namespace tessera {

// A camera given by the job (or the CLI) instead of the scene's.
struct CameraOverride {
  vec3 position{0.0f}, lookAt{0, 0, -1}, up{0, 1, 0};
  float yfovDeg = 45.0f;
};

struct RenderSettings {
  std::optional<CameraOverride> camera;
  int width = 512, height = 512;
  uint32_t spp = 64;
  uint64_t seed = 0;
  SamplerKind sampler = SamplerKind::Sobol;
  IntegratorSettings integrator;
  // spp is the cap when the rule has a target (adaptive_sampling.h).
  StoppingRule stopping;
  // Seconds of rendering after which no tile starts another pass (0: none).
  // The one setting whose image depends on the machine: where it stops
  // depends on how fast the passes ran.
  double timeLimitSeconds = 0.0;
};

// The override if there is one, else the scene's camera (or one framing its bounds).
Camera cameraFor(const Scene& scene, const RenderSettings& settings);

TileResult renderTile(const Scene& scene, const Camera& camera, const RenderSettings& settings, const TileRect& rect,
                      SampleRange samples);

// The tile rendered block by block (tiling.h's decision blocks, in parallel
// in the caller's task arena), only the blocks live in `liveBlocks`
// (adaptive_sampling.h's liveBlockMask; empty: all): in each live block the
// bits of renderTile(tile), zeros elsewhere. What a task renders. Stops
// early, its result incomplete, once `canceled` (if given) is set.
TileResult renderLiveBlocks(const Scene& scene, const Camera& camera, const RenderSettings& settings,
                            const TileRect& tile, SampleRange samples, const std::string& liveBlocks,
                            const std::atomic<bool>* canceled = nullptr);

struct RenderProgress {
  size_t passIndex, passCount;
  uint32_t samplesDone;     // samples per pixel of the tiles still rendering
  double errorEstimate;     // imageErrorEstimate; negative before the second pass
  size_t tilesActive;       // tiles that want another pass
};

// What renderImage did, beyond the film.
struct RenderReport {
  std::vector<TileRect> tiles;
  std::vector<TileProgress> progress;  // per tile
  StopReason reason = StopReason::Samples;
  double errorEstimate = -1.0;
};

// Renders every pass on `threads` threads (0 = all cores), each tile until
// the stopping rule stops it. `counters`, if given, receives the rays and
// paths traced; `report` the tiles' progress and why the render stopped.
Film renderImage(const Scene& scene, const RenderSettings& settings, int tileSize, int threads,
                 const std::function<void(const Film&, const RenderProgress&)>& onPass = {},
                 PathCounters* counters = nullptr, RenderReport* report = nullptr);

}  // namespace tessera
