#pragma once
// A point on an emissive triangle sampled by area and converted to solid
// angle at x, as a template over the lane type (lane_math.h): LightSet::sample
// runs it on one float for a plain emitter (constant emission, opaque) and
// the Phong vertex kernel (phong_vertex.h) in lanes, so both give the same bits.
//   p(wi) = pSelect |x - y|^2 / (A cos_y)
#include "lane_vec3.h"

namespace tessera {
inline namespace TESSERA_LANE_ISA {

template <class F, class M>
struct LaneAreaLightSample {
  LaneVec3<F> wi;     // unit, from x towards the point
  LaneVec3<F> point;  // on the triangle
  LaneVec3<F> li;     // the emission arriving (0 from behind a one-sided emitter)
  F distance, pdf;
  M valid;  // false: a degenerate direction, the emitter's back, or a pdf that is 0 or not finite
};

// u uniform in [0, 1)^2; the barycentrics are kept kInset off the edges (a
// light touching a wall must not aim shadow rays at the wall's plane).
template <class F, class M>
LaneAreaLightSample<F, M> sampleAreaTriangleLanes(const LaneVec3<F>& x, const LaneVec3<F>& p0, const LaneVec3<F>& p1,
                                                  const LaneVec3<F>& p2, const LaneVec3<F>& ng, F area,
                                                  const LaneVec3<F>& emission, M doubleSided, F pSelect, F ux, F uy) {
  const F one(1.0f), inset(1e-5f);
  // Uniform barycentrics (b1, b2): b1 = 1 - sqrt(ux), b2 = uy sqrt(ux).
  const F su = laneSqrt(ux);
  F b1 = one - su, b2 = uy * su;
  const auto inside = b1 >= inset && b2 >= inset && one - b1 - b2 >= inset;
  if (!allLanes(inside)) {
    const F c0 = laneMax(one - b1 - b2, inset), c1 = laneMax(b1, inset), c2 = laneMax(b2, inset);
    const F sum = c0 + c1 + c2;
    b1 = select(inside, b1, c1 / sum);
    b2 = select(inside, b2, c2 / sum);
  }
  const F b0 = one - b1 - b2;
  LaneAreaLightSample<F, M> s;
  s.point = p0 * b0 + p1 * b1 + p2 * b2;
  const LaneVec3<F> d = s.point - x;
  const F dist2 = dot(d, d);
  s.distance = laneSqrt(dist2);
  s.wi = d / s.distance;
  const F cosLight = dot(ng, s.wi);  // < 0: x sees the emitter's front
  const F cosY = laneAbs(cosLight);
  const LaneVec3<F> zero{F(0.0f), F(0.0f), F(0.0f)};
  s.li = select(doubleSided || cosLight < F(0.0f), emission, zero);
  s.pdf = pSelect * dist2 / (area * cosY);
  s.valid = dist2 > F(0.0f) && cosY > F(0.0f) && !isBlack(s.li) && s.pdf > F(0.0f) && laneIsFinite(s.pdf);
  return s;
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
