#pragma once
// Light selection and light sampling (seed DIGEST items 2, 5, 6).
// All lights (emissive triangles, punctual lights, the environment) share one
// discrete distribution with probability proportional to power; the selection
// probability multiplies every pdf below, so it enters the MIS weights.
// The environment's power and its directions come from one sampling table
// (environment.h): the full one for light sampling alone, the compensated one
// where MIS combines it with BRDF sampling. Each table has its own selection
// distribution (the environment's share is that table's integral, so with
// compensation the other lights get the samples the flat sky gave up), and
// sample() and every pdf below take the same `table`, so that both MIS
// weights see the pdf of what was actually sampled.
#include <optional>
#include <vector>
#include "distribution.h"
#include "environment.h"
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

  std::optional<LightSample> sample(const Scene& scene, const vec3& x, float uSelect, vec2 u,
                                    EnvironmentTable table = EnvironmentTable::Full) const;

  // pdf (solid angle at x, selection included) that light sampling from x
  // produces the point y on emissive triangle `tri` with unit geometric normal ny.
  float pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny,
                    EnvironmentTable table = EnvironmentTable::Full) const;
  // pdf (solid angle, selection included) that light sampling picks a direction
  // whose pdf within the environment's `table` is environmentPdf.
  float pdfEnvironment(float environmentPdf, EnvironmentTable table = EnvironmentTable::Full) const {
    return selectionProbabilityOfEnvironment(table) * environmentPdf;
  }

  // The selection probability of each light kind, for tests.
  float selectionProbabilityOfTriangle(uint32_t tri, EnvironmentTable table = EnvironmentTable::Full) const;
  float selectionProbabilityOfEnvironment(EnvironmentTable table = EnvironmentTable::Full) const;
  float selectionProbabilityOfPunctual(size_t index, EnvironmentTable table = EnvironmentTable::Full) const;

 private:
  enum class Kind : uint8_t { Triangle, Punctual, Environment };
  struct Entry {
    Kind kind;
    uint32_t index;
  };
  const Distribution1D& selection(EnvironmentTable table) const {
    return table == EnvironmentTable::Compensated && !compensatedSelection_.empty() ? compensatedSelection_ : selection_;
  }

  std::vector<Entry> entries_;
  Distribution1D selection_;
  Distribution1D compensatedSelection_;  // empty unless the environment has a compensated table
  std::vector<int32_t> triangleEntry_;  // triangle -> entry, -1 if it does not emit
  std::vector<int32_t> punctualEntry_;
  int32_t environmentEntry_ = -1;
};

}  // namespace tessera
