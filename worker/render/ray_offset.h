#pragma once
// Spawning rays off a surface without self-intersection ("acne") and without
// skipping nearby geometry (light leaks at touching surfaces): the origin is
// nudged along the geometric normal by a few ulps of its own coordinates
// (Wächter & Binder, Ray Tracing Gems ch. 6), which is scale-independent,
// with a small absolute offset near the origin where ulps vanish.
#include <cstring>
#include "math.h"

namespace tessera {

// Adds `ulps` to the float's bit pattern (towards larger magnitude when positive).
inline float addToBits(float v, int ulps) {
  int32_t bits;
  std::memcpy(&bits, &v, 4);
  bits += ulps;
  float out;
  std::memcpy(&out, &bits, 4);
  return out;
}

// p lies on a surface with unit geometric normal n facing the side the ray leaves into.
inline vec3 offsetRayOrigin(const vec3& p, const vec3& n) {
  constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
  vec3 out;
  for (int k = 0; k < 3; ++k) {
    const int ulps = int(kIntScale * n[k]);
    out[k] = std::abs(p[k]) < kOrigin ? p[k] + kFloatScale * n[k] : addToBits(p[k], p[k] < 0.0f ? -ulps : ulps);
  }
  return out;
}

}  // namespace tessera
