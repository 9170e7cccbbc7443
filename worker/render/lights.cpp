#include "lights.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

#include "scene.h"
#include "area_light_lanes.h"
#include "spherical_triangle.h"
#include "warp.h"

namespace tessera {

namespace {

float sceneRadius(const Scene& scene) {
  return std::max(0.5f * glm::length(scene.boundsMax() - scene.boundsMin()), 1e-3f);
}

// The product of float factors, left to right, rounded as float arithmetic
// rounds it (each step's double product of two floats is exact, so rounding
// it to float is the float multiply), but carried on in double where a float
// would overflow: a light of absurd but finite intensity, or a directional
// light over a vast scene, still gets a finite power.
double floatProduct(std::initializer_list<float> factors) {
  double p = 1.0;
  for (float f : factors) {
    p *= double(f);
    // float(p) rounds as the float multiply would, to FLT_MAX just past it too.
    if (std::isfinite(float(p))) p = double(float(p));
  }
  return p;
}

double punctualPower(const PunctualLight& l, float radius) {
  const float lum = luminance(l.intensity);
  switch (l.type) {
    case PunctualType::Point:
      return floatProduct({4.0f, kPi, lum});
    case PunctualType::Spot:
      return floatProduct({2.0f, kPi, 1.0f - 0.5f * (l.cosInner + l.cosOuter), lum});
    case PunctualType::Directional:
    default:
      return floatProduct({kPi, radius, radius, lum});
  }
}

// glTF KHR_lights_punctual spot falloff.
float spotAttenuation(const PunctualLight& l, const vec3& towardsPoint) {
  const float cd = glm::dot(l.direction, towardsPoint);
  const float scale = 1.0f / std::max(0.001f, l.cosInner - l.cosOuter);
  const float t = std::clamp((cd - l.cosOuter) * scale, 0.0f, 1.0f);
  return t * t;
}

// Emissive triangle `tri` as seen from x.
SphericalTriangle seenFrom(const Scene& scene, uint32_t tri, const vec3& x) {
  const Triangle& t = scene.triangles[tri];
  return sphericalTriangle(x, scene.positions[t.v[0]], scene.positions[t.v[1]], scene.positions[t.v[2]]);
}

}  // namespace

std::optional<TriangleSampling> parseTriangleSampling(const std::string& name) {
  if (name == "area") return TriangleSampling::Area;
  if (name == "solid_angle") return TriangleSampling::SolidAngle;
  if (name == "auto") return TriangleSampling::Auto;
  return std::nullopt;
}

const char* triangleSamplingName(TriangleSampling t) {
  switch (t) {
    case TriangleSampling::Area: return "area";
    case TriangleSampling::SolidAngle: return "solid_angle";
    default: return "auto";
  }
}

bool LightSet::prefersSolidAngle(size_t entry, const vec3& x, TriangleSampling how) const {
  if (how != TriangleSampling::Auto) return how == TriangleSampling::SolidAngle;
  const vec4& sphere = nearSphere_[entry];
  const vec3 d = x - vec3(sphere);
  return sphere.w > glm::dot(d, d);
}

bool LightSet::samplesBySolidAngle(const SphericalTriangle& seen) {
  return seen.solidAngle >= kMinSolidAngle && seen.solidAngle <= kMaxSolidAngle;
}

void LightSet::build(const Scene& scene) {
  std::vector<double> power;
  triangleEntry_.assign(scene.triangles.size(), -1);
  for (uint32_t i = 0; i < scene.triangles.size(); ++i) {
    const Material& m = scene.materials[scene.triangles[i].material];
    if (!m.isEmissive()) continue;
    const float area = scene.triangleArea(i);
    if (!(area > 0.0f) || !std::isfinite(area)) continue;  // degenerate: never hit, never sampled
    Color e = m.emission;
    if (m.emissionTexture.used()) e *= scene.textures[size_t(m.emissionTexture.index)].average();
    const double p = double(kPi) * area * luminance(e) * (m.doubleSided ? 2.0 : 1.0);
    if (!(p > 0.0)) continue;
    triangleEntry_[i] = int32_t(entries_.size());
    entries_.push_back({Kind::Triangle, i});
    plainEntry_.push_back(!m.emissionTexture.used() && !m.hasCoverage());
    power.push_back(p);
    const Triangle& t = scene.triangles[i];
    const vec3 &p0 = scene.positions[t.v[0]], &p1 = scene.positions[t.v[1]], &p2 = scene.positions[t.v[2]];
    const vec3 c = (p0 + p1 + p2) * (1.0f / 3.0f);
    const float r2 = std::max(glm::dot(p0 - c, p0 - c), std::max(glm::dot(p1 - c, p1 - c), glm::dot(p2 - c, p2 - c)));
    nearSphere_.emplace_back(c, r2 / (kNearRatio * kNearRatio));
  }
  const float radius = sceneRadius(scene);
  punctualEntry_.assign(scene.punctualLights.size(), -1);
  for (uint32_t i = 0; i < scene.punctualLights.size(); ++i) {
    const double p = punctualPower(scene.punctualLights[i], radius);
    if (!(p > 0.0)) continue;
    punctualEntry_[i] = int32_t(entries_.size());
    entries_.push_back({Kind::Punctual, i});
    plainEntry_.push_back(0);
    power.push_back(p);
  }
  // The environment's power: its luminance integral over the sphere, through
  // the disk of the scene's radius that a distant light illuminates.
  const auto environmentPower = [&](EnvironmentTable table) {
    return double(kPi) * radius * radius * scene.environment->integratedLuminance(table);
  };
  if (scene.environment && scene.environment->integratedLuminance() > 0.0f) {
    environmentEntry_ = int32_t(entries_.size());
    entries_.push_back({Kind::Environment, 0});
    plainEntry_.push_back(0);
    power.push_back(environmentPower(EnvironmentTable::Full));
  }
  if (environmentEntry_ >= 0 && scene.environment->isCompensated()) {
    compensatedPower_ = power;
    compensatedPower_[size_t(environmentEntry_)] = environmentPower(EnvironmentTable::Compensated);
    compensatedSelection_ = Distribution1D(compensatedPower_);
  }
  power_ = power;
  selection_ = Distribution1D(std::move(power));
}

std::optional<LightSelection> parseLightSelection(const std::string& name) {
  if (name == "power") return LightSelection::Power;
  if (name == "tree") return LightSelection::Tree;
  return std::nullopt;
}

const char* lightSelectionName(LightSelection s) { return s == LightSelection::Tree ? "tree" : "power"; }

const LightSet::TreeSelection& LightSet::treeSelection(const Scene& scene) const {
  std::call_once(treeOnce_, [&] {
    auto t = std::make_unique<TreeSelection>();
    std::vector<LightBounds> bounds;
    std::vector<double> infinitePower[2];
    double finiteTotal = 0.0, infiniteTotal[2] = {0.0, 0.0};
    const std::vector<double>& compensated = compensatedPower_.empty() ? power_ : compensatedPower_;
    // The tree keeps powers in float: relative to the brightest finite light,
    // so that one beyond FLT_MAX (a finite double, see floatProduct) stays finite.
    double maxFinitePower = 0.0;
    for (uint32_t k = 0; k < entries_.size(); ++k)
      if (entries_[k].kind == Kind::Triangle ||
          (entries_[k].kind == Kind::Punctual && scene.punctualLights[entries_[k].index].type != PunctualType::Directional))
        maxFinitePower = std::max(maxFinitePower, power_[k]);
    t->leafOfEntry.assign(entries_.size(), -1);
    t->infiniteOfEntry.assign(entries_.size(), -1);
    for (uint32_t k = 0; k < entries_.size(); ++k) {
      const Entry& e = entries_[k];
      LightBounds b;
      b.power = maxFinitePower > 0.0 ? float(power_[k] / maxFinitePower) : 0.0f;
      bool finite = true;
      if (e.kind == Kind::Triangle) {
        const Triangle& tri = scene.triangles[e.index];
        b.lo = b.hi = scene.positions[tri.v[0]];
        for (uint32_t v : tri.v) {
          b.lo = glm::min(b.lo, scene.positions[v]);
          b.hi = glm::max(b.hi, scene.positions[v]);
        }
        // One normal, emitting over the hemisphere around it (both, when double-sided).
        b.axis = scene.emitterPoint(e.index, 1.0f / 3.0f, 1.0f / 3.0f).ng;
        b.cosThetaO = 1.0f;
        b.cosThetaE = 0.0f;
        b.twoSided = scene.materials[tri.material].doubleSided;
      } else if (e.kind == Kind::Punctual && scene.punctualLights[e.index].type != PunctualType::Directional) {
        const PunctualLight& l = scene.punctualLights[e.index];
        b.lo = b.hi = l.position;
        if (l.type == PunctualType::Spot) {
          // Full intensity inside the inner cone, falling to 0 at the outer one.
          b.axis = l.direction;
          b.cosThetaO = std::clamp(l.cosInner, -1.0f, 1.0f);
          b.cosThetaE = std::cos(std::max(0.0f, std::acos(std::clamp(l.cosOuter, -1.0f, 1.0f)) -
                                                    std::acos(std::clamp(l.cosInner, -1.0f, 1.0f))));
        } else {
          b.cosThetaO = -1.0f;  // every direction
          b.cosThetaE = 0.0f;
        }
      } else {
        finite = false;
      }
      if (finite) {
        t->leafOfEntry[k] = int32_t(bounds.size());
        t->finiteEntries.push_back(k);
        bounds.push_back(b);
        finiteTotal += power_[k];
      } else {
        t->infiniteOfEntry[k] = int32_t(t->infiniteEntries.size());
        t->infiniteEntries.push_back(k);
        for (int table = 0; table < 2; ++table) {
          const double p = table == 0 ? power_[k] : compensated[k];
          infinitePower[table].push_back(p);
          infiniteTotal[table] += p;
        }
      }
    }
    t->tree = LightTree(bounds);
    for (int table = 0; table < 2; ++table) {
      t->infinite[table] = Distribution1D(std::move(infinitePower[table]));
      t->pInfinite[table] =
          bounds.empty() ? 1.0f : float(infiniteTotal[table] / (finiteTotal + infiniteTotal[table]));
    }
    tree_ = std::move(t);
  });
  return *tree_;
}

float LightSet::selectionProbability(const Scene& scene, size_t k, const vec3& x, const vec3& n,
                                     LightSampling how) const {
  if (how.selection == LightSelection::Power) return selection(how.table).pmf(k);
  const TreeSelection& t = treeSelection(scene);
  const int table = int(how.table);
  if (t.leafOfEntry[k] >= 0) return (1.0f - t.pInfinite[table]) * t.tree.pmf(x, n, uint32_t(t.leafOfEntry[k]));
  return t.pInfinite[table] * t.infinite[table].pmf(size_t(t.infiniteOfEntry[k]));
}

std::optional<LightSample> LightSet::complete(const Scene& scene, const vec3& x, const LightChoice& c) {
  switch (c.kind) {
    case LightChoice::Kind::Sample: return c.sample;
    case LightChoice::Kind::AreaTriangle: return sampleAreaTriangle(scene, x, c.triangle, c.pSelect, c.u);
    default: return std::nullopt;
  }
}

std::optional<LightSample> LightSet::sample(const Scene& scene, const vec3& x, vec2 u, LightSampling how,
                                            const vec3& n) const {
  return complete(scene, x, choose(scene, x, u.x, u, how, n, true));
}

std::optional<LightSample> LightSet::sample(const Scene& scene, const vec3& x, float uSelect, vec2 u,
                                            LightSampling how, const vec3& n) const {
  return complete(scene, x, choose(scene, x, uSelect, u, how, n, false));
}

LightChoice LightSet::choose(const Scene& scene, const vec3& x, vec2 u, LightSampling how, const vec3& n) const {
  return choose(scene, x, u.x, u, how, n, true);
}

std::optional<LightSample> LightSet::sampleAreaTriangle(const Scene& scene, const vec3& x, uint32_t tri,
                                                        float pSelect, vec2 u) {
  const Triangle& t = scene.triangles[tri];
  const Material& m = scene.materials[t.material];
  auto lanes = [](const vec3& v) { return LaneVec3<float>{v.x, v.y, v.z}; };
  const auto a = sampleAreaTriangleLanes(lanes(x), lanes(scene.positions[t.v[0]]), lanes(scene.positions[t.v[1]]),
                                         lanes(scene.positions[t.v[2]]), lanes(scene.triangleNormal(tri)),
                                         scene.triangleArea(tri), lanes(m.emission), m.doubleSided, pSelect, u.x, u.y);
  if (!a.valid) return std::nullopt;
  LightSample s;
  s.isDelta = false;
  s.wi = vec3(a.wi.x, a.wi.y, a.wi.z);
  s.distance = a.distance;
  s.Li = Color(a.li.x, a.li.y, a.li.z);
  s.pdf = a.pdf;
  s.point = vec3(a.point.x, a.point.y, a.point.z);
  s.normal = scene.triangleNormal(tri);
  return s;
}

LightChoice LightSet::choose(const Scene& scene, const vec3& x, float uSelect, vec2 u, LightSampling how,
                             const vec3& n, bool reuse) const {
  LightChoice choice;
  if (entries_.empty()) return choice;
  size_t k;
  float pSelect;
  // Where in the chosen light's share of [0, 1) uSelect fell: uniform again,
  // and the point's first coordinate when the pair is reused.
  float rest = u.x;
  if (how.selection == LightSelection::Power) {
    const Distribution1D& select = selection(how.table);
    if (entries_.size() == 1) k = 0;
    else k = select.sample(uSelect, &rest);
    pSelect = select.pmf(k);
  } else {
    const TreeSelection& t = treeSelection(scene);
    const int table = int(how.table);
    const float pInfinite = t.pInfinite[table];
    if (uSelect < pInfinite) {
      const float v = std::min(uSelect / pInfinite, kOneMinusEpsilon);
      const size_t i = t.infinite[table].sample(v, &rest);
      k = t.infiniteEntries[i];
      pSelect = pInfinite * t.infinite[table].pmf(i);
    } else {
      const float v = std::min((uSelect - pInfinite) / (1.0f - pInfinite), kOneMinusEpsilon);
      const LightTree::Choice c = t.tree.sample(x, n, v, &rest);
      if (c.light < 0) return choice;  // an empty tree
      k = t.finiteEntries[size_t(c.light)];
      pSelect = (1.0f - pInfinite) * c.pmf;
    }
    if (!(pSelect > 0.0f)) return choice;
  }
  if (reuse) u.x = rest;
  const Entry& e = entries_[k];
  LightSample s;
  s.isDelta = false;
  s.normal = vec3(0.0f);
  switch (e.kind) {
    case Kind::Triangle: {
      if (prefersSolidAngle(k, x, how.triangles)) {
        const SphericalTriangle seen = seenFrom(scene, e.index, x);
        if (samplesBySolidAngle(seen)) {
          // A direction uniform in the triangle's solid angle, p(wi) = 1 / Omega,
          // and the point of the triangle it sees (kept off the edges, as below).
          const std::optional<glm::dvec3> w = sampleSphericalTriangle(seen, u);
          if (!w) return choice;
          const Triangle& t = scene.triangles[e.index];
          const std::optional<glm::dvec2> bw =
              barycentricsAlong(x, *w, scene.positions[t.v[0]], scene.positions[t.v[1]], scene.positions[t.v[2]]);
          if (!bw) return choice;
          const vec2 b = Scene::insideTriangle(float(bw->x), float(bw->y));
          const SurfacePoint y = scene.emitterPoint(e.index, b.x, b.y);
          // The direction the shadow ray takes is the one to the point found.
          const vec3 d = y.p - x;
          const float dist2 = glm::dot(d, d);
          if (!(dist2 > 0.0f)) return choice;
          s.distance = std::sqrt(dist2);
          s.wi = d / s.distance;
          if (!(std::abs(glm::dot(y.ng, s.wi)) > 0.0f)) return choice;
          s.Li = scene.emittedTowards(y, -s.wi);
          if (y.material->hasCoverage()) s.Li *= scene.coverage(e.index, y.barycentric);
          if (isBlack(s.Li)) return choice;
          s.pdf = pSelect * float(1.0 / seen.solidAngle);
          s.point = y.p;
          s.normal = y.ng;
          break;
        }
      }
      // Area sampling, converted to solid angle: p(wi) = (1/A) |x-y|^2 / cos_y.
      // A plain emitter's point is the caller's (area_light_lanes.h), in lanes or not.
      if (plainEntry_[k]) {
        choice.kind = LightChoice::Kind::AreaTriangle;
        choice.triangle = e.index;
        choice.pSelect = pSelect;
        choice.u = u;
        return choice;
      }
      // (Kept off the edges: a light touching a wall must not aim shadow rays at the wall's plane.)
      const vec2 uniform = squareToUniformTriangle(u);
      const vec2 b = Scene::insideTriangle(uniform.x, uniform.y);
      const SurfacePoint y = scene.emitterPoint(e.index, b.x, b.y);
      vec3 d = y.p - x;
      const float dist2 = glm::dot(d, d);
      if (!(dist2 > 0.0f)) return choice;
      s.distance = std::sqrt(dist2);
      s.wi = d / s.distance;
      const float cosY = std::abs(glm::dot(y.ng, s.wi));
      if (!(cosY > 0.0f)) return choice;
      s.Li = scene.emittedTowards(y, -s.wi);
      if (y.material->hasCoverage()) s.Li *= scene.coverage(e.index, y.barycentric);
      if (isBlack(s.Li)) return choice;
      s.pdf = pSelect * dist2 / (scene.triangleArea(e.index) * cosY);
      s.point = y.p;
      s.normal = y.ng;
      break;
    }
    case Kind::Punctual: {
      const PunctualLight& l = scene.punctualLights[e.index];
      s.isDelta = true;
      s.pdf = pSelect;
      if (l.type == PunctualType::Directional) {
        s.wi = -l.direction;
        s.distance = std::numeric_limits<float>::infinity();
        s.Li = l.intensity;
        s.point = vec3(0.0f);
      } else {
        const vec3 d = l.position - x;
        const float dist2 = glm::dot(d, d);
        if (!(dist2 > 0.0f)) return choice;
        s.distance = std::sqrt(dist2);
        s.wi = d / s.distance;
        s.Li = l.intensity / dist2;
        if (l.type == PunctualType::Spot) s.Li *= spotAttenuation(l, -s.wi);
        s.point = l.position;
      }
      if (isBlack(s.Li)) return choice;
      break;
    }
    case Kind::Environment: {
      const std::optional<EnvironmentSample> es = scene.environment->sample(u, how.table);
      if (!es) return choice;
      s.wi = es->direction;
      s.distance = std::numeric_limits<float>::infinity();
      s.Li = es->radiance;
      s.pdf = pSelect * es->pdf;
      s.point = vec3(0.0f);
      if (isBlack(s.Li)) return choice;
      break;
    }
  }
  if (!(s.pdf > 0.0f) || !std::isfinite(s.pdf)) return choice;
  choice.kind = LightChoice::Kind::Sample;
  choice.sample = s;
  return choice;
}

float LightSet::pdfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& y, const vec3& ny,
                            LightSampling how, const vec3& n) const {
  const int32_t k = triangleEntry_[tri];
  if (k < 0) return 0.0f;
  if (prefersSolidAngle(size_t(k), x, how.triangles)) {
    // The same tests on the same (x, triangle) as sample() made.
    const SphericalTriangle seen = seenFrom(scene, tri, x);
    if (samplesBySolidAngle(seen)) return selectionProbability(scene, size_t(k), x, n, how) * float(1.0 / seen.solidAngle);
  }
  const vec3 d = y - x;
  const float dist2 = glm::dot(d, d);
  const float cosY = std::abs(glm::dot(ny, d)) / std::sqrt(dist2);
  if (!(cosY > 0.0f)) return 0.0f;
  return selectionProbability(scene, size_t(k), x, n, how) * dist2 / (scene.triangleArea(tri) * cosY);
}

float LightSet::pdfEnvironment(const Scene& scene, float environmentPdf, LightSampling how) const {
  if (environmentEntry_ < 0) return 0.0f;
  // The infinite group's probabilities are the same from every point; only the tree's depend on x.
  return selectionProbability(scene, size_t(environmentEntry_), vec3(0.0f), vec3(0.0f), how) * environmentPdf;
}

float LightSet::treeSelectionProbabilityOfTriangle(const Scene& scene, uint32_t tri, const vec3& x, const vec3& n) const {
  const int32_t k = tri < triangleEntry_.size() ? triangleEntry_[tri] : -1;
  return k < 0 ? 0.0f : selectionProbability(scene, size_t(k), x, n, LightSelection::Tree);
}

float LightSet::treeSelectionProbabilityOfPunctual(const Scene& scene, size_t index, const vec3& x, const vec3& n) const {
  const int32_t k = index < punctualEntry_.size() ? punctualEntry_[index] : -1;
  return k < 0 ? 0.0f : selectionProbability(scene, size_t(k), x, n, LightSelection::Tree);
}

float LightSet::selectionProbabilityOfTriangle(uint32_t tri, EnvironmentTable table) const {
  const int32_t k = tri < triangleEntry_.size() ? triangleEntry_[tri] : -1;
  return k < 0 ? 0.0f : selection(table).pmf(size_t(k));
}

float LightSet::selectionProbabilityOfEnvironment(EnvironmentTable table) const {
  return environmentEntry_ < 0 ? 0.0f : selection(table).pmf(size_t(environmentEntry_));
}

float LightSet::selectionProbabilityOfPunctual(size_t index, EnvironmentTable table) const {
  const int32_t k = index < punctualEntry_.size() ? punctualEntry_[index] : -1;
  return k < 0 ? 0.0f : selection(table).pmf(size_t(k));
}

}  // namespace tessera
