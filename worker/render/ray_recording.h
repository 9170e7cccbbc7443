#pragma once
// Recording the rays a thread traces. The benchmark's raw Embree harness
// traces the path tracer's own rays with nothing around them, so that
// "efficiency" compares like with like (a synthetic pool misses geometry in
// other proportions, and a miss costs Embree far less than a hit). Off unless
// a ScopedRayRecording lives on the calling thread; the cost then is one
// thread-local test per ray.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "math.h"

namespace tessera {

struct RecordedRay {
  vec3 origin, direction;
  float tMax;
};

struct RayRecording {
  std::vector<RecordedRay> intersect, occluded;
  size_t limit = SIZE_MAX;  // per kind; rays beyond it are not kept
};

namespace detail {
// initial-exec: the render core is a static library linked into executables,
// so the pointer sits at a fixed offset from the thread pointer and the test
// costs one load, not a __tls_get_addr call (-fPIC would make it one).
extern thread_local RayRecording* currentRayRecording __attribute__((tls_model("initial-exec")));
}

// Records into `recording` what this thread traces while it lives.
class ScopedRayRecording {
 public:
  explicit ScopedRayRecording(RayRecording& recording) : previous_(detail::currentRayRecording) {
    detail::currentRayRecording = &recording;
  }
  ~ScopedRayRecording() { detail::currentRayRecording = previous_; }
  ScopedRayRecording(const ScopedRayRecording&) = delete;
  ScopedRayRecording& operator=(const ScopedRayRecording&) = delete;

 private:
  RayRecording* previous_;
};

namespace detail {
void appendRay(RayRecording& r, std::vector<RecordedRay> RayRecording::*kind, const vec3& o, const vec3& d, float tMax);
}

// The hot path keeps only the test; the append is out of line.
inline void recordRay(std::vector<RecordedRay> RayRecording::*kind, const vec3& o, const vec3& d, float tMax) {
  if (__builtin_expect(detail::currentRayRecording != nullptr, 0))
    detail::appendRay(*detail::currentRayRecording, kind, o, d, tMax);
}

}  // namespace tessera
