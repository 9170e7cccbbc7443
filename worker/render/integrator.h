#pragma once
// The path tracer of seed DIGEST items 1-5 and 13, in three strategies that
// converge to the same image:
//   bsdf:  the slide's loop; emission is found only by BRDF-sampled rays.
//   light: next-event estimation only; emitters seen directly by camera rays
//          still count. Delta lights are found only this way.
//   mis:   both, weighted by the balance heuristic (or the power heuristic).
//          A probe built with EnvironmentOptions::misCompensation is sampled
//          from its compensated table here (environment.h), and only here.
// Russian roulette at every vertex with survival probability rho (the
// surface's reflectance), whose effect on the BRDF technique's pdf
// (rho * p_brdf) is part of both MIS weights.
// Glass (dielectric.h) has delta lobes: no light sample goes through them,
// and what their continuation rays find counts with weight 1, as for a
// camera ray (seed DIGEST item 4), in every strategy.
#include <optional>
#include <string>
#include "camera.h"
#include "phong_vertex.h"
#include "sampler.h"
#include "scene.h"
#include "technique_allocation.h"

namespace tessera {

enum class Strategy { Mis, Bsdf, Light };
enum class MisHeuristic { Balance, Power };

std::optional<Strategy> parseStrategy(const std::string& name);
const char* strategyName(Strategy s);

struct IntegratorSettings {
  Strategy strategy = Strategy::Mis;
  MisHeuristic heuristic = MisHeuristic::Balance;
  // A safety net, not the termination rule (that is Russian roulette): paths
  // between surfaces of reflectance 1 would otherwise never end.
  int maxDepth = 256;
  // Vertices before this depth survive with probability 1; from it on, with
  // the reflectance (seed item 1). 0 gives the seed's loop exactly.
  int rrStartDepth = 3;
  // How next-event estimation picks a light (lights.h): by power (the
  // seed's rule), or by importance at the shading point through a light tree.
  LightSelection lightSelection = LightSelection::Power;
  // How light sampling picks a point on an emissive triangle (lights.h);
  // both MIS weights ask pdfTriangle with the same choice. Auto by default:
  // solid angle where a triangle is near for its size, area elsewhere. At
  // equal cost (callgrind) under mis it is 0.69x area's relMSE on overcast,
  // 0.70x on big_near_light, 0.85x on bad_geometry, and at most 1.03x where
  // no light is near (cornell, veach); solid angle everywhere pays its cost
  // on far lights too (1.21x on cornell). docs/rendering.md has the table.
  TriangleSampling triangleSampling = TriangleSampling::Auto;
  // How mis shares its samples between the two techniques
  // (technique_allocation.h): a light sample at every vertex, or at a rate
  // per pixel block chosen from a pilot of the tile's first samples.
  MisAllocation allocation = MisAllocation::Even;
};

// What a path carries from one ray to the next: the loop variables of the
// seed's path tracer. A path is advanced one vertex at a time, so that a tile
// can trace the rays of many paths together (path_wave.h) with the same maths
// as the one-path loop below.
struct PathState {
  // A path starting along a camera ray. (Built where it is stored: a copy of
  // a freshly written state stalls on store forwarding.)
  explicit PathState(const Ray& cameraRay) : ray(cameraRay) {}

  Color radiance{0.0f}, throughput{1.0f};
  Ray ray;  // the ray to trace next
  int depth = 0;
  bool alive = true;
  // How `ray` was made: by the camera or a delta lobe (glass), which no
  // light sample can reproduce, so that the emission it finds has weight 1
  // in every strategy; or by BSDF sampling at previousPoint with effective
  // pdf rho * p_brdf (Russian roulette included).
  bool fromCameraOrDelta = true;
  float brdfTechniquePdf = 0.0f;
  vec3 previousPoint{0.0f};
  vec3 previousNormal{0.0f};  // the shading normal there, which tree light selection weighed lights by
  // The probability q of a light sample at each vertex (mis only; the
  // balance heuristic then counts the light technique as q samples,
  // technique_allocation.h), and, in a pilot, what the path adds to the
  // second moments of each candidate q.
  float lightSampleProbability = 1.0f;
  TechniqueRecord* record = nullptr;
};

// A shadow ray of next-event estimation and the radiance it adds when nothing
// blocks the segment origin + t direction, t in (0, tMax).
struct ShadowRay {
  vec3 origin, direction;
  float tMax;
  Color contribution;
  TechniqueTerm term;  // set only for a path with a TechniqueRecord
};

// What the caller does with an unblocked shadow ray: the light it adds.
inline void addUnblockedShadowRay(PathState& path, const ShadowRay& shadow) {
  path.radiance += shadow.contribution;
  if (path.record) path.record->addLightSample(shadow.term);
}

// One vertex: adds what the traced ray found (emission, or the environment
// when `hit` is null), samples a light, then either ends the path or sets
// its next ray. Returns whether the light sample left a shadow ray in
// `shadow` (not when it contributes nothing). The caller adds the shadow
// ray's contribution if it is unblocked, before the next call: the additions
// keep the loop's order.
bool extendPath(const Scene& scene, const IntegratorSettings& settings, PathState& path, const SurfacePoint* hit,
                Sampler& sampler, ShadowRay& shadow);

// extendPath in three stages, so that a wave can run the middle one, the
// arithmetic of a Phong vertex, in SIMD lanes over many paths
// (phong_vertex.h). beginVertex does all of an escaped, glass or ending
// vertex (Done: hasShadow says whether it left a shadow ray) and otherwise
// draws the vertex's numbers and light sample and writes lane `lane` of
// `lanes` (PhongPending); after shadePhongVertices, finishPhongVertex makes
// the shadow ray and the next ray of that lane. extendPath is the three on
// one lane, one float at a time.
enum class VertexStage { Done, PhongPending };
// What the scalar stages keep of a pending vertex.
struct PendingPhongVertex {
  LightSample light;  // the light sample; for an area light (areaLight) only its normal
  bool areaLight;
  vec3 p;  // the hit point (its frame is in the lanes: ns, ng)
};
PhongVertexRule phongVertexRule(const IntegratorSettings& settings);
VertexStage beginVertex(const Scene& scene, const IntegratorSettings& settings, PathState& path,
                        const SurfacePoint* hit, Sampler& sampler, ShadowRay& shadow, bool& hasShadow,
                        PhongVertexLanes& lanes, int lane, PendingPhongVertex& pending);
bool finishPhongVertex(PathState& path, const PhongVertexLanes& lanes, int lane, const PendingPhongVertex& pending,
                       ShadowRay& shadow);

// Radiance along the camera ray, one sample, tracing one ray at a time; q
// and record as PathState has them.
Color pathRadiance(const Scene& scene, const IntegratorSettings& settings, const Ray& cameraRay, Sampler& sampler,
                   PathCounters& counters, float lightSampleProbability = 1.0f, TechniqueRecord* record = nullptr);

}  // namespace tessera
