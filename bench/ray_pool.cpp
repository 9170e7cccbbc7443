#include "ray_pool.h"

#include "render/ray_recording.h"

namespace bench {

namespace {

std::vector<CompactRay> compact(const std::vector<tessera::RecordedRay>& rays) {
  std::vector<CompactRay> out;
  out.reserve(rays.size());
  for (const tessera::RecordedRay& r : rays)
    out.push_back({{r.origin.x, r.origin.y, r.origin.z}, {r.direction.x, r.direction.y, r.direction.z}, r.tMax});
  return out;
}

}  // namespace

RayPools recordPathTracerRays(const tessera::Scene& scene, const tessera::RenderSettings& settings, uint32_t spp,
                              size_t limit) {
  tessera::RayRecording recording;
  recording.limit = limit;
  {
    // Tile by tile on this thread (the recording is per thread), one range of
    // samples: the same paths the timed render traces, fewer of them.
    const tessera::ScopedRayRecording scope(recording);
    const tessera::Camera camera = tessera::cameraFor(scene, settings);
    for (const tessera::TileRect& tile : tessera::tileGrid(settings.width, settings.height, 32)) {
      tessera::renderTile(scene, camera, settings, tile, tessera::SampleRange{0, spp});
      if (recording.intersect.size() >= limit && recording.occluded.size() >= limit) break;
    }
  }
  return RayPools{compact(recording.intersect), compact(recording.occluded)};
}

void flattenGeometry(const tessera::Scene& scene, std::vector<float>& positions, std::vector<uint32_t>& indices) {
  positions.clear();
  indices.clear();
  positions.reserve(scene.positions.size() * 3);
  for (const tessera::vec3& p : scene.positions) positions.insert(positions.end(), {p.x, p.y, p.z});
  indices.reserve(scene.triangles.size() * 3);
  for (const tessera::Triangle& t : scene.triangles) indices.insert(indices.end(), {t.v[0], t.v[1], t.v[2]});
}

}  // namespace bench
