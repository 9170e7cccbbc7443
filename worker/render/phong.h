#pragma once
// The physically plausible Phong BRDF (Lafortune & Willems 1994; seed DIGEST
// items 8-11):
//   fr(wi, wo) = kd / pi + ks (e + 2) / (2 pi) cos^e(alpha),
//   alpha = angle between wi and R = 2 (n.wo) n - wo.
// Sampling picks the diffuse lobe with P(d) = max(kd) / (max(kd) + max(ks)) and
// the glossy one otherwise (both normalised by the original sum: the slide's
// bug fixed). The pdf is the mixture P(d) p_d(wi) + P(g) p_g(wi), the one
// function that sampling, the estimator and MIS all use.
//
// Directions are in world space; n is the shading normal on the side of wo.
#include <optional>
#include "math.h"

namespace tessera {

struct PhongBrdf {
  Color kd{0.0f};      // diffuse reflectance rhoD
  Color ks{0.0f};      // specular reflectance rhoS
  float exponent = 0;  // Phong exponent e >= 0

  // Scales kd and ks down per channel so that kd + ks <= 1 (energy
  // conservation); returns true if anything changed.
  bool enforceEnergyConservation();
};

struct BrdfSample {
  // A constructor, so that std::optional builds the sample in place: copying
  // a finished temporary into the optional stalled on store forwarding.
  BrdfSample(const vec3& wi_, const Color& weight_, float pdf_) : wi(wi_), weight(weight_), pdf(pdf_) {}
  vec3 wi;
  Color weight;  // fr * cos(n, wi) / pdf
  float pdf;     // mixture pdf, solid angle
};

// fr(wi, wo) without the cosine; 0 when wi or wo is below the surface.
Color evalPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi);

// Density over the whole sphere of the directions samplePhong proposes
// (the glossy lobe also proposes directions below the surface, which
// samplePhong then rejects: such a sample is wasted, not redrawn).
float pdfPhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi);

// Both of the above for one direction: they share cos^e(alpha), the costly part.
struct PhongEval {
  Color f;
  float pdf;
};
PhongEval evalPhongWithPdf(const PhongBrdf& brdf, const vec3& n, const vec3& wo, const vec3& wi);

// uLobe picks the lobe, u the direction. nullopt: the surface absorbs or the
// proposed direction is below the surface.
std::optional<BrdfSample> samplePhong(const PhongBrdf& brdf, const vec3& n, const vec3& wo, float uLobe,
                                      vec2 u);

// The survival probability rho of Russian roulette (seed item 1):
// max over channels of kd + ks, never above 1, and > 0 whenever fr != 0.
float phongReflectance(const PhongBrdf& brdf);

}  // namespace tessera
