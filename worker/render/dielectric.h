#pragma once
// Glass: the dielectric BSDF of glTF's KHR_materials_transmission (+ _ior,
// + _volume), the one lobe beyond the seed's Phong.
//
// One interface between two dielectrics, seen from the side of wo (the
// direction towards the viewer). eta = (index of refraction on the far side)
// / (index on the side of wo): ior when wo is outside, 1 / ior inside.
//   smooth: a mirror reflection and a Snell refraction, both delta lobes,
//           chosen with the exact unpolarised Fresnel probability F and 1 - F.
//   rough:  the GGX (Trowbridge-Reitz) microfacet BSDF of Walter et al. 2007,
//           "Microfacet models for refraction through rough surfaces", with
//           alpha = roughness^2 (glTF's convention) and the height-correlated
//           Smith shadowing G2 = 1 / (1 + Lambda(wo) + Lambda(wi)).
//   thin:   a thin-walled sheet (glTF's default without KHR_materials_volume):
//           both faces at once, so the transmitted ray keeps its direction
//           (smooth), or leaves along the reflection lobe mirrored through the
//           tangent plane (rough); the sheet reflects the Fresnel F of one
//           interface with eta = ior, whichever side is seen.
//
// Transmission carries radiance, not importance: radiance in a medium of
// index n scales as n^2, so refraction multiplies it by 1 / eta^2 (Veach's
// thesis, 5.2). The transmitted part is tinted by `tint` (glTF: base colour).
//
// Directions are world space and unit; n is the shading normal on the side
// of wo. Every pdf is in solid angle; f is without the cosine.
#include <optional>
#include "math.h"
#include "phong.h"

namespace tessera {

// Unpolarised Fresnel reflectance of a smooth interface for light arriving
// at cos(theta_i) = cosI >= 0 on the side with index n_i, eta = n_t / n_i;
// 1 under total internal reflection (sin(theta_t) >= 1).
float fresnelDielectric(float cosI, float eta);

// Below this alpha the rough BSDF is a mirror to float precision (its lobe is
// narrower than 1e-3 rad), and it is sampled and evaluated as the smooth one.
constexpr float kSmoothAlpha = 1e-3f;

struct DielectricBsdf {
  float eta = 1.5f;    // far side over wo's side (see above)
  float alpha = 0.0f;  // GGX width, roughness^2
  bool thin = false;   // thin-walled: no bending, eta the same from both sides
  Color tint{1.0f};    // transmitted light is multiplied by it

  // Also at eta ~ 1 (not thin): the refracted lobe then narrows to the
  // straight-through delta, which the rough formulas cannot represent.
  bool isSmooth() const { return alpha < kSmoothAlpha || (!thin && std::abs(eta - 1.0f) < 1e-3f); }
};

// The mirror and the refracted direction of wo about a normal m on its side;
// refract returns nullopt under total internal reflection. (Thin-walled
// transmission is -wo instead.)
std::optional<vec3> refractDirection(const vec3& wo, const vec3& m, float eta);

struct DielectricEval {
  Color f{0.0f};     // f(wo, wi), radiance transport, no cosine
  float pdf = 0.0f;  // density of sampleDielectric's directions, solid angle
};

// The rough BSDF's value and sampling density at wi (zero for a smooth one:
// its lobes are deltas, which no other direction can hit).
DielectricEval evalDielectric(const DielectricBsdf& b, const vec3& n, const vec3& wo, const vec3& wi);

struct DielectricSample {
  vec3 wi;
  Color weight;     // f cos(n, wi) / pdf; for a delta lobe its weight exactly
  float pdf;        // solid angle; 0 for a delta lobe
  bool delta;       // a mirror or straight/Snell transmission: no MIS partner
  bool transmitted; // wi leaves on the far side of the surface
};

// uLobe picks reflection or transmission (with F and 1 - F), u the microfacet
// normal (rough only). Rough: the normal is drawn from the distribution of
// normals visible from wo (Heitz 2018, "Sampling the GGX distribution of
// visible normals"), D_wo(m) = G1(wo) max(0, wo.m) D(m) / cos(wo), rather
// than from D(m) |m.n|: its weights G2 / G1(wo) never exceed 1, where D(m)
// |m.n| sampling has weights that grow without bound at grazing wo. A
// direction that lands on the wrong side of the surface (a reflection below,
// a refraction above) is returned as nullopt: the sample is wasted, and
// evalDielectric's pdf counts only the directions that survive.
std::optional<DielectricSample> sampleDielectric(const DielectricBsdf& b, const vec3& n, const vec3& wo,
                                                 float uLobe, vec2 u);

// The survival probability rho of Russian roulette for glass: the brighter
// of the tint (transmission) and the normal-incidence Fresnel reflectance,
// so never 0 for a surface that reflects; at most 1.
float dielectricReflectance(const DielectricBsdf& b);

// A surface of glTF's transmission model: (1 - weight) * Phong + weight *
// dielectric, the components chosen stochastically.
struct GlassBsdf {
  PhongBrdf phong;
  DielectricBsdf dielectric;
  float weight = 1.0f;  // of the dielectric, (0, 1]
};

}  // namespace tessera
