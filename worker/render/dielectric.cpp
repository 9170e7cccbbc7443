#include "dielectric.h"

#include <algorithm>
#include <cmath>

#include "lane_transcendentals.h"

namespace tessera {

namespace {

// ---- GGX in the local frame (z = n), Walter et al. 2007 eqs. 33-34.

// D(m) = alpha^2 / (pi (cos^2(theta_m) (alpha^2 - 1) + 1)^2), for m.z > 0.
float ggxD(const vec3& m, float alpha) {
  if (m.z <= 0.0f) return 0.0f;
  const float a2 = alpha * alpha;
  const float t = m.z * m.z * (a2 - 1.0f) + 1.0f;
  return a2 / (kPi * t * t);
}

// Smith's Lambda(v) = (sqrt(1 + alpha^2 tan^2(theta_v)) - 1) / 2, either side of the surface.
float ggxLambda(const vec3& v, float alpha) {
  const float z2 = v.z * v.z;
  if (z2 <= 0.0f) return INFINITY;
  const float tan2 = std::max(0.0f, 1.0f - z2) / z2;
  return 0.5f * (std::sqrt(1.0f + alpha * alpha * tan2) - 1.0f);
}

float ggxG1(const vec3& v, float alpha) { return 1.0f / (1.0f + ggxLambda(v, alpha)); }

// Height-correlated masking and shadowing (Heitz 2014, eq. 99).
float ggxG2(const vec3& wo, const vec3& wi, float alpha) {
  return 1.0f / (1.0f + ggxLambda(wo, alpha) + ggxLambda(wi, alpha));
}

// Density of the visible normals from wo (wo.z > 0): G1(wo) max(0, wo.m) D(m) / wo.z.
float visibleNormalPdf(const vec3& wo, const vec3& m, float alpha) {
  const float om = glm::dot(wo, m);
  if (om <= 0.0f) return 0.0f;
  return ggxG1(wo, alpha) * om * ggxD(m, alpha) / wo.z;
}

// Heitz 2018: stretch wo to the unit-roughness configuration, where the
// visible normals project to a disk made of two half disks (the lower one
// scaled by (1 + cos) / 2 for the part hidden behind the hemisphere), pick
// a point there, lift it onto the hemisphere and unstretch the normal.
vec3 sampleVisibleNormal(const vec3& wo, float alpha, vec2 u) {
  const vec3 v = glm::normalize(vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float len2 = v.x * v.x + v.y * v.y;
  const vec3 t1 = len2 > 0.0f ? vec3(-v.y, v.x, 0.0f) / std::sqrt(len2) : vec3(1.0f, 0.0f, 0.0f);
  const vec3 t2 = glm::cross(v, t1);
  const float r = std::sqrt(u.x);
  const LaneSinCos<float> phi = laneSinCos2Pi(u.y);
  const float p1 = r * phi.cos;
  const float s = 0.5f * (1.0f + v.z);
  const float p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * r * phi.sin;
  const vec3 h = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * v;
  return glm::normalize(vec3(alpha * h.x, alpha * h.y, std::max(0.0f, h.z)));
}

// The thin sheet's transmission is its reflection mirrored through the tangent plane.
vec3 flipThroughSurface(const vec3& w) { return vec3(w.x, w.y, -w.z); }

// eta seen by a thin sheet's Fresnel term and refraction: none bends, and
// the radiance leaves in the medium it came from (no 1 / eta^2).
float radianceScale(const DielectricBsdf& b) { return b.thin ? 1.0f : 1.0f / (b.eta * b.eta); }

}  // namespace

float fresnelDielectric(float cosI, float eta) {
  cosI = std::clamp(cosI, 0.0f, 1.0f);
  const float sin2T = (1.0f - cosI * cosI) / (eta * eta);
  if (sin2T >= 1.0f) return 1.0f;  // total internal reflection
  const float cosT = std::sqrt(1.0f - sin2T);
  // The amplitude ratios for light polarised perpendicular (s) and parallel
  // (p) to the plane of incidence; unpolarised light reflects their mean power.
  const float rs = (cosI - eta * cosT) / (cosI + eta * cosT);
  const float rp = (eta * cosI - cosT) / (eta * cosI + cosT);
  return 0.5f * (rs * rs + rp * rp);
}

std::optional<vec3> refractDirection(const vec3& wo, const vec3& m, float eta) {
  // Snell: the tangential part of the refracted direction is that of -wo over eta.
  const float cosI = glm::dot(wo, m);
  const float sin2T = (1.0f - cosI * cosI) / (eta * eta);
  if (sin2T >= 1.0f) return std::nullopt;
  const float cosT = std::sqrt(1.0f - sin2T);
  return -wo / eta + (cosI / eta - cosT) * m;
}

DielectricEval evalDielectric(const DielectricBsdf& b, const vec3& n, const vec3& wo, const vec3& wi) {
  DielectricEval r;
  if (b.isSmooth()) return r;
  const Frame frame(n);
  const vec3 o = frame.toLocal(wo), i = frame.toLocal(wi);
  if (o.z <= 0.0f || i.z == 0.0f) return r;
  const float alpha = b.alpha;

  if (i.z > 0.0f || b.thin) {
    // Reflection (or the thin sheet's mirrored reflection): the half vector
    // m = (wo + wi) / |wo + wi|, Jacobian d(omega_m) / d(omega_i) = 1 / (4 wo.m).
    const bool transmitted = i.z < 0.0f;
    const vec3 ir = transmitted ? flipThroughSurface(i) : i;
    const vec3 m = glm::normalize(o + ir);
    const float om = glm::dot(o, m);
    if (!(om > 0.0f)) return r;
    const float F = fresnelDielectric(om, b.eta);
    const float D = ggxD(m, alpha), G = ggxG2(o, ir, alpha);
    const float lobe = transmitted ? 1.0f - F : F;
    const float value = lobe * D * G / (4.0f * o.z * ir.z);
    r.f = transmitted ? b.tint * value : Color(value);
    r.pdf = lobe * visibleNormalPdf(o, m, alpha) / (4.0f * om);
    return r;
  }

  // Refraction: the generalised half vector is parallel to wo + eta wi
  // (Snell), turned to the side of n; wo must see its front, wi its back.
  vec3 m = o + b.eta * i;
  const float len2 = glm::dot(m, m);
  if (!(len2 > 0.0f)) return r;
  m *= 1.0f / std::sqrt(len2);
  if (m.z < 0.0f) m = -m;
  const float om = glm::dot(o, m), im = glm::dot(i, m);
  if (!(om > 0.0f) || !(im < 0.0f)) return r;
  const float F = fresnelDielectric(om, b.eta);
  const float denom = om + b.eta * im;
  // d(omega_m) / d(omega_i) = eta^2 |wi.m| / (wo.m + eta wi.m)^2 (Walter eq. 17).
  const float jacobian = b.eta * b.eta * -im / (denom * denom);
  const float D = ggxD(m, alpha), G = ggxG2(o, i, alpha);
  // Walter eq. 21 in radiance form: the importance-form eta^2 of the
  // numerator cancels against radiance's 1 / eta^2.
  const float value = (1.0f - F) * D * G * om * -im / (o.z * -i.z * denom * denom);
  r.f = b.tint * value;
  r.pdf = (1.0f - F) * visibleNormalPdf(o, m, alpha) * jacobian;
  return r;
}

std::optional<DielectricSample> sampleDielectric(const DielectricBsdf& b, const vec3& n, const vec3& wo,
                                                 float uLobe, vec2 u) {
  const float cosO = glm::dot(n, wo);
  if (!(cosO > 0.0f)) return std::nullopt;

  if (b.isSmooth()) {
    // Reflect with probability F: the estimator's weight F / F = 1; refract
    // with 1 - F: weight (1 - F) tint / eta^2 / (1 - F).
    const float F = fresnelDielectric(cosO, b.eta);
    if (uLobe < F) return DielectricSample{mirror(wo, n), Color(1.0f), 0.0f, true, false};
    if (b.thin) return DielectricSample{-wo, b.tint, 0.0f, true, true};
    const std::optional<vec3> wt = refractDirection(wo, n, b.eta);
    if (!wt) return std::nullopt;  // F = 1 there, so uLobe < F: unreachable but for rounding
    return DielectricSample{glm::normalize(*wt), b.tint * radianceScale(b), 0.0f, true, true};
  }

  const Frame frame(n);
  const vec3 o = frame.toLocal(wo);
  const float alpha = b.alpha;
  const vec3 m = sampleVisibleNormal(o, alpha, u);
  const float om = glm::dot(o, m);
  if (!(om > 0.0f)) return std::nullopt;
  const float F = fresnelDielectric(om, b.eta);
  const float pdfM = visibleNormalPdf(o, m, alpha);
  const float g1 = ggxG1(o, alpha);

  if (uLobe < F || b.thin) {
    const bool transmitted = uLobe >= F;
    const vec3 ir = 2.0f * om * m - o;
    if (ir.z <= 0.0f) return std::nullopt;  // below the surface: the sample is wasted
    // f cos / pdf = (lobe D G2 / (4 cos_o cos_i)) cos_i / (lobe G1 wo.m D / (cos_o 4 wo.m)) = G2 / G1.
    const float weight = ggxG2(o, ir, alpha) / g1;
    const float lobe = transmitted ? 1.0f - F : F;
    const vec3 wi = frame.toWorld(transmitted ? flipThroughSurface(ir) : ir);
    return DielectricSample{wi, transmitted ? b.tint * weight : Color(weight), lobe * pdfM / (4.0f * om), false,
                            transmitted};
  }

  const std::optional<vec3> t = refractDirection(o, m, b.eta);
  if (!t) return std::nullopt;
  const vec3 i = glm::normalize(*t);
  if (i.z >= 0.0f) return std::nullopt;  // refracted above the surface: wasted
  const float im = glm::dot(i, m);
  const float denom = om + b.eta * im;
  const float pdf = (1.0f - F) * pdfM * b.eta * b.eta * -im / (denom * denom);
  // As for reflection, f cos / pdf = G2 / G1(wo), here times tint / eta^2.
  const float weight = ggxG2(o, i, alpha) / g1;
  return DielectricSample{frame.toWorld(i), b.tint * (weight * radianceScale(b)), pdf, false, true};
}

float dielectricReflectance(const DielectricBsdf& b) {
  const float f0 = (b.eta - 1.0f) / (b.eta + 1.0f);
  return std::min(1.0f, std::max(maxComponent(b.tint), f0 * f0));
}

}  // namespace tessera
