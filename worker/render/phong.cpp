#include "phong.h"

#include <algorithm>
#include <cmath>
#include "phong_lanes.h"

namespace tessera {

namespace {

LaneVec3<float> lanes(const vec3& v) { return {v.x, v.y, v.z}; }
vec3 fromLanes(const LaneVec3<float>& v) { return vec3(v.x, v.y, v.z); }
LanePhong<float> lanes(const PhongBrdf& b) { return {lanes(b.kd), lanes(b.ks), b.exponent}; }

static_assert(0x1.45f306p-2f == kInvPi && 0x1.921fb6p+2f == kTwoPi, "warp_lanes.h spells out 1 / pi and 2 pi");

}  // namespace

bool PhongBrdf::enforceEnergyConservation() {
  bool changed = false;
  for (int c = 0; c < 3; ++c) {
    const float sum = kd[c] + ks[c];
    if (sum > 1.0f) {
      kd[c] /= sum;
      ks[c] /= sum;
      changed = true;
    }
  }
  return changed;
}

PhongEval evalPhongWithPdf(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  const LanePhongEval<float> e = evalPhongLanes(lanes(brdf), lanes(n), lanes(wo), lanes(wi));
  return {fromLanes(e.f), e.pdf};
}

Color evalPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  return evalPhongWithPdf(brdf, n, wo, wi).f;
}

float pdfPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  return evalPhongWithPdf(brdf, n, wo, wi).pdf;
}

std::optional<BrdfSample> samplePhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, float uLobe,
                                      vec2 u) {
  const auto s = samplePhongLanes(lanes(brdf), lanes(n), lanes(wo), uLobe, u.x, u.y);
  if (!s.valid) return std::nullopt;
  return std::optional<BrdfSample>(std::in_place, fromLanes(s.wi), fromLanes(s.weight), s.pdf);
}

float phongReflectance(const PhongBrdf& brdf) { return phongReflectanceLanes(lanes(brdf)); }

}  // namespace tessera
