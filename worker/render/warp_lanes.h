#pragma once
// The warps of BRDF sampling (warp.h) as templates over the lane type
// (lane_math.h): warp.cpp's one-path functions and the lane kernels
// (phong_vertex.h) run these same bodies, so each lane gets the bits of the
// scalar call.
#include "lane_transcendentals.h"
#include "lane_vec3.h"

namespace tessera {
inline namespace TESSERA_LANE_ISA {

// Cosine-weighted hemisphere around +z: phi = 2 pi ux, cos(theta) = sqrt(uy).
template <class F>
LaneVec3<F> squareToCosineHemisphereLanes(F ux, F uy) {
  const LaneSinCos<F> phi = laneSinCos2Pi(ux);
  const F sinTheta = laneSafeSqrt(F(1.0f) - uy);
  return {sinTheta * phi.cos, sinTheta * phi.sin, laneSqrt(uy)};
}

template <class F>
F cosineHemispherePdfLanes(F cosTheta) {
  return select(cosTheta > F(0.0f), cosTheta * F(0x1.45f306p-2f), F(0.0f));  // cos / pi
}

// cos^e(alpha); 0 below the lobe's equator, 1 for e = 0.
template <class F>
F powCosLanes(F cosAlpha, F exponent) {
  return select(cosAlpha <= F(0.0f), F(0.0f), select(exponent == F(0.0f), F(1.0f), lanePow(cosAlpha, exponent)));
}

// (e + 1) / (2 pi) cos^e(alpha), over the whole sphere.
template <class F>
F phongLobePdfLanes(F cosAlpha, F exponent) {
  return (exponent + F(1.0f)) / F(0x1.921fb6p+2f) * powCosLanes(cosAlpha, exponent);
}

// Phong lobe around +z: cos(alpha) = uy^(1/(e+1)) = 2^l, l = log2(uy) / (e + 1) <= 0.
// For a large e, cos is within an ulp or two of 1; 1 - cos = -(2^l - 1)
// keeps its precision, and with it sin(alpha): the lobe is not quantised.
template <class F>
LaneVec3<F> squareToPhongLobeLanes(F ux, F uy, F exponent) {
  const LaneSinCos<F> phi = laneSinCos2Pi(ux);
  const F oneMinusCos = F(-1.0f) * laneExp2m1(laneLog2(uy) / (exponent + F(1.0f)));
  const F sinAlpha = laneSafeSqrt(oneMinusCos * (F(2.0f) - oneMinusCos));
  return {sinAlpha * phi.cos, sinAlpha * phi.sin, F(1.0f) - oneMinusCos};
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
