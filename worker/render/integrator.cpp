#include "integrator.h"

#include <limits>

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

}  // namespace

bool extendPath(const Scene& scene, const IntegratorSettings& settings, PathState& path, const SurfacePoint* hit,
                Sampler& sampler, ShadowRay& shadow) {
  const LightSet& lights = scene.lights();
  const vec3 dir = path.ray.direction;

  // Weight of emission that the current ray found by itself.
  auto emissionWeight = [&](float lightTechniquePdf) {
    if (path.fromCamera || settings.strategy == Strategy::Bsdf) return 1.0f;
    if (settings.strategy == Strategy::Light) return 0.0f;  // light sampling already counted it
    return misWeight(settings.heuristic, path.brdfTechniquePdf, lightTechniquePdf);
  };

  path.alive = false;  // until a continuation ray is sampled
  if (!hit) {
    // Escaped: the environment (seed item 1, "no hit -> S += T Lenv(w)").
    if (scene.environment) {
      const Environment::Lookup env = scene.environment->lookup(dir);
      if (!isBlack(env.radiance)) {
        const float w = emissionWeight(path.fromCamera ? 0.0f : lights.pdfEnvironment(env.pdf));
        path.radiance += path.throughput * env.radiance * w;
      }
    }
    return false;
  }

  // Emission found by this ray; the light technique's pdf of the same
  // point is converted from area to solid angle at previousPoint.
  const Color le = scene.emittedTowards(*hit, -dir);
  if (!isBlack(le)) {
    const float w = emissionWeight(
        path.fromCamera ? 0.0f : lights.pdfTriangle(scene, hit->triangle, path.previousPoint, hit->p, hit->ng));
    path.radiance += path.throughput * le * w;
  }
  if (path.depth >= settings.maxDepth) return false;

  // Shading frame on the side of the viewer; a shading normal that would
  // see the viewer from below the surface is replaced by the geometric one.
  const vec3 wo = -dir;
  const bool front = glm::dot(hit->ng, wo) > 0.0f;
  const vec3 ng = front ? hit->ng : -hit->ng;
  vec3 ns = front ? hit->ns : -hit->ns;
  if (glm::dot(ns, wo) <= 0.0f) ns = ng;

  const PhongBrdf brdf = scene.brdfAt(*hit);
  const float reflectance = phongReflectance(brdf);
  if (reflectance <= 0.0f) return false;  // a black surface absorbs everything
  // Survival probability: 1 on the first vertices (any 0 < rho <= 1 is unbiased), then the reflectance.
  const float rho = path.depth < settings.rrStartDepth ? 1.0f : reflectance;

  // The same dimensions every vertex, whatever the strategy.
  const vec2 uLightPoint = sampler.get2D();
  const vec2 uChoice = sampler.get2D();  // x: which light; y: survival, then which lobe
  const vec2 uDirection = sampler.get2D();

  const vec3 spawnOrigin = offsetRayOrigin(hit->p, ng);

  // Sample a light: one shadow ray (seed items 2, 4, 5).
  bool hasShadow = false;
  if (settings.strategy != Strategy::Bsdf && !lights.empty()) {
    const std::optional<LightSample> ls = lights.sample(scene, hit->p, uChoice.x, uLightPoint);
    if (ls && glm::dot(ng, ls->wi) > 0.0f) {
      const PhongEval fr = evalPhongWithPdf(brdf, ns, wo, ls->wi);
      if (!isBlack(fr.f)) {
        // Delta lights: light sampling is the only technique, weight 1.
        float w = 1.0f;
        if (!ls->isDelta && settings.strategy == Strategy::Mis)
          w = misWeight(settings.heuristic, ls->pdf, rho * fr.pdf);
        shadowRayTo(spawnOrigin, *ls, shadow);
        shadow.contribution = path.throughput * fr.f * ls->Li * (glm::dot(ns, ls->wi) * w / ls->pdf);
        hasShadow = true;
      }
    }
  }

  // Russian roulette: continue with probability rho. Given survival,
  // uChoice.y / rho is again uniform in [0, 1) and independent of the
  // decision, so it can pick the lobe: one dimension fewer per vertex.
  if (uChoice.y >= rho) return hasShadow;
  const float uLobe = std::min(uChoice.y / rho, kOneMinusEpsilon);

  // Sample the BRDF for the continuation ray (shared by direct and indirect light).
  const std::optional<BrdfSample> bs = samplePhong(brdf, ns, wo, uLobe, uDirection);
  if (!bs || glm::dot(ng, bs->wi) <= 0.0f) return hasShadow;  // wasted sample: fr = 0 below the surface
  path.throughput *= bs->weight / rho;
  path.brdfTechniquePdf = rho * bs->pdf;
  path.previousPoint = hit->p;
  path.fromCamera = false;
  path.ray.origin = spawnOrigin;
  path.ray.direction = bs->wi;
  ++path.depth;
  path.alive = true;
  return hasShadow;
}

Color pathRadiance(const Scene& scene, const IntegratorSettings& settings, const Ray& cameraRay, Sampler& sampler,
                   PathCounters& counters) {
  ++counters.paths;
  PathState path(cameraRay);
  while (path.alive) {
    SurfacePoint hit;
    const bool found = scene.intersect(path.ray.origin, path.ray.direction, kInfinity, hit, counters.rays);
    ShadowRay shadow;
    if (extendPath(scene, settings, path, found ? &hit : nullptr, sampler, shadow) &&
        !scene.occluded(shadow.origin, shadow.direction, shadow.tMax, counters.rays))
      path.radiance += shadow.contribution;
  }
  return path.radiance;
}

}  // namespace tessera
