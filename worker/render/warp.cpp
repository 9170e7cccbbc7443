#include "warp.h"

#include <algorithm>
#include <cmath>

#include "warp_lanes.h"

namespace tessera {

// The BRDF warps run warp_lanes.h's bodies, the lane kernels' maths.
vec3 squareToCosineHemisphere(vec2 u) {
  const LaneVec3<float> v = squareToCosineHemisphereLanes(u.x, u.y);
  return vec3(v.x, v.y, v.z);
}

float cosineHemispherePdf(float cosTheta) { return cosineHemispherePdfLanes(cosTheta); }

float powCos(float cosAlpha, float exponent) { return powCosLanes(cosAlpha, exponent); }

vec3 squareToPhongLobe(vec2 u, float exponent) {
  const LaneVec3<float> v = squareToPhongLobeLanes(u.x, u.y, exponent);
  return vec3(v.x, v.y, v.z);
}

float phongLobePdf(float cosAlpha, float exponent) { return phongLobePdfLanes(cosAlpha, exponent); }

vec2 squareToUniformTriangle(vec2 u) {
  const float su = std::sqrt(u.x);
  return vec2(1.0f - su, u.y * su);
}

vec3 squareToUniformSphere(vec2 u) {
  const float z = 1.0f - 2.0f * u.y;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const LaneSinCos<float> phi = laneSinCos2Pi(u.x);
  return vec3(r * phi.cos, r * phi.sin, z);
}

}  // namespace tessera
