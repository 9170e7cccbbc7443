#include "render.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

namespace tessera {

TileResult renderTile(const Scene& scene, const Camera& camera, const RenderSettings& settings, const TileRect& rect,
                      SampleRange samples) {
  TileResult out;
  out.rect = rect;
  out.samples = samples;
  out.sum.assign(rect.pixelCount() * 3, 0.0);
  out.sumSquares.assign(out.sum.size(), 0.0);
  const ImagePlane plane = camera.imagePlane(settings.width, settings.height);
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      const uint32_t pixel = uint32_t(y) * uint32_t(settings.width) + uint32_t(x);
      const size_t o = (size_t(y - rect.y0) * rect.width() + (x - rect.x0)) * 3;
      const PixelSampler pixelSampler(settings.sampler, settings.seed, pixel);
      for (uint32_t s = samples.begin; s < samples.end; ++s) {
        Sampler sampler(pixelSampler, s);
        const vec2 jitter = sampler.get2D();
        const Ray ray = plane.ray(float(x) + jitter.x, float(y) + jitter.y);
        const Color L = pathRadiance(scene, settings.integrator, ray, sampler, out.counters);
        if (!isFinite(L)) {
          ++out.nonFinite;  // a bug to find, never accumulated
          continue;
        }
        for (int k = 0; k < 3; ++k) {
          out.sum[o + k] += double(L[k]);
          out.sumSquares[o + k] += double(L[k]) * double(L[k]);
        }
      }
    }
  return out;
}

Camera cameraFor(const Scene& scene, const RenderSettings& settings) {
  if (settings.camera)
    return Camera::lookAt(settings.camera->position, settings.camera->lookAt, settings.camera->up,
                          settings.camera->yfovDeg * kPi / 180.0f);
  return scene.cameraFor(settings.width, settings.height);
}

Film renderImage(const Scene& scene, const RenderSettings& settings, int tileSize, int threads,
                 const std::function<void(const Film&, const RenderProgress&)>& onPass, PathCounters* counters) {
  const Camera camera = cameraFor(scene, settings);
  const std::vector<TileRect> tiles = tileGrid(settings.width, settings.height, tileSize);
  const std::vector<SampleRange> passes = passSchedule(settings.spp);
  Film film(settings.width, settings.height);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  std::vector<TileResult> results(tiles.size());
  for (size_t p = 0; p < passes.size(); ++p) {
    arena.execute([&] {
      tbb::parallel_for(size_t(0), tiles.size(), [&](size_t i) {
        results[i] = renderTile(scene, camera, settings, tiles[i], passes[p]);
      });
    });
    for (const TileResult& r : results) {
      film.add(r);
      if (counters) {
        counters->paths += r.counters.paths;
        counters->rays.intersect += r.counters.rays.intersect;
        counters->rays.occluded += r.counters.rays.occluded;
      }
    }
    if (onPass) onPass(film, RenderProgress{p, passes.size(), passes[p].end});
  }
  return film;
}

}  // namespace tessera
