#pragma once
// Pre-generated incoherent rays for the raw Embree harness, drawn from a
// Tessera scene's triangles so that they meet the same geometry as the path
// tracer's rays. Generation is never timed.
//   intersect: origin a uniformly random point on the surface (area-weighted
//              over all triangles), lifted off it along the geometric normal;
//              direction uniform over the hemisphere of that normal; t unbounded.
//   occluded:  with emissive triangles, a segment from such a point to a
//              uniformly random point on the emitters (facing each other where
//              possible), stopping just short of it, like a shadow ray of next
//              event estimation; without emitters (environment lighting), an
//              unbounded ray in a uniformly random hemisphere direction.
#include <cstdint>
#include <vector>

#include "raw_embree.h"
#include "render/scene.h"

namespace bench {

std::vector<CompactRay> makeIntersectRays(const tessera::Scene& scene, size_t count, uint64_t seed);
std::vector<CompactRay> makeOccludedRays(const tessera::Scene& scene, size_t count, uint64_t seed);

// The scene's geometry as plain arrays for RawEmbreeScene.
void flattenGeometry(const tessera::Scene& scene, std::vector<float>& positions, std::vector<uint32_t>& indices);

}  // namespace bench
