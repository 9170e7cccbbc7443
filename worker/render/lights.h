#pragma once
// Light selection and light sampling (seed DIGEST items 2, 5, 6).
// Power selection (the seed's rule): all lights (emissive triangles,
// punctual lights, the environment) share one discrete distribution with
// probability proportional to power. Tree selection: the finite lights by
// their importance at the shading point (light_tree.h), the infinite ones
// (directional lights, the environment) by power, the two groups by their
// total power. Either way the selection probability multiplies every pdf
// below, so it enters the MIS weights.
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>
#include "distribution.h"
#include "light_tree.h"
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

enum class LightSelection { Power, Tree };
std::optional<LightSelection> parseLightSelection(const std::string& name);
const char* lightSelectionName(LightSelection s);

class LightSet {
 public:
  void build(const Scene& scene);
  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }

  // n: the shading normal at x, which tree selection weighs lights by (zero: unknown).
  std::optional<LightSample> sample(const Scene& scene, const vec3& x, float uSelect, vec2 u,
                                    LightSelection selection = LightSelection::Power, const vec3& n = vec3(0.0f)) const;

  // pdf (solid angle at x, selection included) that light sampling from x
  // produces the point y on emissive triangle `tri` with unit geometric normal ny.
  float pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny,
                    LightSelection selection = LightSelection::Power, const vec3& n = vec3(0.0f)) const;
  // pdf (solid angle, selection included) that light sampling picks a direction
  // whose pdf within the environment's own sampling is environmentPdf (the
  // environment's selection probability is the same from every point).
  float pdfEnvironment(const Scene& scene, float environmentPdf, LightSelection selection = LightSelection::Power) const;

  // The selection probability of each light kind, for tests (power selection,
  // or tree selection seen from x).
  float selectionProbabilityOfTriangle(uint32_t tri) const;
  float selectionProbabilityOfEnvironment() const;
  float selectionProbabilityOfPunctual(size_t index) const;
  float treeSelectionProbabilityOfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& n) const;
  float treeSelectionProbabilityOfPunctual(const Scene& scene, size_t index, const vec3& x, const vec3& n) const;

 private:
  enum class Kind : uint8_t { Triangle, Punctual, Environment };
  struct Entry {
    Kind kind;
    uint32_t index;
  };
  std::vector<Entry> entries_;
  std::vector<double> power_;  // per entry
  Distribution1D selection_;
  // Tree selection, built on first use: a scene rendered with power selection pays nothing for it.
  struct TreeSelection {
    LightTree tree;                         // over the finite entries
    std::vector<uint32_t> finiteEntries;    // tree leaf -> entry
    std::vector<int32_t> leafOfEntry;       // entry -> tree leaf, -1 for infinite ones
    Distribution1D infinite;                // over the infinite entries, by power
    std::vector<uint32_t> infiniteEntries;
    std::vector<int32_t> infiniteOfEntry;   // entry -> index in `infinite`, -1 for finite ones
    float pInfinite = 0.0f;                 // the infinite group's share of the power
  };
  const TreeSelection& treeSelection(const Scene& scene) const;
  float selectionProbability(const Scene& scene, size_t entry, const vec3& x, const vec3& n, LightSelection selection) const;
  mutable std::once_flag treeOnce_;
  mutable std::unique_ptr<TreeSelection> tree_;
  std::vector<int32_t> triangleEntry_;  // triangle -> entry, -1 if it does not emit
  std::vector<int32_t> punctualEntry_;
  int32_t environmentEntry_ = -1;
};

}  // namespace tessera
