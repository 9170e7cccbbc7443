#include "warp.h"

#include <algorithm>
#include <cmath>

namespace tessera {

vec3 squareToCosineHemisphere(vec2 u) {
  const float phi = kTwoPi * u.x;
  const float cosTheta = std::sqrt(u.y);
  const float sinTheta = std::sqrt(std::max(0.0f, 1.0f - u.y));
  return vec3(sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta);
}

float cosineHemispherePdf(float cosTheta) { return cosTheta > 0.0f ? cosTheta * kInvPi : 0.0f; }

float powCos(float cosAlpha, float exponent) {
  if (cosAlpha <= 0.0f) return 0.0f;
  if (exponent == 0.0f) return 1.0f;
  return float(std::pow(double(cosAlpha), double(exponent)));
}

vec3 squareToPhongLobe(vec2 u, float exponent) {
  const float phi = kTwoPi * u.x;
  // u.y in [0,1): cos(alpha) = u^(1/(e+1)); computed in double so that for
  // large e the lobe is not quantised to cos = 1.
  const double cosAlpha = std::pow(double(u.y), 1.0 / (double(exponent) + 1.0));
  const double sinAlpha = std::sqrt(std::max(0.0, 1.0 - cosAlpha * cosAlpha));
  return vec3(float(sinAlpha * std::cos(phi)), float(sinAlpha * std::sin(phi)), float(cosAlpha));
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
  const float phi = kTwoPi * u.x;
  return vec3(r * std::cos(phi), r * std::sin(phi), z);
}

}  // namespace tessera
