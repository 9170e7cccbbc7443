#include "warp.h"

#include <algorithm>
#include <cmath>

#include "lane_transcendentals.h"

namespace tessera {

vec3 squareToCosineHemisphere(vec2 u) {
  const LaneSinCos<float> phi = laneSinCos2Pi(u.x);
  const float cosTheta = std::sqrt(u.y);
  const float sinTheta = std::sqrt(std::max(0.0f, 1.0f - u.y));
  return vec3(sinTheta * phi.cos, sinTheta * phi.sin, cosTheta);
}

float cosineHemispherePdf(float cosTheta) { return cosTheta > 0.0f ? cosTheta * kInvPi : 0.0f; }

float powCos(float cosAlpha, float exponent) {
  if (cosAlpha <= 0.0f) return 0.0f;
  if (exponent == 0.0f) return 1.0f;
  // log2 of a cosine near 1 keeps its relative precision (1 - cos is exact there).
  return lanePow(cosAlpha, exponent);
}

vec3 squareToPhongLobe(vec2 u, float exponent) {
  const LaneSinCos<float> phi = laneSinCos2Pi(u.x);
  // u.y in [0,1): cos(alpha) = u^(1/(e+1)) = 2^l, l = log2(u) / (e + 1) <= 0.
  // For a large e, cos is within an ulp or two of 1; 1 - cos = -(2^l - 1)
  // keeps its precision, and with it sin(alpha): the lobe is not quantised.
  const float oneMinusCos = -laneExp2m1(laneLog2(u.y) / (exponent + 1.0f));
  const float sinAlpha = std::sqrt(std::max(0.0f, oneMinusCos * (2.0f - oneMinusCos)));
  return vec3(sinAlpha * phi.cos, sinAlpha * phi.sin, 1.0f - oneMinusCos);
}

float phongLobePdf(float cosAlpha, float exponent) {
  return (exponent + 1.0f) / kTwoPi * powCos(cosAlpha, exponent);
}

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
