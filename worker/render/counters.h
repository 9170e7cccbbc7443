#pragma once
// What a render traced, for throughput figures (rays/s, paths/s).
#include <cstdint>

namespace tessera {

struct RayCounters {
  uint64_t intersect = 0, occluded = 0;
};

struct PathCounters {
  RayCounters rays;
  uint64_t paths = 0;
};

}  // namespace tessera
