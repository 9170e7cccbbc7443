#pragma once
// Light selection and light sampling (seed DIGEST items 2, 5, 6).
// All lights (emissive triangles, punctual lights, the environment) share one
// discrete distribution with probability proportional to power; the selection
// probability multiplies every pdf below, so it enters the MIS weights.
#include <optional>
#include <string>
#include <vector>
#include "distribution.h"
#include "math.h"

namespace tessera {

class Scene;
struct SphericalTriangle;

// How a point on an emissive triangle is sampled from a shading point x.
//   Area:       uniform by area, p(wi) = d^2 / (A cos_y) in solid angle: the
//               seed's technique (DIGEST item 2), whose 1/pdf grows without
//               bound for a light seen up close or at a grazing angle.
//   SolidAngle: uniform in the solid angle Omega that the triangle subtends
//               at x (Arvo 1995, spherical_triangle.h), p(wi) = 1 / Omega,
//               wherever that is well conditioned; by area where the
//               triangle is tiny or edge-on as seen from x (see
//               LightSet::samplesBySolidAngle). The choice depends on x and
//               the triangle only, so that light sampling and pdfTriangle,
//               which both MIS weights read, agree.
enum class TriangleSampling : uint8_t { Area, SolidAngle };

std::optional<TriangleSampling> parseTriangleSampling(const std::string& name);  // "area" | "solid_angle"
const char* triangleSamplingName(TriangleSampling t);

struct LightSample {
  vec3 wi;          // unit direction from the shading point towards the light
  float distance;   // to the sampled point; infinity for environment and directional lights
  Color Li;         // radiance arriving (delta lights: intensity / distance^2, or irradiance)
  float pdf;        // solid angle, times the selection probability; delta lights: the selection probability
  bool isDelta;     // a point, spot or directional light: only light sampling can find it
  vec3 point;       // the sampled point (finite lights)
  vec3 normal;      // its geometric normal (area lights), for the shadow-ray offset
};

class LightSet {
 public:
  void build(const Scene& scene);
  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }

  // A light and a direction towards it from x; emissive triangles sampled as
  // `triangles` says.
  std::optional<LightSample> sample(const Scene& scene, const vec3& x, float uSelect, vec2 u,
                                    TriangleSampling triangles) const;

  // pdf (solid angle at x, selection included) that light sampling from x
  // with the same `triangles` produces the point y on emissive triangle
  // `tri` with unit geometric normal ny.
  float pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny,
                    TriangleSampling triangles) const;

  // Solid-angle sampling's domain: the triangle subtends between kMin and
  // kMax steradians at x. Below kMin (a triangle that is tiny or edge-on as
  // seen from x) area sampling is as good, |x-y|^2 / cos_y being nearly
  // constant over it, and Arvo's construction would lose precision; kMax
  // keeps away from x on the triangle itself (2 pi), a hemisphere that no
  // ray from x can hit through the plane. (pbrt-v4 uses 3e-4 and 6.22 in
  // float; in double the construction stays exact to ~1e-7 far past both.)
  static constexpr double kMinSolidAngle = 1e-6;
  static constexpr double kMaxSolidAngle = 2.0 * 3.14159265358979323846 - 1e-4;
  static bool samplesBySolidAngle(const SphericalTriangle& seen);
  // pdf (solid angle, selection included) that light sampling picks a direction
  // whose pdf within the environment's own sampling is environmentPdf.
  float pdfEnvironment(float environmentPdf) const { return selectionProbabilityOfEnvironment() * environmentPdf; }

  // The selection probability of each light kind, for tests.
  float selectionProbabilityOfTriangle(uint32_t tri) const;
  float selectionProbabilityOfEnvironment() const;
  float selectionProbabilityOfPunctual(size_t index) const;

 private:
  enum class Kind : uint8_t { Triangle, Punctual, Environment };
  struct Entry {
    Kind kind;
    uint32_t index;
  };
  std::vector<Entry> entries_;
  Distribution1D selection_;
  std::vector<int32_t> triangleEntry_;  // triangle -> entry, -1 if it does not emit
  std::vector<int32_t> punctualEntry_;
  int32_t environmentEntry_ = -1;
};

}  // namespace tessera
