#pragma once
// The Phong BRDF of phong.h (value, pdf and sampling) as templates over the
// lane type (lane_math.h). phong.cpp's one-path functions and the wave's
// lane kernels (phong_vertex.h) run these bodies, so a path shaded in lanes
// and the same path shaded alone agree to the last bit.
//
// Branches are selects; a part that no lane needs (the glossy lobe of a
// Lambertian batch) is skipped, which changes no selected value.
#include "warp_lanes.h"

namespace tessera {
inline namespace TESSERA_LANE_ISA {

template <class F>
struct LanePhong {
  LaneVec3<F> kd, ks;
  F exponent;
};

template <class F>
struct LaneLobeProbabilities {
  F diffuse, glossy;
};

// P(d) = max(kd) / (max(kd) + max(ks)), P(g) = 1 - P(d); both 0 for a black surface.
template <class F>
LaneLobeProbabilities<F> lobeProbabilitiesLanes(const LanePhong<F>& b) {
  const F pd = maxComponent(b.kd), ps = maxComponent(b.ks);
  const F sum = pd + ps;
  const auto some = sum > F(0.0f);
  return {select(some, pd / sum, F(0.0f)), select(some, ps / sum, F(0.0f))};
}

// cos(alpha) between wi and the mirror direction of wo, both normalised:
// cos^e multiplies a relative error by e, so a direction that is a unit
// vector only up to rounding must not pass its length error on.
template <class F>
F cosToMirrorLanes(const LaneVec3<F>& n, const LaneVec3<F>& wo, const LaneVec3<F>& wi) {
  const LaneVec3<F> r = mirror(wo, n);
  const F len = laneSqrt(dot(r, r) * dot(wi, wi));
  return select(len > F(0.0f), dot(r, wi) / len, F(0.0f));
}

template <class F>
struct LanePhongEval {
  LaneVec3<F> f;
  F pdf;
};

// fr(wi, wo) without the cosine (0 unless both are above the surface) and
// the mixture pdf of wi. The glossy lobe's pdf (e + 1) / (2 pi) cos^e(alpha)
// also gives the glossy term of fr, (e + 2) / (2 pi) cos^e(alpha): one pow.
template <class F>
LanePhongEval<F> evalPhongLanes(const LanePhong<F>& b, const LaneVec3<F>& n, const LaneVec3<F>& wo,
                                const LaneVec3<F>& wi) {
  const LaneLobeProbabilities<F> p = lobeProbabilitiesLanes(b);
  const F cosI = dot(n, wi), cosO = dot(n, wo);
  const auto glossy = p.glossy > F(0.0f);
  F lobePdf(0.0f);
  if (anyLane(glossy))
    lobePdf = select(glossy, phongLobePdfLanes(cosToMirrorLanes(n, wo, wi), b.exponent), F(0.0f));
  LanePhongEval<F> r;
  r.pdf = p.diffuse * cosineHemispherePdfLanes(cosI) + p.glossy * lobePdf;
  const F glossyScale = (b.exponent + F(2.0f)) / (b.exponent + F(1.0f)) * lobePdf;
  const LaneVec3<F> f = b.kd * F(0x1.45f306p-2f) + b.ks * glossyScale;  // kd / pi + ...
  const LaneVec3<F> zero{F(0.0f), F(0.0f), F(0.0f)};
  r.f = select(cosI > F(0.0f) && cosO > F(0.0f), f, zero);
  return r;
}

template <class F, class M>
struct LaneBrdfSample {
  LaneVec3<F> wi;
  LaneVec3<F> weight;  // fr cos / pdf
  F pdf;
  M valid;  // false: the surface absorbs, or the direction fell below the surface (a wasted sample)
};

// uLobe picks the lobe, (ux, uy) the direction.
template <class F>
auto samplePhongLanes(const LanePhong<F>& b, const LaneVec3<F>& n, const LaneVec3<F>& wo, F uLobe, F ux, F uy) {
  const LaneLobeProbabilities<F> p = lobeProbabilitiesLanes(b);
  auto valid = p.diffuse + p.glossy > F(0.0f) && dot(n, wo) > F(0.0f);
  const auto glossy = p.glossy > F(0.0f);
  LaneVec3<F> wi = toWorld(frameAround(n), squareToCosineHemisphereLanes(ux, uy));
  const auto lobe = glossy && !(uLobe < p.diffuse);
  if (anyLane(lobe && valid)) {
    const LaneVec3<F> toLobe = toWorld(frameAround(normalize(mirror(wo, n))), squareToPhongLobeLanes(ux, uy, b.exponent));
    wi = select(lobe, toLobe, wi);
  }
  const F cosI = dot(n, wi);
  valid = valid && cosI > F(0.0f);
  // Lambertian: fr cos / pdf = (kd / pi) cos / (cos / pi) = kd exactly.
  LaneBrdfSample<F, decltype(valid)> s{wi, b.kd, cosineHemispherePdfLanes(cosI), valid};
  if (anyLane(glossy && valid)) {
    const LanePhongEval<F> e = evalPhongLanes(b, n, wo, wi);
    s.valid = valid && (!glossy || e.pdf > F(0.0f));
    s.weight = select(glossy, e.f * (cosI / e.pdf), s.weight);
    s.pdf = select(glossy, e.pdf, s.pdf);
  }
  return s;
}

// Survival probability rho of Russian roulette: max over channels of kd + ks, at most 1.
template <class F>
F phongReflectanceLanes(const LanePhong<F>& b) {
  return laneMin(maxComponent(b.kd + b.ks), F(1.0f));
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
