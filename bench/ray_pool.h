#pragma once
// The rays the raw Embree harness traces: the path tracer's own, recorded
// while it renders the benchmark image at a few samples per pixel (never
// timed), in the order it traced them. A pool is traced cyclically when the
// timed render traced more rays than it holds.
#include <cstdint>
#include <vector>

#include "raw_embree.h"
#include "render/render.h"

namespace bench {

struct RayPools {
  std::vector<CompactRay> intersect, occluded;
};

// Renders `settings` at `spp` samples per pixel on the calling thread,
// keeping at most `limit` rays of each kind.
RayPools recordPathTracerRays(const tessera::Scene& scene, const tessera::RenderSettings& settings, uint32_t spp,
                              size_t limit);

// The scene's geometry as plain arrays for RawEmbreeScene.
void flattenGeometry(const tessera::Scene& scene, std::vector<float>& positions, std::vector<uint32_t>& indices);

}  // namespace bench
