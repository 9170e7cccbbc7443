#include "render.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "errors.h"
#include "path_wave.h"

namespace tessera {

namespace {

// Paths per wave: enough that packets stay full until the last few vertices
// of the longest paths, few enough that the wave's states stay in cache.
constexpr size_t kWaveSize = 256;
// The relative error's floor, as relMSE = mean((x - ref)^2 / (ref^2 + 0.01)) has it.
constexpr double kRelativeErrorFloor = 0.01;

}  // namespace

namespace {

// The paths of a tile over one sample range, in the order (pixel, sample
// index), cut into waves; each wave's radiance is accumulated in that same
// order, so the sums do not depend on the wave size (nor on a range being
// cut in two: each pixel still gets its samples in index order).
struct TileTracer {
  const Scene& scene;
  const RenderSettings& settings;
  const TileRect& rect;
  ImagePlane plane;
  TileResult& out;

  // Image coordinates of the tile's pixel number `local` (row-major in the tile).
  glm::ivec2 imagePixel(size_t local) const {
    return glm::ivec2(rect.x0 + int(local % size_t(rect.width())), rect.y0 + int(local / size_t(rect.width())));
  }

  // Samples [begin, end) of every pixel. q (or null: 1) is per pixel; a
  // pilot also fills records (per pixel and sample) and the luminance of each sample.
  void trace(uint32_t begin, uint32_t end, const float* q, TechniqueRecord* records, float* sampleLuminance) {
    const uint32_t spp = end - begin;
    const size_t total = rect.pixelCount() * spp;
    std::vector<PathState> paths;
    std::vector<Sampler> samplers;
    // The seeds of the wave's pixels only (at most one per path): a tile may
    // be the whole image. Never reallocated while the samplers refer to them.
    std::vector<PixelSampler> pixelSamplers;
    paths.reserve(std::min(total, kWaveSize));
    samplers.reserve(std::min(total, kWaveSize));
    pixelSamplers.reserve(std::min(total, kWaveSize));
    for (size_t first = 0; first < total; first += kWaveSize) {
      const size_t count = std::min(kWaveSize, total - first);
      paths.clear();
      samplers.clear();
      pixelSamplers.clear();
      const size_t firstPixel = first / spp, lastPixel = (first + count - 1) / spp;
      for (size_t local = firstPixel; local <= lastPixel; ++local) {
        const glm::ivec2 p = imagePixel(local);
        pixelSamplers.emplace_back(settings.sampler, settings.seed,
                                   uint32_t(p.y) * uint32_t(settings.width) + uint32_t(p.x));
      }
      for (size_t j = first; j < first + count; ++j)
        samplers.emplace_back(pixelSamplers[j / spp - firstPixel], begin + uint32_t(j % spp));
      // The camera rays' pixel jitter, the first pair of every sample.
      Sampler* wave[kWaveSize];
      for (size_t i = 0; i < count; ++i) wave[i] = &samplers[i];
      Sampler::computeAhead(wave, int(count), 1);
      for (size_t j = first; j < first + count; ++j) {
        const glm::ivec2 p = imagePixel(j / spp);
        const vec2 jitter = samplers[j - first].get2D();
        PathState& path = paths.emplace_back(plane.ray(float(p.x) + jitter.x, float(p.y) + jitter.y));
        if (q) path.lightSampleProbability = q[j / spp];
        if (records) path.record = &records[j];
      }
      traceWave(scene, settings.integrator, paths.data(), samplers.data(), count, out.counters);
      for (size_t j = first; j < first + count; ++j) {
        const Color& L = paths[j - first].radiance;
        if (!isFinite(L)) {
          ++out.nonFinite;  // a bug to find, never accumulated
          if (sampleLuminance) sampleLuminance[j] = 0.0f;
          continue;
        }
        if (sampleLuminance) sampleLuminance[j] = luminance(L);
        const size_t o = (j / spp) * 3;
        for (int k = 0; k < 3; ++k) {
          out.sum[o + k] += double(L[k]);
          out.sumSquares[o + k] += double(L[k]) * double(L[k]);
        }
      }
    }
  }

  // The pilot (technique_allocation.h): the first kAllocationPilot samples
  // at q = 1, and from them a q per pixel, shared by its block.
  std::vector<float> pilotAndChoose(uint32_t begin) {
    const size_t pixels = rect.pixelCount();
    constexpr uint32_t n = kAllocationPilot;
    std::vector<TechniqueRecord> records(pixels * n);
    std::vector<float> sampleLuminance(pixels * n);
    trace(begin, begin + n, nullptr, records.data(), sampleLuminance.data());

    // Blocks aligned to the image grid, clipped to the tile.
    const int bx0 = rect.x0 / kAllocationBlock, by0 = rect.y0 / kAllocationBlock;
    const int bw = (rect.x1 - 1) / kAllocationBlock - bx0 + 1, bh = (rect.y1 - 1) / kAllocationBlock - by0 + 1;
    std::vector<BlockPilot> blocks(size_t(bw) * size_t(bh));
    const bool deltaLights = !scene.punctualLights.empty();
    auto blockOf = [&](size_t local) {
      const glm::ivec2 p = imagePixel(local);
      return size_t(p.y / kAllocationBlock - by0) * size_t(bw) + size_t(p.x / kAllocationBlock - bx0);
    };
    for (size_t local = 0; local < pixels; ++local) {
      BlockPilot& b = blocks[blockOf(local)];
      b.samples = n;
      b.deltaLights = deltaLights;
      double mean = 0.0, squares = 0.0;
      for (uint32_t i = 0; i < n; ++i) {
        mean += sampleLuminance[local * n + i];
        squares += double(sampleLuminance[local * n + i]) * sampleLuminance[local * n + i];
      }
      mean /= n;
      // Each pixel's variance counts as relMSE counts it: relative to its
      // value, so that dark pixels are not sacrificed to bright ones.
      const double weight = 1.0 / (mean * mean + kRelativeErrorFloor);
      b.variance += weight * std::max(0.0, (squares - n * mean * mean) / (n - 1));
      for (uint32_t i = 0; i < n; ++i) {
        const TechniqueRecord& r = records[local * n + i];
        for (int c = 0; c < kAllocationCandidates; ++c) b.moment[size_t(c)] += weight * r.moment[size_t(c)];
        b.extensions += r.extensions;
        b.shadowRays += r.shadowRays;
      }
    }
    std::vector<float> q(pixels);
    std::vector<float> blockQ(blocks.size());
    for (size_t i = 0; i < blocks.size(); ++i) blockQ[i] = chooseLightSampleProbability(blocks[i]);
    for (size_t local = 0; local < pixels; ++local) q[local] = blockQ[blockOf(local)];
    return q;
  }
};

}  // namespace

TileResult renderTile(const Scene& scene, const Camera& camera, const RenderSettings& settings, const TileRect& rect,
                      SampleRange samples) {
  TileResult out;
  out.rect = rect;
  out.samples = samples;
  out.sum.assign(rect.pixelCount() * 3, 0.0);
  out.sumSquares.assign(out.sum.size(), 0.0);
  if (samples.end <= samples.begin) return out;
  TileTracer tracer{scene, settings, rect, camera.imagePlane(settings.width, settings.height), out};
  const bool adaptive = settings.integrator.strategy == Strategy::Mis &&
                        settings.integrator.allocation == MisAllocation::Adaptive && !scene.lights().empty() &&
                        samples.count() >= kAllocationMinRange;
  if (!adaptive) {
    tracer.trace(samples.begin, samples.end, nullptr, nullptr, nullptr);
    return out;
  }
  const std::vector<float> q = tracer.pilotAndChoose(samples.begin);
  tracer.trace(samples.begin + kAllocationPilot, samples.end, q.data(), nullptr, nullptr);
  return out;
}

TileResult renderLiveBlocks(const Scene& scene, const Camera& camera, const RenderSettings& settings,
                            const TileRect& tile, SampleRange samples, const std::string& liveBlocks,
                            const std::atomic<bool>* canceled) {
  // The allocation's pilot decides per block of the same grid: each block
  // renders as it would inside the whole tile.
  static_assert(kDecisionBlock == kAllocationBlock, "a block's pilot must be the block rendered");
  const std::vector<TileRect> blocks = imageBlocks(tile, kDecisionBlock);
  std::vector<TileResult> parts(blocks.size());
  tbb::parallel_for(size_t(0), blocks.size(), [&](size_t i) {
    if (!blockIsLive(liveBlocks, i) || (canceled && canceled->load(std::memory_order_relaxed))) return;
    parts[i] = renderTile(scene, camera, settings, blocks[i], samples);
  });
  TileResult out;
  out.rect = tile;
  out.samples = samples;
  out.sum.assign(tile.pixelCount() * 3, 0.0);
  out.sumSquares.assign(out.sum.size(), 0.0);
  for (size_t i = 0; i < blocks.size(); ++i) {
    const TileRect& block = blocks[i];
    const TileResult& r = parts[i];
    if (r.sum.empty()) continue;  // not live
    for (int y = block.y0; y < block.y1; ++y)
      for (int x = block.x0; x < block.x1; ++x) {
        const size_t from = (size_t(y - block.y0) * size_t(block.width()) + size_t(x - block.x0)) * 3;
        const size_t to = (size_t(y - tile.y0) * size_t(tile.width()) + size_t(x - tile.x0)) * 3;
        for (int k = 0; k < 3; ++k) {
          out.sum[to + size_t(k)] = r.sum[from + size_t(k)];
          out.sumSquares[to + size_t(k)] = r.sumSquares[from + size_t(k)];
        }
      }
    out.nonFinite += r.nonFinite;
    out.counters.paths += r.counters.paths;
    out.counters.rays.intersect += r.counters.rays.intersect;
    out.counters.rays.occluded += r.counters.rays.occluded;
  }
  return out;
}

Camera cameraFor(const Scene& scene, const RenderSettings& settings) {
  if (settings.camera) {
    const Camera c = Camera::lookAt(settings.camera->position, settings.camera->lookAt, settings.camera->up,
                                    settings.camera->yfovDeg * kPi / 180.0f);
    // Checked here, not only where the numbers are parsed: positions that
    // differ as doubles can coincide as floats, and a NaN ray aborts Embree.
    if (!c.isUsable())
      throw InputError("camera", "the camera override is degenerate in single precision (position and look-at "
                                 "coincide, or a coordinate lies beyond +-1e15)");
    return c;
  }
  const Camera c = scene.cameraFor(settings.width, settings.height);
  if (!c.isUsable()) throw InputError("scene", "the scene is too large to frame with the default camera; give it a camera");
  return c;
}

Film renderImage(const Scene& scene, const RenderSettings& settings, int tileSize, int threads,
                 const std::function<void(const Film&, const RenderProgress&)>& onPass, PathCounters* counters,
                 RenderReport* report) {
  const Camera camera = cameraFor(scene, settings);
  const std::vector<TileRect> tiles = tileGrid(settings.width, settings.height, tileSize);
  StoppingRule rule = settings.stopping;
  const std::vector<SampleRange> passes =
      passSchedule(settings.spp, rule.adaptive() ? PassGrowth::Fine : PassGrowth::Doubling);
  const size_t choosingPass = rule.adaptive() ? allowancePass(passes, rule) : SIZE_MAX;
  Film film(settings.width, settings.height, rule.adaptive());
  std::vector<TileProgress> progress;
  for (const TileRect& t : tiles) progress.emplace_back(t);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  const auto start = std::chrono::steady_clock::now();
  auto outOfTime = [&] {
    return settings.timeLimitSeconds > 0.0 &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= settings.timeLimitSeconds;
  };
  bool timedOut = false;
  // Each tile goes into the film as soon as it is done: within a pass every
  // pixel gets exactly one addition, so the order of the tiles does not
  // change the bits, and no pass's worth of tile buffers is held at once.
  std::mutex filmMutex;
  for (size_t p = 0; p < passes.size() && !timedOut; ++p) {
    std::vector<size_t> wanted;
    for (size_t i = 0; i < tiles.size(); ++i)
      if (wantsPass(progress[i], passes.size())) wanted.push_back(i);
    if (wanted.empty()) break;
    arena.execute([&] {
      tbb::parallel_for(size_t(0), wanted.size(), [&](size_t w) {
        const size_t i = wanted[w];
        // A tile that does not start this pass stays where it is: its
        // passes must follow each other, so it starts no later one either.
        if (outOfTime()) {
          const std::lock_guard<std::mutex> lock(filmMutex);
          timedOut = true;
          return;
        }
        // A target-error tile renders only its blocks that go on (the same
        // bits as the whole tile where all do: each pixel's samples are its own).
        const std::string live = rule.adaptive() ? liveBlockMask(progress[i]) : std::string();
        const TileResult r = live.empty() ? renderTile(scene, camera, settings, tiles[i], passes[p])
                                          : renderLiveBlocks(scene, camera, settings, tiles[i], passes[p], live);
        const std::lock_guard<std::mutex> lock(filmMutex);
        applyPass(progress[i], tiles[i], film.add(r, progress[i].countedNext()), passes[p].end, rule);
        if (counters) {
          counters->paths += r.counters.paths;
          counters->rays.intersect += r.counters.rays.intersect;
          counters->rays.occluded += r.counters.rays.occluded;
        }
      });
    });
    if (p == choosingPass && !timedOut) {
      // Every tile has its first minSamples: the allowance, then that pass's decisions.
      chooseAllowance(rule, progress, [&](size_t i) { return tiles[i]; }, stopPoints(passes, rule.minSamples));
      for (size_t i = 0; i < tiles.size(); ++i) decideStops(progress[i], tiles[i], passes[p].end, rule);
    }
    if (onPass) {
      size_t active = 0;
      for (const TileProgress& t : progress) active += wantsPass(t, passes.size()) ? 1 : 0;
      onPass(film, RenderProgress{p, passes.size(), passes[p].end, imageErrorEstimate(progress, [&](size_t i) { return tiles[i]; }), active});
    }
  }
  if (report) {
    // Every tile stopped by the rule, or some ran to the cap (or the clock ran out).
    const bool allMet = rule.adaptive() && everyBlockMetTheTarget(progress, [&](size_t i) { return tiles[i]; });
    report->reason = timedOut ? StopReason::TimeLimit : allMet ? StopReason::TargetError : StopReason::Samples;
    report->errorEstimate = imageErrorEstimate(progress, [&](size_t i) { return tiles[i]; });
    report->tiles = tiles;
    report->progress = std::move(progress);
  }
  return film;
}

}  // namespace tessera
