#pragma once
// The reference every wave test compares against: a tile rendered one path
// and one ray at a time through pathRadiance, in renderTile's order, so that
// its sums are the bits renderTile must give.
#include "render/integrator.h"
#include "render/render.h"

namespace tessera {

// The tile rendered one path at a time through pathRadiance, in renderTile's order.
inline TileResult onePathAtATime(const Scene& scene, const Camera& camera, const RenderSettings& s, const TileRect& rect,
                          SampleRange samples) {
  TileResult out;
  out.sum.assign(rect.pixelCount() * 3, 0.0);
  out.sumSquares.assign(out.sum.size(), 0.0);
  const ImagePlane plane = camera.imagePlane(s.width, s.height);
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      const PixelSampler pixel(s.sampler, s.seed, uint32_t(y * s.width + x));
      const size_t o = (size_t(y - rect.y0) * rect.width() + (x - rect.x0)) * 3;
      for (uint32_t i = samples.begin; i < samples.end; ++i) {
        Sampler sampler(pixel, i);
        const vec2 jitter = sampler.get2D();
        const Color L = pathRadiance(scene, s.integrator, plane.ray(float(x) + jitter.x, float(y) + jitter.y),
                                     sampler, out.counters);
        if (!isFinite(L)) {
          ++out.nonFinite;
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

}  // namespace tessera
