#include "phong.h"

#include <algorithm>
#include <cmath>
#include "warp.h"

namespace tessera {

namespace {

struct LobeProbabilities {
  float diffuse, glossy;
};

// cos(alpha) between wi and the mirror direction R of wo. R and wi are unit
// vectors only up to float rounding, and cos^e multiplies a relative error
// by e (0.3% at e = 1e4, enough to create energy): normalise, in double.
float cosToMirror(const vec3& n, const vec3& wo, const vec3& wi) {
  const glm::dvec3 r = mirror(glm::dvec3(wo), glm::dvec3(n)), w(wi);
  const double len = std::sqrt(glm::dot(r, r) * glm::dot(w, w));
  return len > 0.0 ? float(glm::dot(r, w) / len) : 0.0f;
}

LobeProbabilities lobeProbabilities(const PhongBrdf& brdf) {
  const float pd = maxComponent(brdf.kd), ps = maxComponent(brdf.ks);
  const float sum = pd + ps;
  if (sum <= 0.0f) return {0.0f, 0.0f};
  return {pd / sum, ps / sum};
}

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
  const LobeProbabilities p = lobeProbabilities(brdf);
  const float cosI = glm::dot(n, wi), cosO = glm::dot(n, wo);
  // The glossy lobe's pdf (e + 1) / (2 pi) cos^e(alpha) also gives the glossy
  // term of fr, (e + 2) / (2 pi) cos^e(alpha): one pow for both.
  const float lobePdf = p.glossy > 0.0f ? phongLobePdf(cosToMirror(n, wo, wi), brdf.exponent) : 0.0f;
  PhongEval r;
  r.pdf = p.diffuse * cosineHemispherePdf(cosI) + p.glossy * lobePdf;
  r.f = Color(0.0f);
  if (cosI > 0.0f && cosO > 0.0f)
    r.f = brdf.kd * kInvPi + brdf.ks * ((brdf.exponent + 2.0f) / (brdf.exponent + 1.0f) * lobePdf);
  return r;
}

Color evalPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  return evalPhongWithPdf(brdf, n, wo, wi).f;
}

float pdfPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  return evalPhongWithPdf(brdf, n, wo, wi).pdf;
}

std::optional<BrdfSample> samplePhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, float uLobe,
                                      vec2 u) {
  const LobeProbabilities p = lobeProbabilities(brdf);
  if (p.diffuse + p.glossy <= 0.0f || glm::dot(n, wo) <= 0.0f) return std::nullopt;

  if (p.glossy <= 0.0f) {
    // Lambertian: fr cos / pdf = (kd / pi) cos / (cos / pi) = kd exactly.
    const vec3 wi = Frame(n).toWorld(squareToCosineHemisphere(u));
    const float cosI = glm::dot(n, wi);
    if (!(cosI > 0.0f)) return std::nullopt;
    return std::optional<BrdfSample>(std::in_place, wi, brdf.kd, cosineHemispherePdf(cosI));
  }

  vec3 wi;
  if (uLobe < p.diffuse) {
    wi = Frame(n).toWorld(squareToCosineHemisphere(u));
  } else {
    wi = Frame(glm::normalize(mirror(wo, n))).toWorld(squareToPhongLobe(u, brdf.exponent));
  }
  const float cosI = glm::dot(n, wi);
  if (cosI <= 0.0f) return std::nullopt;  // below the surface: fr = 0, the sample is wasted

  const PhongEval e = evalPhongWithPdf(brdf, n, wo, wi);
  if (!(e.pdf > 0.0f)) return std::nullopt;
  return std::optional<BrdfSample>(std::in_place, wi, e.f * (cosI / e.pdf), e.pdf);
}

float phongReflectance(const PhongBrdf& brdf) {
  return std::min(1.0f, maxComponent(brdf.kd + brdf.ks));
}

}  // namespace tessera
