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
//   Auto:       by solid angle where area sampling fails, a triangle near x
//               for its size (its radius about its centroid more than
//               kNearRatio of the centroid's distance: there d^2 / cos_y
//               varies most over it), by area elsewhere, where it is as good
//               and cheaper (LightSet::prefersSolidAngle).
enum class TriangleSampling : uint8_t { Area, SolidAngle, Auto };

std::optional<TriangleSampling> parseTriangleSampling(const std::string& name);  // "area" | "solid_angle" | "auto"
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

enum class LightSelection { Power, Tree };
std::optional<LightSelection> parseLightSelection(const std::string& name);
const char* lightSelectionName(LightSelection s);

// How next-event estimation samples a light, besides the point: the
// selection rule, the environment's table and how triangles are sampled
// (integrator.cpp decides them; sample() and every pdf take the same).
struct LightSampling {
  LightSampling(LightSelection s = LightSelection::Power, EnvironmentTable t = EnvironmentTable::Full,
                TriangleSampling tri = TriangleSampling::Area)
      : selection(s), table(t), triangles(tri) {}
  LightSampling(EnvironmentTable t) : table(t) {}
  LightSampling(TriangleSampling tri) : triangles(tri) {}
  LightSelection selection = LightSelection::Power;
  EnvironmentTable table = EnvironmentTable::Full;
  TriangleSampling triangles = TriangleSampling::Area;
};

// What LightSet::choose leaves to its caller: nothing (no light), a whole
// sample, or a plain emissive triangle (constant emission, opaque) to be
// sampled by area, which the Phong vertex kernel does in lanes with
// sampleAreaTriangleLanes (area_light_lanes.h).
struct LightChoice {
  enum class Kind : uint8_t { None, Sample, AreaTriangle } kind = Kind::None;
  LightSample sample;     // Kind::Sample
  uint32_t triangle = 0;  // Kind::AreaTriangle: the triangle,
  float pSelect = 0.0f;   // the probability it was chosen with,
  vec2 u{0.0f};           // and the pair for its point
};

class LightSet {
 public:
  void build(const Scene& scene);
  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }

  // A light sample from one pair: u.x chooses the light and, rescaled to
  // where it fell in that light's share, is with u.y the point on it, so
  // that a stratified pair stays stratified over the lights together (the
  // two triangles of a quad light are sampled like one quad). n: the shading
  // normal at x, which tree selection weighs lights by (zero: unknown).
  std::optional<LightSample> sample(const Scene& scene, const vec3& x, vec2 u, LightSampling how = {},
                                    const vec3& n = vec3(0.0f)) const;
  // The same from a number that chooses the light and a pair for the point.
  std::optional<LightSample> sample(const Scene& scene, const vec3& x, float uSelect, vec2 u,
                                    LightSampling how = {}, const vec3& n = vec3(0.0f)) const;

  // sample(x, u, how, n) up to a plain triangle's area-sampled point, which
  // sampleAreaTriangle (or the lanes) completes with the same bits.
  LightChoice choose(const Scene& scene, const vec3& x, vec2 u, LightSampling how, const vec3& n) const;
  static std::optional<LightSample> sampleAreaTriangle(const Scene& scene, const vec3& x, uint32_t triangle,
                                                       float pSelect, vec2 u);

  // pdf (solid angle at x, selection included) that light sampling from x
  // with the same `how` produces the point y on emissive triangle `tri`
  // with unit geometric normal ny.
  float pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny,
                    LightSampling how = {}, const vec3& n = vec3(0.0f)) const;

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
  // Whether `how` samples emissive triangle `tri` from x by solid angle
  // (still subject to samplesBySolidAngle): always, never, or under Auto
  // where it is near for its size.
  static constexpr float kNearRatio = 0.5f;
  bool prefersSolidAngle(size_t entry, const vec3& x, TriangleSampling how) const;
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
  LightChoice choose(const Scene& scene, const vec3& x, float uSelect, vec2 u, LightSampling how, const vec3& n,
                     bool reuse) const;
  static std::optional<LightSample> complete(const Scene& scene, const vec3& x, const LightChoice& c);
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
  std::vector<uint8_t> plainEntry_;     // per entry: a triangle of constant emission, opaque
  // Per triangle entry (they come first), its centroid and (its radius about it / kNearRatio)^2, for Auto.
  std::vector<vec4> nearSphere_;
  std::vector<int32_t> punctualEntry_;
  int32_t environmentEntry_ = -1;
};

}  // namespace tessera
