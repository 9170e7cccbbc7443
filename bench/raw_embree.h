#pragma once
// The raw Embree harness of tessera-bench-render: the ceiling that the path
// tracer's ray rate is measured against. It knows nothing of Tessera's
// scenes: it takes plain float/uint32 arrays, builds its own RTCDevice and
// RTCScene with the same kernels and flags as Scene::commit()
// (embree_device.h, robust traversal, high build quality), and traces
// pre-generated rays with rtcIntersect1 / rtcOccluded1 (or their packets of
// eight) in a TBB parallel_for, so that neither random numbers nor shading
// are timed.
#include <embree3/rtcore.h>

#include <time.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace bench {

// One pre-generated ray: origin, direction (not necessarily unit) and the far
// end of the segment (infinity for an unbounded ray).
struct CompactRay {
  float org[3];
  float dir[3];
  float tfar;
};

// CPU time of the whole process (all threads), in seconds. On a loaded
// machine it is steadier than wall time, which counts the waits for a core.
inline double processCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct TraceResult {
  double seconds = 0.0;     // wall
  double cpuSeconds = 0.0;  // process CPU time over the same span
  uint64_t rays = 0;
  uint64_t hits = 0;  // rays that hit something (intersect) or were blocked (occluded)
  double mraysPerSecond() const { return seconds > 0.0 ? double(rays) / seconds * 1e-6 : 0.0; }
};

class RawEmbreeScene {
 public:
  // positions: 3 floats per vertex; indices: 3 per triangle.
  RawEmbreeScene(const std::vector<float>& positions, const std::vector<uint32_t>& indices);
  ~RawEmbreeScene();
  RawEmbreeScene(const RawEmbreeScene&) = delete;
  RawEmbreeScene& operator=(const RawEmbreeScene&) = delete;

  // Traces `count` rays, cycling through `pool` (count may exceed its size),
  // on `threads` threads (0 = all cores). Nothing but filling the ray
  // structure and the Embree call happens per ray.
  TraceResult intersect(const std::vector<CompactRay>& pool, uint64_t count, int threads) const;
  TraceResult occluded(const std::vector<CompactRay>& pool, uint64_t count, int threads) const;
  // The same through rtcIntersect8 / rtcOccluded8, eight consecutive pool
  // rays per packet: the ceiling for the path tracer's packet calls.
  TraceResult intersect8(const std::vector<CompactRay>& pool, uint64_t count, int threads) const;
  TraceResult occluded8(const std::vector<CompactRay>& pool, uint64_t count, int threads) const;

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

}  // namespace bench
