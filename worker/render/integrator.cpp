#include "integrator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lane_transcendentals.h"
#include "phong.h"
#include "ray_offset.h"

namespace tessera {

std::optional<Strategy> parseStrategy(const std::string& name) {
  if (name == "mis") return Strategy::Mis;
  if (name == "bsdf") return Strategy::Bsdf;
  if (name == "light") return Strategy::Light;
  return std::nullopt;
}

const char* strategyName(Strategy s) {
  switch (s) {
    case Strategy::Mis: return "mis";
    case Strategy::Bsdf: return "bsdf";
    default: return "light";
  }
}

namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Shadow rays stop this fraction of their length short of the light.
constexpr float kShadowEpsilon = 1e-5f;

// Weight of technique a against technique b, one sample each (seed item 3).
float misWeight(MisHeuristic h, float pa, float pb) {
  if (h == MisHeuristic::Power) {
    pa *= pa;
    pb *= pb;
  }
  const float sum = pa + pb;
  return sum > 0.0f ? pa / sum : 0.0f;
}

// The segment from a shading point (already lifted off its surface) to the
// light sample, stopping just short of an area light's surface.
// Written in place: the caller keeps it in the wave's array.
void shadowRayTo(const vec3& origin, const LightSample& ls, ShadowRay& shadow) {
  shadow.origin = origin;
  if (!std::isfinite(ls.distance)) {
    shadow.direction = ls.wi;
    shadow.tMax = kInfinity;
    return;
  }
  vec3 target = ls.point;
  if (!ls.isDelta) {
    // Lift the light point off its own surface, towards the shading point.
    const vec3 n = glm::dot(ls.normal, ls.wi) < 0.0f ? ls.normal : -ls.normal;
    target = offsetRayOrigin(ls.point, n);
  }
  shadow.direction = target - origin;
  shadow.tMax = 1.0f - kShadowEpsilon;
}

// The environment table (and light selection) of the light technique. Under
// MIS, BRDF sampling is the other technique at every vertex that samples a
// light, so the light technique may leave it what it does well (MIS
// compensation, environment.h); alone, light sampling must reach every lit
// direction and keeps the full table. Both MIS weights of a vertex ask for
// this same table, so they see the pdf of what was sampled.
EnvironmentTable lightTable(const IntegratorSettings& settings) {
  return settings.strategy == Strategy::Mis ? EnvironmentTable::Compensated : EnvironmentTable::Full;
}

LightSampling lightSampling(const IntegratorSettings& settings) {
  return LightSampling(settings.lightSelection, lightTable(settings), settings.triangleSampling);
}

// Weight of emission that the current ray found by itself, given the light
// technique's pdf of the same point (solid angle at previousPoint).
float emissionWeight(const IntegratorSettings& settings, const PathState& path, float lightTechniquePdf) {
  if (path.fromCameraOrDelta || settings.strategy == Strategy::Bsdf) return 1.0f;
  if (settings.strategy == Strategy::Light) return 0.0f;  // light sampling already counted it
  // The light technique counts as q samples (technique_allocation.h).
  return misWeight(settings.heuristic, path.brdfTechniquePdf, path.lightSampleProbability * lightTechniquePdf);
}

// The light sample's weight, the technique drawn with probability q and
// counted as q samples: w(q p_l, p_b) / q, or 1 / q for a delta light.
float lightSampleWeight(const IntegratorSettings& settings, const PathState& path, const LightSample& ls,
                        float brdfTechniquePdf) {
  const float q = path.lightSampleProbability;
  if (ls.isDelta || settings.strategy != Strategy::Mis) return 1.0f / q;
  return misWeight(settings.heuristic, q * ls.pdf, brdfTechniquePdf) / q;
}

// Whether emission that the path's ray found by itself needs the light
// technique's pdf for its weight: only under mis, only where the ray was
// BSDF-sampled (camera and delta rays have weight 1), and not where the
// vertex takes no light samples (q = 0: the weight is 1 whatever the pdf)
// unless a pilot records the pdf for its candidates.
bool weighsLightPdf(const IntegratorSettings& settings, const PathState& path) {
  return settings.strategy == Strategy::Mis && !path.fromCameraOrDelta &&
         (path.lightSampleProbability > 0.0f || path.record);
}

// Whether this vertex takes a light sample: uChoice.x < q. (The light and
// its point come from one pair, uLightPoint: LightSet::sample.)
bool takesLightSample(const PathState& path, float uDecide) { return uDecide < path.lightSampleProbability; }

// A pilot path's record of the light sample in `shadow` (technique_allocation.h):
// `unweighted` is throughput x f x Li x cos, before weight and pdf.
void recordLightSample(const PathState& path, const LightSample& ls, const Color& unweighted, float brdfTechniquePdf,
                       ShadowRay& shadow) {
  if (!path.record) return;
  ++path.record->shadowRays;
  shadow.term.h = luminance(unweighted) / (ls.isDelta ? ls.pdf : 1.0f);
  shadow.term.lightPdf = ls.pdf;
  shadow.term.brdfPdf = brdfTechniquePdf;
  shadow.term.delta = ls.isDelta;
}

// Emission found by the ray that reached `hit`; the light technique's pdf of
// the same point is converted from area to solid angle at previousPoint.
void addEmissionFound(const Scene& scene, const IntegratorSettings& settings, PathState& path,
                      const SurfacePoint& hit) {
  const Color le = scene.emittedTowards(hit, -path.ray.direction);
  if (!isBlack(le)) {
    // bsdf and light do not pay for the pdf (a solid angle per hit, by solid-angle sampling).
    const bool weighed = weighsLightPdf(settings, path);
    const float lightPdf = weighed ? scene.lights().pdfTriangle(scene, hit.triangle, path.previousPoint, hit.p, hit.ng,
                                                                 lightSampling(settings), path.previousNormal)
                                   : 0.0f;
    const float w = emissionWeight(settings, path, lightPdf);
    path.radiance += path.throughput * le * w;
    if (path.record && weighed) path.record->addBrdfHit(luminance(path.throughput * le), path.brdfTechniquePdf, lightPdf);
  }
  if (path.record) path.record->clearPending();
}

// Shading frame on the side of the viewer wo; a shading normal that would
// see the viewer from below the surface is replaced by the geometric one.
struct ShadingFrame {
  vec3 ng, ns;
};
ShadingFrame shadingFrame(const SurfacePoint& hit, const vec3& wo, bool front) {
  const vec3 ng = front ? hit.ng : -hit.ng;
  vec3 ns = front ? hit.ns : -hit.ns;
  if (glm::dot(ns, wo) <= 0.0f) ns = ng;
  return {ng, ns};
}

// Beer-Lambert transmittance exp(-sigma d) per channel; a channel that does
// not absorb passes everything, even over an infinite distance.
Color transmittance(const Color& sigma, float distance) {
  Color t(1.0f);
  for (int k = 0; k < 3; ++k)
    if (sigma[k] > 0.0f) t[k] = laneExp(-sigma[k] * distance);
  return t;
}

// The glass mixture (1 - w) Phong + w dielectric without its delta lobes:
// value and density of the directions that BSDF sampling keeps. A direction
// on which the shading and the geometric normal disagree about the side is
// one that sampling wastes (and a surface cannot scatter into): zero. The
// Phong part lives above the surface only (samplePhong wastes proposals
// below it), the dielectric's on both sides.
struct MixtureEval {
  Color f{0.0f};
  float pdf = 0.0f;
};
MixtureEval evalGlass(const GlassBsdf& g, const ShadingFrame& fr, const vec3& wo, const vec3& wi) {
  MixtureEval e;
  const float cosG = glm::dot(fr.ng, wi), cosS = glm::dot(fr.ns, wi);
  if (!(cosG * cosS > 0.0f)) return e;
  const float w = g.weight;
  if (w < 1.0f && cosG > 0.0f) {
    const PhongEval p = evalPhongWithPdf(g.phong, fr.ns, wo, wi);
    e.f = (1.0f - w) * p.f;
    e.pdf = (1.0f - w) * p.pdf;
  }
  if (!g.dielectric.isSmooth()) {
    const DielectricEval d = evalDielectric(g.dielectric, fr.ns, wo, wi);
    e.f += w * d.f;
    e.pdf += w * d.pdf;
  }
  return e;
}

// A vertex on glass (Material::isGlass). The same steps as the Phong vertex
// in extendPath, with three differences: delta lobes (smooth or thin-walled
// transmission, mirror reflection) take no light sample and hand their
// continuation ray weight 1; transmitted rays leave from the far side; and
// the segment just travelled inside a volume is attenuated (Beer-Lambert).
bool extendPathAtGlass(const Scene& scene, const IntegratorSettings& settings, PathState& path,
                       const SurfacePoint& hit, Sampler& sampler, ShadowRay& shadow) {
  const LightSet& lights = scene.lights();
  const Material& m = *hit.material;
  const vec3 wo = -path.ray.direction;
  const bool front = glm::dot(hit.ng, wo) > 0.0f;

  // The volume lies on the back of ng: a ray that meets the back has come
  // from the ray's origin through the inside.
  if (!m.thinWalled && !front)
    path.throughput *= transmittance(m.attenuation, glm::length(hit.p - path.ray.origin));
  addEmissionFound(scene, settings, path, hit);
  if (path.depth >= settings.maxDepth) return false;

  const ShadingFrame fr = shadingFrame(hit, wo, front);
  const GlassBsdf g = scene.glassAt(hit, front);
  const float w = g.weight;
  const bool smooth = g.dielectric.isSmooth();
  // The mixture's reflectance, > 0 whenever either part scatters (seed item 1).
  const float reflectance =
      std::min(1.0f, (1.0f - w) * phongReflectance(g.phong) + w * dielectricReflectance(g.dielectric));
  if (reflectance <= 0.0f) return false;
  const float rho = path.depth < settings.rrStartDepth ? 1.0f : reflectance;

  // The same dimensions as a Phong vertex draws.
  const vec2 uLightPoint = sampler.get2D();
  const vec2 uChoice = sampler.get2D();
  const vec2 uDirection = sampler.get2D();

  // A ray leaving on the viewer's side starts above the surface, a transmitted one below.
  auto spawnOrigin = [&](const vec3& wi) { return offsetRayOrigin(hit.p, glm::dot(fr.ng, wi) > 0.0f ? fr.ng : -fr.ng); };

  // Sample a light through the non-delta parts only: a delta lobe has
  // probability 0 of scattering towards a sampled light. Shadow rays are
  // blocked by any surface, glass included (no transparent shadows: light
  // through glass arrives by BSDF sampling, with caustics, or not at all).
  bool hasShadow = false;
  if (settings.strategy != Strategy::Bsdf && !lights.empty() && (w < 1.0f || !smooth) &&
      takesLightSample(path, uChoice.x)) {
    const std::optional<LightSample> ls = lights.sample(scene, hit.p, uLightPoint, lightSampling(settings), fr.ns);
    if (ls) {
      const MixtureEval e = evalGlass(g, fr, wo, ls->wi);
      if (!isBlack(e.f)) {
        const float wLight = lightSampleWeight(settings, path, *ls, rho * e.pdf);
        shadowRayTo(spawnOrigin(ls->wi), *ls, shadow);
        const float cosine = std::abs(glm::dot(fr.ns, ls->wi));
        shadow.contribution = path.throughput * e.f * ls->Li * (cosine * wLight / ls->pdf);
        // A light inside the volume: its light travels ls->distance inside.
        const bool inside = !m.thinWalled && glm::dot(hit.ng, ls->wi) < 0.0f;
        if (inside) shadow.contribution *= transmittance(m.attenuation, ls->distance);
        if (path.record)
          recordLightSample(path, *ls,
                            path.throughput * e.f * ls->Li * cosine *
                                (inside ? transmittance(m.attenuation, ls->distance) : Color(1.0f)),
                            rho * e.pdf, shadow);
        hasShadow = true;
      }
    }
  }

  // Russian roulette, then the component: uChoice.y / rho, uniform again
  // given survival, picks the dielectric with probability w, and what is left
  // of it, rescaled, picks the lobe within the component.
  if (uChoice.y >= rho) return hasShadow;
  const float uLobe = std::min(uChoice.y / rho, kOneMinusEpsilon);

  vec3 wi;
  Color weight;
  float pdf = 0.0f;
  bool delta = false;
  if (uLobe < w) {
    const float uInner = std::min(uLobe / w, kOneMinusEpsilon);
    const std::optional<DielectricSample> ds = sampleDielectric(g.dielectric, fr.ns, wo, uInner, uDirection);
    if (!ds) return hasShadow;
    wi = ds->wi;
    // The side the lobe meant must be the geometric side too, else wasted.
    if ((glm::dot(fr.ng, wi) < 0.0f) != ds->transmitted || glm::dot(fr.ng, wi) == 0.0f) return hasShadow;
    if (ds->delta) {
      // Selected with probability w, scattered with weight w f / (w p): the w cancels.
      weight = ds->weight;
      delta = true;
    } else if (w == 1.0f) {
      weight = ds->weight;
      pdf = ds->pdf;
    } else {
      const MixtureEval e = evalGlass(g, fr, wo, wi);
      if (!(e.pdf > 0.0f)) return hasShadow;
      weight = e.f * (std::abs(glm::dot(fr.ns, wi)) / e.pdf);
      pdf = e.pdf;
    }
  } else {
    const float uInner = std::min((uLobe - w) / (1.0f - w), kOneMinusEpsilon);
    const std::optional<BrdfSample> bs = samplePhong(g.phong, fr.ns, wo, uInner, uDirection);
    if (!bs || glm::dot(fr.ng, bs->wi) <= 0.0f) return hasShadow;
    wi = bs->wi;
    const MixtureEval e = evalGlass(g, fr, wo, wi);
    if (!(e.pdf > 0.0f)) return hasShadow;
    weight = e.f * (glm::dot(fr.ns, wi) / e.pdf);
    pdf = e.pdf;
  }
  if (isBlack(weight)) return hasShadow;
  path.throughput *= weight / rho;
  path.brdfTechniquePdf = rho * pdf;
  path.previousPoint = hit.p;
  path.previousNormal = fr.ns;
  path.fromCameraOrDelta = delta;
  path.ray.origin = spawnOrigin(wi);
  path.ray.direction = wi;
  ++path.depth;
  path.alive = true;
  return hasShadow;
}

}  // namespace

PhongVertexRule phongVertexRule(const IntegratorSettings& settings) {
  return {settings.strategy == Strategy::Mis, settings.heuristic == MisHeuristic::Power};
}

VertexStage beginVertex(const Scene& scene, const IntegratorSettings& settings, PathState& path,
                        const SurfacePoint* hit, Sampler& sampler, ShadowRay& shadow, bool& hasShadow,
                        PhongVertexLanes& lanes, int lane, PendingPhongVertex& pending) {
  const LightSet& lights = scene.lights();
  const vec3 dir = path.ray.direction;
  hasShadow = false;

  path.alive = false;  // until a continuation ray is sampled
  if (path.record) ++path.record->extensions;
  if (!hit) {
    // Escaped: the environment (seed item 1, "no hit -> S += T Lenv(w)").
    if (scene.environment) {
      const EnvironmentTable table = lightTable(settings);
      const Environment::Lookup env = scene.environment->lookup(dir, table);
      if (!isBlack(env.radiance)) {
        // Where the compensated table has pdf 0 (the sky at or below its
        // mean), light sampling never goes: BRDF sampling gets weight 1.
        const float lightPdf =
            weighsLightPdf(settings, path) ? lights.pdfEnvironment(scene, env.pdf, lightSampling(settings)) : 0.0f;
        const float w = emissionWeight(settings, path, lightPdf);
        path.radiance += path.throughput * env.radiance * w;
        if (path.record && !path.fromCameraOrDelta && settings.strategy == Strategy::Mis)
          path.record->addBrdfHit(luminance(path.throughput * env.radiance), path.brdfTechniquePdf, lightPdf);
      }
    }
    return VertexStage::Done;
  }
  // Glass has a vertex of its own: decided once here, so that a scene
  // without glass takes exactly the Phong steps below.
  if (hit->material->isGlass()) {
    hasShadow = extendPathAtGlass(scene, settings, path, *hit, sampler, shadow);
    return VertexStage::Done;
  }

  addEmissionFound(scene, settings, path, *hit);
  if (path.depth >= settings.maxDepth) return VertexStage::Done;

  const vec3 wo = -dir;
  const bool front = glm::dot(hit->ng, wo) > 0.0f;
  const ShadingFrame fr = shadingFrame(*hit, wo, front);

  const PhongBrdf brdf = scene.brdfAt(*hit);
  const float reflectance = phongReflectance(brdf);
  if (reflectance <= 0.0f) return VertexStage::Done;  // a black surface absorbs everything
  // Survival probability: 1 on the first vertices (any 0 < rho <= 1 is unbiased), then the reflectance.
  const float rho = path.depth < settings.rrStartDepth ? 1.0f : reflectance;

  // The same dimensions every vertex, whatever the strategy.
  const vec2 uLightPoint = sampler.get2D();
  const vec2 uChoice = sampler.get2D();  // x: whether to sample a light (q); y: survival, then which lobe
  const vec2 uDirection = sampler.get2D();

  // Sample a light: one shadow ray (seed items 2, 4, 5); the kernel weighs it.
  // A plain area light's point is left to the kernel (areaLight).
  bool hasLight = false, areaLight = false;
  if (settings.strategy != Strategy::Bsdf && !lights.empty() && takesLightSample(path, uChoice.x)) {
    const LightChoice choice = lights.choose(scene, hit->p, uLightPoint, lightSampling(settings), fr.ns);
    if (choice.kind == LightChoice::Kind::Sample) {
      const LightSample& ls = choice.sample;
      hasLight = true;
      pending.light = ls;
      for (int c = 0; c < 3; ++c) {
        lanes.lightWi[c][lane] = ls.wi[c];
        lanes.lightLi[c][lane] = ls.Li[c];
      }
      lanes.lightPdf[lane] = ls.pdf;
      lanes.lightIsDelta[lane] = ls.isDelta ? 1.0f : 0.0f;
    } else if (choice.kind == LightChoice::Kind::AreaTriangle) {
      hasLight = areaLight = true;
      const Triangle& t = scene.triangles[choice.triangle];
      const Material& m = scene.materials[t.material];
      const vec3 &p0 = scene.positions[t.v[0]], &p1 = scene.positions[t.v[1]], &p2 = scene.positions[t.v[2]];
      const vec3& ng = scene.triangleNormal(choice.triangle);
      for (int c = 0; c < 3; ++c) {
        lanes.x[c][lane] = hit->p[c];
        lanes.lightP0[c][lane] = p0[c];
        lanes.lightP1[c][lane] = p1[c];
        lanes.lightP2[c][lane] = p2[c];
        lanes.lightNg[c][lane] = ng[c];
        lanes.lightEmission[c][lane] = m.emission[c];
      }
      lanes.lightArea[lane] = scene.triangleArea(choice.triangle);
      lanes.lightDoubleSided[lane] = m.doubleSided ? 1.0f : 0.0f;
      lanes.lightSelectPdf[lane] = choice.pSelect;
      lanes.lightU[0][lane] = choice.u.x;
      lanes.lightU[1][lane] = choice.u.y;
      lanes.lightIsDelta[lane] = 0.0f;
      // The kernel's unselected inputs: defined, though it overwrites them here.
      for (int c = 0; c < 3; ++c) lanes.lightWi[c][lane] = lanes.lightLi[c][lane] = 0.0f;
      lanes.lightPdf[lane] = 0.0f;
      pending.light.normal = ng;
    }
  }
  pending.areaLight = areaLight;
  lanes.areaLight[lane] = areaLight ? 1.0f : 0.0f;
  for (int c = 0; c < 3; ++c) {
    lanes.ns[c][lane] = fr.ns[c];
    lanes.ng[c][lane] = fr.ng[c];
    lanes.wo[c][lane] = wo[c];
    lanes.kd[c][lane] = brdf.kd[c];
    lanes.ks[c][lane] = brdf.ks[c];
    lanes.throughput[c][lane] = path.throughput[c];
  }
  lanes.exponent[lane] = brdf.exponent;
  lanes.rho[lane] = rho;
  lanes.q[lane] = path.lightSampleProbability;
  lanes.uSurvive[lane] = uChoice.y;
  lanes.uDirection[0][lane] = uDirection.x;
  lanes.uDirection[1][lane] = uDirection.y;
  lanes.hasLight[lane] = hasLight ? 1.0f : 0.0f;
  pending.p = hit->p;
  return VertexStage::PhongPending;
}

namespace {
// Lane `lane` of a structure-of-arrays vector.
vec3 column(const float (*v)[kVertexLanes], int lane) { return vec3(v[0][lane], v[1][lane], v[2][lane]); }
}  // namespace

bool finishPhongVertex(PathState& path, const PhongVertexLanes& lanes, int lane, const PendingPhongVertex& pending,
                       ShadowRay& shadow) {
  const bool hasShadow = lanes.shadowValid[lane] != 0.0f, continues = lanes.nextValid[lane] != 0.0f;
  if (!hasShadow && !continues) return false;
  const vec3 spawnOrigin = offsetRayOrigin(pending.p, column(lanes.ng, lane));
  if (hasShadow) {
    const LightSample* ls = &pending.light;
    LightSample sampledInLanes;
    if (pending.areaLight) {
      // The kernel sampled the point (normal: the triangle's, set by beginVertex).
      sampledInLanes.isDelta = false;
      sampledInLanes.wi = column(lanes.lightWi, lane);
      sampledInLanes.Li = column(lanes.lightLi, lane);
      sampledInLanes.pdf = lanes.lightPdf[lane];
      sampledInLanes.distance = lanes.lightDistance[lane];
      sampledInLanes.point = column(lanes.lightPoint, lane);
      sampledInLanes.normal = pending.light.normal;
      ls = &sampledInLanes;
    }
    shadowRayTo(spawnOrigin, *ls, shadow);
    shadow.contribution = column(lanes.shadowContribution, lane);
    if (path.record)
      recordLightSample(path, *ls, path.throughput * column(lanes.lightF, lane) * ls->Li * lanes.lightCos[lane],
                        lanes.lightBrdfPdf[lane], shadow);
  }
  if (!continues) return hasShadow;
  path.throughput = column(lanes.nextThroughput, lane);
  path.brdfTechniquePdf = lanes.nextPdf[lane];
  path.previousPoint = pending.p;
  path.previousNormal = column(lanes.ns, lane);
  path.fromCameraOrDelta = false;
  path.ray.origin = spawnOrigin;
  path.ray.direction = column(lanes.nextWi, lane);
  ++path.depth;
  path.alive = true;
  return hasShadow;
}

bool extendPath(const Scene& scene, const IntegratorSettings& settings, PathState& path, const SurfacePoint* hit,
                Sampler& sampler, ShadowRay& shadow) {
  PhongVertexLanes lanes;  // only lane 0, and only what beginVertex writes, is read
  PendingPhongVertex pending{};
  bool hasShadow = false;
  if (beginVertex(scene, settings, path, hit, sampler, shadow, hasShadow, lanes, 0, pending) == VertexStage::Done)
    return hasShadow;
  shadePhongVertex(lanes, 0, phongVertexRule(settings));
  return finishPhongVertex(path, lanes, 0, pending, shadow);
}

Color pathRadiance(const Scene& scene, const IntegratorSettings& settings, const Ray& cameraRay, Sampler& sampler,
                   PathCounters& counters, float lightSampleProbability, TechniqueRecord* record) {
  ++counters.paths;
  PathState path(cameraRay);
  path.lightSampleProbability = lightSampleProbability;
  path.record = record;
  while (path.alive) {
    SurfacePoint hit;
    const bool found = scene.intersect(path.ray.origin, path.ray.direction, kInfinity, hit, counters.rays);
    ShadowRay shadow;
    if (extendPath(scene, settings, path, found ? &hit : nullptr, sampler, shadow) &&
        !scene.occluded(shadow.origin, shadow.direction, shadow.tMax, counters.rays))
      addUnblockedShadowRay(path, shadow);
  }
  return path.radiance;
}

}  // namespace tessera
