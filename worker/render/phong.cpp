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

Color evalPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  const float cosI = glm::dot(n, wi), cosO = glm::dot(n, wo);
  if (cosI <= 0.0f || cosO <= 0.0f) return Color(0.0f);
  Color f = brdf.kd * kInvPi;
  if (!isBlack(brdf.ks)) {
    const float cosAlpha = cosToMirror(n, wo, wi);
    f += brdf.ks * ((brdf.exponent + 2.0f) / kTwoPi * powCos(cosAlpha, brdf.exponent));
  }
  return f;
}

float pdfPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi) {
  const LobeProbabilities p = lobeProbabilities(brdf);
  float pdf = 0.0f;
  if (p.diffuse > 0.0f) pdf += p.diffuse * cosineHemispherePdf(glm::dot(n, wi));
  if (p.glossy > 0.0f) pdf += p.glossy * phongLobePdf(cosToMirror(n, wo, wi), brdf.exponent);
  return pdf;
}

std::optional<BrdfSample> samplePhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, float uLobe,
                                      vec2 u) {
  const LobeProbabilities p = lobeProbabilities(brdf);
  if (p.diffuse + p.glossy <= 0.0f || glm::dot(n, wo) <= 0.0f) return std::nullopt;

  vec3 wi;
  if (uLobe < p.diffuse) {
    wi = Frame(n).toWorld(squareToCosineHemisphere(u));
  } else {
    wi = Frame(glm::normalize(mirror(wo, n))).toWorld(squareToPhongLobe(u, brdf.exponent));
  }
  const float cosI = glm::dot(n, wi);
  if (cosI <= 0.0f) return std::nullopt;  // below the surface: fr = 0, the sample is wasted

  const float pdf = pdfPhong(brdf, n, wo, wi);
  if (!(pdf > 0.0f)) return std::nullopt;
  return BrdfSample{wi, evalPhong(brdf, n, wo, wi) * (cosI / pdf), pdf};
}

float phongReflectance(const PhongBrdf& brdf) {
  return std::min(1.0f, maxComponent(brdf.kd + brdf.ks));
}

}  // namespace tessera
