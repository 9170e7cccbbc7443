#include "ray_pool.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bench {

namespace {

using tessera::vec3;

// splitmix64: a small, fast, well-mixed generator; quality is ample here.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed * 0x9e3779b97f4a7c15ull + 0x632be59bd9b4e019ull) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) * (1.0f / 16777216.0f); }  // [0, 1)

 private:
  uint64_t state_;
};

// Picks triangles with probability proportional to their area.
class AreaSampler {
 public:
  AreaSampler(const tessera::Scene& scene, bool emissiveOnly) : scene_(scene) {
    double total = 0.0;
    for (uint32_t t = 0; t < scene.triangles.size(); ++t) {
      if (emissiveOnly && !scene.materials[scene.triangles[t].material].isEmissive()) continue;
      const float a = scene.triangleArea(t);
      if (!(a > 0.0f) || !std::isfinite(a)) continue;
      total += a;
      ids_.push_back(t);
      cdf_.push_back(total);
    }
    for (double& c : cdf_) c /= total;
  }
  bool empty() const { return ids_.empty(); }

  // A uniformly random point on the selected surface, with its unit geometric normal.
  void sample(Rng& rng, vec3& p, vec3& n) const {
    const double u = rng.uniform();
    const size_t k = std::min(size_t(std::upper_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin()), ids_.size() - 1);
    const tessera::Triangle& t = scene_.triangles[ids_[k]];
    const vec3 &p0 = scene_.positions[t.v[0]], &p1 = scene_.positions[t.v[1]], &p2 = scene_.positions[t.v[2]];
    float b1 = rng.uniform(), b2 = rng.uniform();
    if (b1 + b2 > 1.0f) {
      b1 = 1.0f - b1;
      b2 = 1.0f - b2;
    }
    p = (1.0f - b1 - b2) * p0 + b1 * p1 + b2 * p2;
    n = glm::normalize(glm::cross(p1 - p0, p2 - p0));
  }

 private:
  const tessera::Scene& scene_;
  std::vector<uint32_t> ids_;
  std::vector<double> cdf_;
};

vec3 uniformSphere(Rng& rng) {
  const float z = 1.0f - 2.0f * rng.uniform();
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 6.283185307f * rng.uniform();
  return vec3(r * std::cos(phi), r * std::sin(phi), z);
}

vec3 uniformHemisphere(Rng& rng, const vec3& n) {
  const vec3 d = uniformSphere(rng);
  return glm::dot(d, n) < 0.0f ? -d : d;
}

float liftDistance(const tessera::Scene& scene) {
  return 1e-4f * std::max(glm::length(scene.boundsMax() - scene.boundsMin()), 1e-3f);
}

CompactRay makeRay(const vec3& o, const vec3& d, float tfar) {
  CompactRay r;
  for (int k = 0; k < 3; ++k) {
    r.org[k] = o[k];
    r.dir[k] = d[k];
  }
  r.tfar = tfar;
  return r;
}

constexpr float kInfinity = std::numeric_limits<float>::infinity();

}  // namespace

std::vector<CompactRay> makeIntersectRays(const tessera::Scene& scene, size_t count, uint64_t seed) {
  std::vector<CompactRay> rays;
  const AreaSampler surfaces(scene, false);
  if (surfaces.empty()) return rays;
  rays.reserve(count);
  Rng rng(seed);
  const float lift = liftDistance(scene);
  for (size_t i = 0; i < count; ++i) {
    vec3 p, n;
    surfaces.sample(rng, p, n);
    rays.push_back(makeRay(p + lift * n, uniformHemisphere(rng, n), kInfinity));
  }
  return rays;
}

std::vector<CompactRay> makeOccludedRays(const tessera::Scene& scene, size_t count, uint64_t seed) {
  std::vector<CompactRay> rays;
  const AreaSampler surfaces(scene, false), emitters(scene, true);
  if (surfaces.empty()) return rays;
  rays.reserve(count);
  Rng rng(seed ^ 0x5deece66dull);
  const float lift = liftDistance(scene);
  for (size_t i = 0; i < count; ++i) {
    vec3 p, n;
    surfaces.sample(rng, p, n);
    if (emitters.empty()) {
      rays.push_back(makeRay(p + lift * n, uniformHemisphere(rng, n), kInfinity));
      continue;
    }
    // A shadow segment to the light, as next event estimation traces it
    // (direction = target - origin, tfar = 1 - 1e-5). A few tries to find a
    // pair that faces each other; the path tracer traces no others.
    vec3 q, m;
    emitters.sample(rng, q, m);
    for (int attempt = 1; attempt < 16 && !(glm::dot(n, q - p) > 0.0f && glm::dot(m, p - q) > 0.0f); ++attempt) {
      surfaces.sample(rng, p, n);
      emitters.sample(rng, q, m);
    }
    const vec3 o = p + lift * n;
    const vec3 target = q + lift * (glm::dot(m, p - q) > 0.0f ? m : -m);
    rays.push_back(makeRay(o, target - o, 1.0f - 1e-5f));
  }
  return rays;
}

void flattenGeometry(const tessera::Scene& scene, std::vector<float>& positions, std::vector<uint32_t>& indices) {
  positions.clear();
  indices.clear();
  positions.reserve(scene.positions.size() * 3);
  for (const vec3& p : scene.positions) positions.insert(positions.end(), {p.x, p.y, p.z});
  indices.reserve(scene.triangles.size() * 3);
  for (const tessera::Triangle& t : scene.triangles) indices.insert(indices.end(), {t.v[0], t.v[1], t.v[2]});
}

}  // namespace bench
