#pragma once
// Light selection and light sampling (seed DIGEST items 2, 5, 6).
// All lights (emissive triangles, punctual lights, the environment) share one
// discrete distribution with probability proportional to power; the selection
// probability multiplies every pdf below, so it enters the MIS weights.
#include <optional>
#include <vector>
#include "distribution.h"
#include "math.h"

namespace tessera {

class Scene;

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

  std::optional<LightSample> sample(const Scene& scene, const vec3& x, float uSelect, vec2 u) const;

  // pdf (solid angle at x, selection included) that light sampling from x
  // produces the point y on emissive triangle `tri` with unit geometric normal ny.
  float pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny) const;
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
