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

bool visible(const Scene& scene, const vec3& origin, const LightSample& ls, RayCounters& rays) {
  if (!std::isfinite(ls.distance)) return !scene.occluded(origin, ls.wi, kInfinity, rays);
  vec3 target = ls.point;
  if (!ls.isDelta) {
    // Lift the light point off its own surface, towards the shading point.
    const vec3 n = glm::dot(ls.normal, ls.wi) < 0.0f ? ls.normal : -ls.normal;
    target = offsetRayOrigin(ls.point, n);
  }
  return !scene.occluded(origin, target - origin, 1.0f - kShadowEpsilon, rays);
}

}  // namespace

Color pathRadiance(const Scene& scene, const IntegratorSettings& settings, const Ray& cameraRay, Sampler& sampler,
                   PathCounters& counters) {
  ++counters.paths;
  const LightSet& lights = scene.lights();
  const bool sampleLights = settings.strategy != Strategy::Bsdf && !lights.empty();

  Color radiance(0.0f), throughput(1.0f);
  vec3 origin = cameraRay.origin, dir = cameraRay.direction;
  // How the current ray was made: by the camera, or by BRDF sampling at
  // previousPoint with effective pdf rho * p_brdf (Russian roulette included).
  bool fromCamera = true;
  float brdfTechniquePdf = 0.0f;
  vec3 previousPoint(0.0f);

  // Weight of emission that the current ray found by itself.
  auto emissionWeight = [&](float lightTechniquePdf) {
    if (fromCamera || settings.strategy == Strategy::Bsdf) return 1.0f;
    if (settings.strategy == Strategy::Light) return 0.0f;  // light sampling already counted it
    return misWeight(settings.heuristic, brdfTechniquePdf, lightTechniquePdf);
  };

  for (int depth = 0;; ++depth) {
    SurfacePoint hit;
    if (!scene.intersect(origin, dir, kInfinity, hit, counters.rays)) {
      // Escaped: the environment (seed item 1, "no hit -> S += T Lenv(w)").
      if (scene.environment) {
        const Environment::Lookup env = scene.environment->lookup(dir);
        if (!isBlack(env.radiance)) {
          const float w = emissionWeight(fromCamera ? 0.0f : lights.pdfEnvironment(env.pdf));
          radiance += throughput * env.radiance * w;
        }
      }
      break;
    }

    // Emission found by this ray; the light technique's pdf of the same
    // point is converted from area to solid angle at previousPoint.
    const Color le = scene.emittedTowards(hit, -dir);
    if (!isBlack(le)) {
      const float w = emissionWeight(fromCamera ? 0.0f : lights.pdfTriangle(scene, hit.triangle, previousPoint, hit.p, hit.ng));
      radiance += throughput * le * w;
    }
    if (depth >= settings.maxDepth) break;

    // Shading frame on the side of the viewer; a shading normal that would
    // see the viewer from below the surface is replaced by the geometric one.
    const vec3 wo = -dir;
    const bool front = glm::dot(hit.ng, wo) > 0.0f;
    const vec3 ng = front ? hit.ng : -hit.ng;
    vec3 ns = front ? hit.ns : -hit.ns;
    if (glm::dot(ns, wo) <= 0.0f) ns = ng;

    const PhongBrdf brdf = scene.brdfAt(hit);
    const float reflectance = phongReflectance(brdf);
    if (reflectance <= 0.0f) break;  // a black surface absorbs everything
    // Survival probability: 1 on the first vertices (any 0 < rho <= 1 is unbiased), then the reflectance.
    const float rho = depth < settings.rrStartDepth ? 1.0f : reflectance;

    // The same dimensions every vertex, whatever the strategy.
    const vec2 uLightPoint = sampler.get2D();
    const vec2 uChoice = sampler.get2D();  // x: which light; y: survival, then which lobe
    const vec2 uDirection = sampler.get2D();

    const vec3 spawnOrigin = offsetRayOrigin(hit.p, ng);

    // Sample a light: one shadow ray (seed items 2, 4, 5).
    if (sampleLights) {
      const std::optional<LightSample> ls = lights.sample(scene, hit.p, uChoice.x, uLightPoint);
      if (ls && glm::dot(ng, ls->wi) > 0.0f) {
        const PhongEval fr = evalPhongWithPdf(brdf, ns, wo, ls->wi);
        if (!isBlack(fr.f) && visible(scene, spawnOrigin, *ls, counters.rays)) {
          // Delta lights: light sampling is the only technique, weight 1.
          float w = 1.0f;
          if (!ls->isDelta && settings.strategy == Strategy::Mis)
            w = misWeight(settings.heuristic, ls->pdf, rho * fr.pdf);
          radiance += throughput * fr.f * ls->Li * (glm::dot(ns, ls->wi) * w / ls->pdf);
        }
      }
    }

    // Russian roulette: continue with probability rho. Given survival,
    // uChoice.y / rho is again uniform in [0, 1) and independent of the
    // decision, so it can pick the lobe: one dimension fewer per vertex.
    if (uChoice.y >= rho) break;
    const float uLobe = std::min(uChoice.y / rho, kOneMinusEpsilon);

    // Sample the BRDF for the continuation ray (shared by direct and indirect light).
    const std::optional<BrdfSample> bs = samplePhong(brdf, ns, wo, uLobe, uDirection);
    if (!bs || glm::dot(ng, bs->wi) <= 0.0f) break;  // wasted sample: fr = 0 below the surface
    throughput *= bs->weight / rho;
    brdfTechniquePdf = rho * bs->pdf;
    previousPoint = hit.p;
    fromCamera = false;
    origin = spawnOrigin;
    dir = bs->wi;
  }
  return radiance;
}

}  // namespace tessera
