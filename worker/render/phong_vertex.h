#pragma once
// The arithmetic of a path's vertex on a Phong surface, for up to eight
// paths at once: the point on an area-sampled emissive triangle (where the
// light chosen is one), the value, pdf and MIS weight of the light sample,
// Russian roulette, BRDF sampling of the continuation, and the throughput
// it carries on. The integrator gathers what this needs per path (frame,
// material, numbers, the light sample), this runs it in SIMD lanes, and the
// integrator scatters the results back. One path (pathRadiance) runs the same
// template on a lone float: every lane's result is the scalar's bits.
#include "area_light_lanes.h"
#include "phong_lanes.h"

namespace tessera {

constexpr int kVertexLanes = 8;

// Structure of arrays, one column per path; vectors as [component][lane].
// Plain data: every instruction-set build of the kernel shares it.
struct PhongVertexLanes {
  // In.
  alignas(32) float ns[3][kVertexLanes];  // shading normal on the viewer's side
  alignas(32) float ng[3][kVertexLanes];  // geometric normal on the viewer's side
  alignas(32) float wo[3][kVertexLanes];
  alignas(32) float kd[3][kVertexLanes];
  alignas(32) float ks[3][kVertexLanes];
  alignas(32) float exponent[kVertexLanes];
  alignas(32) float throughput[3][kVertexLanes];
  alignas(32) float rho[kVertexLanes];        // survival probability
  alignas(32) float q[kVertexLanes];          // light-sample probability (technique_allocation.h)
  alignas(32) float uSurvive[kVertexLanes];   // uChoice.y: survival, then the lobe
  alignas(32) float uDirection[2][kVertexLanes];
  // A light chosen to be sampled here (areaLight 1: LightChoice::AreaTriangle):
  // the shading point, the triangle's corners, unit normal, area, emission and
  // sidedness, the probability it was chosen with, and the pair for its point.
  alignas(32) float areaLight[kVertexLanes];
  alignas(32) float x[3][kVertexLanes];
  alignas(32) float lightP0[3][kVertexLanes];
  alignas(32) float lightP1[3][kVertexLanes];
  alignas(32) float lightP2[3][kVertexLanes];
  alignas(32) float lightNg[3][kVertexLanes];
  alignas(32) float lightArea[kVertexLanes];
  alignas(32) float lightEmission[3][kVertexLanes];
  alignas(32) float lightDoubleSided[kVertexLanes];
  alignas(32) float lightSelectPdf[kVertexLanes];
  alignas(32) float lightU[2][kVertexLanes];
  // The light sample: hasLight 1 where one was taken and found a light.
  // In for other lights; for an area light the kernel writes these (and
  // lightPoint, lightDistance) before it weighs the sample.
  alignas(32) float hasLight[kVertexLanes];
  alignas(32) float lightWi[3][kVertexLanes];
  alignas(32) float lightLi[3][kVertexLanes];
  alignas(32) float lightPdf[kVertexLanes];
  alignas(32) float lightIsDelta[kVertexLanes];
  alignas(32) float lightPoint[3][kVertexLanes];
  alignas(32) float lightDistance[kVertexLanes];
  // Out: the shadow ray's contribution where shadowValid is 1, with what a
  // pilot record needs (fr, the BRDF technique's pdf rho p_b, cos at ns).
  alignas(32) float shadowValid[kVertexLanes];
  alignas(32) float shadowContribution[3][kVertexLanes];
  alignas(32) float lightF[3][kVertexLanes];
  alignas(32) float lightBrdfPdf[kVertexLanes];
  alignas(32) float lightCos[kVertexLanes];
  // Out: the continuation where nextValid is 1: direction, the throughput
  // after this vertex, and the BRDF technique's pdf rho p_b of it.
  alignas(32) float nextValid[kVertexLanes];
  alignas(32) float nextWi[3][kVertexLanes];
  alignas(32) float nextThroughput[3][kVertexLanes];
  alignas(32) float nextPdf[kVertexLanes];
};

// What the strategy makes of the light sample's weight.
struct PhongVertexRule {
  bool mis;    // false: weight 1 / q (light or bsdf strategy)
  bool power;  // the power heuristic instead of the balance heuristic
};

// Fills the lanes [count, kVertexLanes) with lane 0's inputs and no light
// sample or survival: a batch's unused lanes then compute lane 0's numbers
// (not garbage, which could be denormal) and are never read.
//
// Isolation: an output is defined only where its flag is set (shadowValid,
// nextValid, hasLight for the area light's point); elsewhere a lane's
// outputs depend on what its neighbours needed computed and must not be read.
void padPhongVertexLanes(PhongVertexLanes& v, int count);

// Lanes [0, count) of v, in the widest lanes this host runs (AVX2 or SSE2;
// chosen once, at the first call).
void shadePhongVertices(PhongVertexLanes& v, int count, const PhongVertexRule& rule);
// Lane `lane` alone, one float at a time: the one-path reference.
void shadePhongVertex(PhongVertexLanes& v, int lane, const PhongVertexRule& rule);
// For the tests: lanes [0, count) in lanes of the given width (1, 4, or 8
// where laneWidthAvailable(8)).
bool laneWidthAvailable(int width);
void shadePhongVerticesInWidth(PhongVertexLanes& v, int count, const PhongVertexRule& rule, int width);

inline namespace TESSERA_LANE_ISA {

// w(pa, pb) of one sample each (seed item 3).
template <class F>
F misWeightLanes(bool power, F pa, F pb) {
  if (power) {
    pa = pa * pa;
    pb = pb * pb;
  }
  const F sum = pa + pb;
  return select(sum > F(0.0f), pa / sum, F(0.0f));
}

// The kernel over the lanes [first, first + width of F).
template <class F>
void shadePhongVertexLanes(PhongVertexLanes& v, int first, const PhongVertexRule& rule) {
  const LaneVec3<F> ns = laneLoadVec3<F>(v.ns, first), ng = laneLoadVec3<F>(v.ng, first),
                    wo = laneLoadVec3<F>(v.wo, first);
  const LanePhong<F> brdf{laneLoadVec3<F>(v.kd, first), laneLoadVec3<F>(v.ks, first), laneLoad<F>(&v.exponent[first])};
  const LaneVec3<F> throughput = laneLoadVec3<F>(v.throughput, first);
  const F rho = laneLoad<F>(&v.rho[first]);

  // The point on an area light, where one was chosen.
  const auto areaLight = laneLoadFlag<F>(&v.areaLight[first]);
  if (anyLane(areaLight)) {
    const auto a = sampleAreaTriangleLanes(
        laneLoadVec3<F>(v.x, first), laneLoadVec3<F>(v.lightP0, first), laneLoadVec3<F>(v.lightP1, first),
        laneLoadVec3<F>(v.lightP2, first), laneLoadVec3<F>(v.lightNg, first), laneLoad<F>(&v.lightArea[first]),
        laneLoadVec3<F>(v.lightEmission, first), laneLoadFlag<F>(&v.lightDoubleSided[first]),
        laneLoad<F>(&v.lightSelectPdf[first]), laneLoad<F>(&v.lightU[0][first]), laneLoad<F>(&v.lightU[1][first]));
    laneStoreVec3(select(areaLight, a.wi, laneLoadVec3<F>(v.lightWi, first)), v.lightWi, first);
    laneStoreVec3(select(areaLight, a.li, laneLoadVec3<F>(v.lightLi, first)), v.lightLi, first);
    laneStore(select(areaLight, a.pdf, laneLoad<F>(&v.lightPdf[first])), &v.lightPdf[first]);
    laneStoreVec3(a.point, v.lightPoint, first);
    laneStore(a.distance, &v.lightDistance[first]);
    laneStoreFlag<F>((areaLight && a.valid) || (!areaLight && laneLoadFlag<F>(&v.hasLight[first])), &v.hasLight[first]);
  }

  // The light sample: fr and its pdf at the light's direction, the
  // technique drawn with probability q and counted as q samples:
  // w(q p_l, rho p_b) / q, or 1 / q for a delta light.
  const auto hasLight = laneLoadFlag<F>(&v.hasLight[first]);
  auto shadowValid = hasLight;
  if (anyLane(hasLight)) {
    const LaneVec3<F> wi = laneLoadVec3<F>(v.lightWi, first), li = laneLoadVec3<F>(v.lightLi, first);
    const F lightPdf = laneLoad<F>(&v.lightPdf[first]), q = laneLoad<F>(&v.q[first]);
    const LanePhongEval<F> e = evalPhongLanes(brdf, ns, wo, wi);
    shadowValid = hasLight && dot(ng, wi) > F(0.0f) && !isBlack(e.f);
    const F brdfPdf = rho * e.pdf;
    F w = F(1.0f) / q;
    if (rule.mis)
      w = select(laneLoadFlag<F>(&v.lightIsDelta[first]), w, misWeightLanes(rule.power, q * lightPdf, brdfPdf) / q);
    const F cosine = dot(ns, wi);
    laneStoreVec3(throughput * e.f * li * (cosine * w / lightPdf), v.shadowContribution, first);
    laneStoreVec3(e.f, v.lightF, first);
    laneStore(brdfPdf, &v.lightBrdfPdf[first]);
    laneStore(cosine, &v.lightCos[first]);
  }
  laneStoreFlag<F>(shadowValid, &v.shadowValid[first]);

  // Russian roulette: continue with probability rho. Given survival,
  // uSurvive / rho is again uniform in [0, 1) and independent of the
  // decision, so it picks the lobe: one dimension fewer per vertex.
  const F uSurvive = laneLoad<F>(&v.uSurvive[first]);
  const auto survives = uSurvive < rho;
  auto nextValid = survives;
  if (anyLane(survives)) {
    const F uLobe = laneMin(uSurvive / rho, F(0x1.fffffep-1f));  // below 1
    const auto s = samplePhongLanes(brdf, ns, wo, uLobe, laneLoad<F>(&v.uDirection[0][first]),
                                    laneLoad<F>(&v.uDirection[1][first]));
    // A direction below the geometric surface is a wasted sample: fr = 0 there.
    nextValid = survives && s.valid && dot(ng, s.wi) > F(0.0f);
    laneStoreVec3(s.wi, v.nextWi, first);
    laneStoreVec3(throughput * (s.weight / rho), v.nextThroughput, first);
    laneStore(rho * s.pdf, &v.nextPdf[first]);
  }
  laneStoreFlag<F>(nextValid, &v.nextValid[first]);
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
