#include "path_wave.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace tessera {

namespace {

struct WaveScratch {
  std::vector<uint32_t> active, shadowOwners;
  std::vector<ShadowRay> shadows;
};

// Phong vertices waiting for the lane kernel, from any packet of the round:
// a batch is always full but for the round's last, whatever mix of misses,
// glass and absorbed paths the packets held.
struct PhongBatch {
  PhongVertexLanes lanes;
  PendingPhongVertex pending[kVertexLanes];
  uint32_t owner[kVertexLanes];
  int count = 0;
};

}  // namespace

void traceWave(const Scene& scene, const IntegratorSettings& settings, PathState* paths, Sampler* samplers,
               size_t count, PathCounters& counters) {
  constexpr int kPacket = Scene::kPacketSize;
  constexpr float kInfinity = std::numeric_limits<float>::infinity();
  counters.paths += count;

  // The wave's bookkeeping, kept per thread: a wave is too short to pay for
  // allocating (and zeroing) it afresh.
  thread_local WaveScratch scratch;
  std::vector<uint32_t>& active = scratch.active;
  active.resize(count);
  for (size_t i = 0; i < count; ++i) active[i] = uint32_t(i);
  // At most one shadow ray per live path and round.
  if (scratch.shadows.size() < count) scratch.shadows.resize(count);
  if (scratch.shadowOwners.size() < count) scratch.shadowOwners.resize(count);
  ShadowRay* shadows = scratch.shadows.data();
  uint32_t* shadowOwners = scratch.shadowOwners.data();

  const PhongVertexRule rule = phongVertexRule(settings);
  PhongBatch batch{};  // zeroed: a lane without a light sample still computes on its (unread) light inputs
  size_t shadowCount = 0;
  // The kernel over the batch, then each of its paths' shadow and next ray.
  auto runBatch = [&] {
    if (batch.count == 0) return;
    padPhongVertexLanes(batch.lanes, batch.count);
    shadePhongVertices(batch.lanes, batch.count, rule);
    for (int lane = 0; lane < batch.count; ++lane) {
      const uint32_t i = batch.owner[lane];
      if (finishPhongVertex(paths[i], batch.lanes, lane, batch.pending[lane], shadows[shadowCount]))
        shadowOwners[shadowCount++] = i;
    }
    batch.count = 0;
  };

  while (!active.empty()) {
    // Every live path's next ray, a packet at a time; each path then takes
    // its vertex and may leave a shadow ray.
    shadowCount = 0;
    for (size_t first = 0; first < active.size(); first += kPacket) {
      const int n = int(std::min<size_t>(kPacket, active.size() - first));
      Scene::Segment rays[kPacket];
      for (int k = 0; k < n; ++k) {
        const Ray& r = paths[active[first + k]].ray;
        rays[k] = {r.origin, r.direction, kInfinity};
      }
      SurfacePoint hits[kPacket];
      bool found[kPacket];
      scene.intersectPacket(rays, n, hits, found, counters.rays);
      // The paths that found a surface draw a vertex's pairs next (all but
      // those that end there before drawing: wasted work, not wrong values).
      Sampler* drawing[kPacket];
      int drawingCount = 0;
      for (int k = 0; k < n; ++k)
        if (found[k]) drawing[drawingCount++] = &samplers[active[first + k]];
      Sampler::computeAhead(drawing, drawingCount, Sampler::kAheadPairs);
      for (int k = 0; k < n; ++k) {
        const uint32_t i = active[first + k];
        bool hasShadow = false;
        const VertexStage stage = beginVertex(scene, settings, paths[i], found[k] ? &hits[k] : nullptr, samplers[i],
                                              shadows[shadowCount], hasShadow, batch.lanes, batch.count,
                                              batch.pending[batch.count]);
        if (stage == VertexStage::PhongPending) {
          batch.owner[batch.count++] = i;
          if (batch.count == kVertexLanes) runBatch();
        } else if (hasShadow) {
          shadowOwners[shadowCount++] = i;
        }
      }
    }
    runBatch();

    // The shadow rays: an unblocked one adds its light before its path's next vertex.
    for (size_t first = 0; first < shadowCount; first += kPacket) {
      const int n = int(std::min<size_t>(kPacket, shadowCount - first));
      Scene::Segment rays[kPacket];
      for (int k = 0; k < n; ++k) {
        const ShadowRay& s = shadows[first + k];
        rays[k] = {s.origin, s.direction, s.tMax};
      }
      bool blocked[kPacket];
      scene.occludedPacket(rays, n, blocked, counters.rays);
      for (int k = 0; k < n; ++k)
        if (!blocked[k]) addUnblockedShadowRay(paths[shadowOwners[first + k]], shadows[first + k]);
    }

    active.erase(std::remove_if(active.begin(), active.end(), [&](uint32_t i) { return !paths[i].alive; }),
                 active.end());
  }
}

}  // namespace tessera
