#pragma once
// Light selection and light sampling (seed DIGEST items 2, 5, 6).
// Power selection (the seed's rule): all lights (emissive triangles,
// punctual lights, the environment) share one discrete distribution with
// probability proportional to power. Tree selection: the finite lights by
// their importance at the shading point (light_tree.h), the infinite ones
// (directional lights, the environment) by power, the two groups by their
// total power. Either way the selection probability multiplies every pdf
// below, so it enters the MIS weights.
// The environment's power and its directions come from one sampling table
// (environment.h): the full one for light sampling alone, the compensated one
// where MIS combines it with BRDF sampling. Each table has its own selection
// distribution (the environment's share is that table's integral, so with
// compensation the other lights get the samples the flat sky gave up), and
// sample() and every pdf below take the same `table`, so that both MIS
// weights see the pdf of what was actually sampled.
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>
#include "distribution.h"
#include "environment.h"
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

// How next-event estimation chooses a light, besides the point: the
// selection rule and the environment's table (integrator.cpp decides both).
struct LightSampling {
  LightSampling(LightSelection s = LightSelection::Power, EnvironmentTable t = EnvironmentTable::Full)
      : selection(s), table(t) {}
  LightSampling(EnvironmentTable t) : table(t) {}
  LightSelection selection = LightSelection::Power;
  EnvironmentTable table = EnvironmentTable::Full;
};

class LightSet {
 public:
  void build(const Scene& scene);
  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }

  // n: the shading normal at x, which tree selection weighs lights by (zero: unknown).
  std::optional<LightSample> sample(const Scene& scene, const vec3& x, float uSelect, vec2 u,
                                    LightSampling how = {}, const vec3& n = vec3(0.0f)) const;

  // pdf (solid angle at x, selection included) that light sampling from x
  // produces the point y on emissive triangle `tri` with unit geometric normal ny.
  float pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny,
                    LightSampling how = {}, const vec3& n = vec3(0.0f)) const;
  // pdf (solid angle, selection included) that light sampling picks a direction
  // whose pdf within the environment's `how.table` is environmentPdf (the
  // environment's selection probability is the same from every point).
  float pdfEnvironment(const Scene& scene, float environmentPdf, LightSampling how = {}) const;

  // The selection probability of each light kind, for tests (power selection,
  // or tree selection seen from x).
  float selectionProbabilityOfTriangle(uint32_t tri, EnvironmentTable table = EnvironmentTable::Full) const;
  float selectionProbabilityOfEnvironment(EnvironmentTable table = EnvironmentTable::Full) const;
  float selectionProbabilityOfPunctual(size_t index, EnvironmentTable table = EnvironmentTable::Full) const;
  float treeSelectionProbabilityOfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& n) const;
  float treeSelectionProbabilityOfPunctual(const Scene& scene, size_t index, const vec3& x, const vec3& n) const;

 private:
  enum class Kind : uint8_t { Triangle, Punctual, Environment };
  struct Entry {
    Kind kind;
    uint32_t index;
  };
  std::vector<Entry> entries_;
  const Distribution1D& selection(EnvironmentTable table) const {
    return table == EnvironmentTable::Compensated && !compensatedSelection_.empty() ? compensatedSelection_ : selection_;
  }

  std::vector<double> power_, compensatedPower_;  // per entry (compensatedPower_ empty without the compensated table)
  Distribution1D selection_;
  Distribution1D compensatedSelection_;  // empty unless the environment has a compensated table
  // Tree selection, built on first use: a scene rendered with power selection pays nothing for it.
  struct TreeSelection {
    LightTree tree;                         // over the finite entries
    std::vector<uint32_t> finiteEntries;    // tree leaf -> entry
    std::vector<int32_t> leafOfEntry;       // entry -> tree leaf, -1 for infinite ones
    std::vector<uint32_t> infiniteEntries;
    std::vector<int32_t> infiniteOfEntry;   // entry -> index in `infinite`, -1 for finite ones
    // Per environment table (Full, Compensated): the infinite entries by
    // power, and the infinite group's share of all the power.
    Distribution1D infinite[2];
    float pInfinite[2] = {0.0f, 0.0f};
  };
  const TreeSelection& treeSelection(const Scene& scene) const;
  float selectionProbability(const Scene& scene, size_t entry, const vec3& x, const vec3& n, LightSampling how) const;
  mutable std::once_flag treeOnce_;
  mutable std::unique_ptr<TreeSelection> tree_;
  std::vector<int32_t> triangleEntry_;  // triangle -> entry, -1 if it does not emit
  std::vector<int32_t> punctualEntry_;
  int32_t environmentEntry_ = -1;
};

}  // namespace tessera
