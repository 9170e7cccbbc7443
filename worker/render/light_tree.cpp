#include "light_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tessera {

namespace {

float safeSqrt(float x) { return std::sqrt(std::max(0.0f, x)); }

// cos and sin of max(0, a - b) from those of a and b.
float cosSubClamped(float sinA, float cosA, float sinB, float cosB) {
  return cosA > cosB ? 1.0f : cosA * cosB + sinA * sinB;
}
float sinSubClamped(float sinA, float cosA, float sinB, float cosB) {
  return cosA > cosB ? 0.0f : sinA * cosB - cosA * sinB;
}

// Rodrigues: v turned by `angle` about the unit axis k.
vec3 rotate(const vec3& v, const vec3& k, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return v * c + glm::cross(k, v) * s + k * (glm::dot(k, v) * (1.0f - c));
}

// The smallest cone (of those this construction finds) holding both.
void unionCone(vec3& axis, float& cosTheta, const vec3& bAxis, float bCos) {
  if (cosTheta <= -1.0f) return;
  if (bCos <= -1.0f) {
    cosTheta = -1.0f;
    return;
  }
  const float thetaA = std::acos(std::clamp(cosTheta, -1.0f, 1.0f)), thetaB = std::acos(std::clamp(bCos, -1.0f, 1.0f));
  const float thetaD = std::acos(std::clamp(glm::dot(axis, bAxis), -1.0f, 1.0f));
  if (std::min(thetaD + thetaB, kPi) <= thetaA) return;  // b inside a
  if (std::min(thetaD + thetaA, kPi) <= thetaB) {       // a inside b
    axis = bAxis;
    cosTheta = bCos;
    return;
  }
  const float thetaO = 0.5f * (thetaA + thetaD + thetaB);
  const vec3 k = glm::cross(axis, bAxis);
  const float kl = glm::length(k);
  if (thetaO >= kPi || !(kl > 0.0f)) {
    cosTheta = -1.0f;
    return;
  }
  axis = glm::normalize(rotate(axis, k / kl, thetaO - thetaA));
  cosTheta = std::cos(thetaO);
}

LightBounds unionBounds(const LightBounds& a, const LightBounds& b) {
  if (!(a.power > 0.0f)) return b;
  if (!(b.power > 0.0f)) return a;
  LightBounds u = a;
  u.lo = glm::min(a.lo, b.lo);
  u.hi = glm::max(a.hi, b.hi);
  unionCone(u.axis, u.cosThetaO, b.axis, b.cosThetaO);
  u.cosThetaE = std::min(a.cosThetaE, b.cosThetaE);
  u.power = a.power + b.power;
  u.twoSided = a.twoSided || b.twoSided;
  return u;
}

}  // namespace

LightTree::Bounds LightTree::compact(const LightBounds& b) {
  Bounds c;
  c.centre = 0.5f * (b.lo + b.hi);
  const float halfDiagonal = 0.5f * glm::length(b.hi - b.lo);
  c.radius2 = halfDiagonal * halfDiagonal;
  c.axis = b.axis;
  c.cosThetaO = b.cosThetaO;
  c.sinThetaO = safeSqrt(1.0f - b.cosThetaO * b.cosThetaO);
  c.cosThetaE = b.cosThetaE;
  c.power = b.power;
  c.twoSided = b.twoSided;
  return c;
}

float LightTree::importance(const LightBounds& b, const vec3& x, const vec3& n) { return importance(compact(b), x, n); }

float LightTree::importance(const Bounds& b, const vec3& x, const vec3& n) {
  if (!(b.power > 0.0f)) return 0.0f;
  const vec3 toX = x - b.centre;
  const float dist2 = glm::dot(toX, toX);
  // Inside or near the box, 1/d^2 would explode: no closer than its half-diagonal.
  const float d2 = std::max(dist2, b.radius2);
  const float invDist = dist2 > 0.0f ? 1.0f / std::sqrt(dist2) : 0.0f;
  // The half-angle of the box's bounding sphere seen from x (everything when inside).
  const float cosB = dist2 > b.radius2 ? safeSqrt(1.0f - b.radius2 / dist2) : -1.0f;
  const float sinB = safeSqrt(1.0f - cosB * cosB);
  float cosThetaP = 1.0f;  // a node that emits every way (point lights, mixed orientations) faces x
  if (b.cosThetaO > -1.0f) {
    float cosW = dist2 > 0.0f ? glm::dot(toX, b.axis) * invDist : 1.0f;
    if (b.twoSided) cosW = std::abs(cosW);
    const float sinW = safeSqrt(1.0f - cosW * cosW);
    const float cosX = cosSubClamped(sinW, cosW, b.sinThetaO, b.cosThetaO);
    const float sinX = sinSubClamped(sinW, cosW, b.sinThetaO, b.cosThetaO);
    cosThetaP = cosSubClamped(sinX, cosX, sinB, cosB);
    if (cosThetaP <= b.cosThetaE) return 0.0f;
  }
  float importance = b.power * cosThetaP / d2;
  if (n.x != 0.0f || n.y != 0.0f || n.z != 0.0f) {
    const float cosI = dist2 > 0.0f ? std::abs(glm::dot(toX, n)) * invDist : 1.0f;
    const float sinI = safeSqrt(1.0f - cosI * cosI);
    importance *= cosSubClamped(sinI, cosI, sinB, cosB);
  }
  return std::isfinite(importance) ? importance : 0.0f;
}

LightTree::LightTree(const std::vector<LightBounds>& lights) {
  trail_.assign(lights.size(), 0);
  std::vector<uint32_t> ids;
  for (uint32_t i = 0; i < lights.size(); ++i)
    if (lights[i].power > 0.0f) ids.push_back(i);
  if (ids.empty()) return;
  nodes_.reserve(2 * ids.size());
  std::vector<LightBounds> full;
  full.reserve(2 * ids.size());
  build(ids, 0, ids.size(), lights, 0, 0, full);
}

int32_t LightTree::build(std::vector<uint32_t>& ids, size_t begin, size_t end, const std::vector<LightBounds>& lights,
                         uint64_t trail, int depth, std::vector<LightBounds>& full) {
  const int32_t index = int32_t(nodes_.size());
  nodes_.emplace_back();
  full.emplace_back();
  if (end - begin <= kLeafLights) {
    // In light index order: the leaf's weights are summed the same way everywhere.
    std::sort(ids.begin() + long(begin), ids.begin() + long(end));
    Node& leaf = nodes_[size_t(index)];
    leaf.first = uint32_t(leafLights_.size());
    leaf.count = uint32_t(end - begin);
    LightBounds all = lights[ids[begin]];
    for (size_t i = begin; i < end; ++i) {
      const uint32_t light = ids[i];
      leafLights_.push_back(light);
      leafBounds_.push_back(compact(lights[light]));
      trail_[light] = trail;
      if (i > begin) all = unionBounds(all, lights[light]);
    }
    full[size_t(index)] = all;
    leaf.bounds = compact(all);
    return index;
  }
  // Split at the median of the centroids along their widest axis; ties by
  // light index, so the halves (and so the tree) are the same on any standard library.
  vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (size_t i = begin; i < end; ++i) {
    const vec3 c = 0.5f * (lights[ids[i]].lo + lights[ids[i]].hi);
    lo = glm::min(lo, c);
    hi = glm::max(hi, c);
  }
  const vec3 extent = hi - lo;
  const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
  const size_t mid = begin + (end - begin) / 2;
  std::nth_element(ids.begin() + long(begin), ids.begin() + long(mid), ids.begin() + long(end), [&](uint32_t a, uint32_t b) {
    const float ca = lights[a].lo[axis] + lights[a].hi[axis], cb = lights[b].lo[axis] + lights[b].hi[axis];
    return ca < cb || (ca == cb && a < b);
  });
  // Depth 64 would overflow the trail; a median split halves the lights, so 2^64 of them would be needed.
  const int32_t left = build(ids, begin, mid, lights, trail, depth + 1, full);
  const int32_t right = build(ids, mid, end, lights, trail | (uint64_t(1) << depth), depth + 1, full);
  Node& n = nodes_[size_t(index)];
  n.left = left;
  n.right = right;
  full[size_t(index)] = unionBounds(full[size_t(left)], full[size_t(right)]);
  n.bounds = compact(full[size_t(index)]);
  return index;
}

float LightTree::leftProbability(const Node& node, const vec3& x, const vec3& n) const {
  const Bounds &l = nodes_[size_t(node.left)].bounds, &r = nodes_[size_t(node.right)].bounds;
  const float i0 = importance(l, x, n), i1 = importance(r, x, n);
  // Where the bounds rule out both children (they are tighter than their
  // parent's), by power: then every light keeps a probability, and the
  // probabilities always sum to 1 (such a light then contributes nothing).
  if (i0 + i1 > 0.0f) return i0 / (i0 + i1);
  return l.power / (l.power + r.power);
}

float LightTree::leafWeights(const Node& leaf, const vec3& x, const vec3& n, float* weights) const {
  float total = 0.0f;
  for (uint32_t i = 0; i < leaf.count; ++i) total += weights[i] = importance(leafBounds_[leaf.first + i], x, n);
  if (total > 0.0f) return total;
  // Ruled out, all of them (the merged bounds above did not): by power, as leftProbability.
  for (uint32_t i = 0; i < leaf.count; ++i) total += weights[i] = leafBounds_[leaf.first + i].power;
  return total;
}

LightTree::Choice LightTree::sample(const vec3& x, const vec3& n, float u) const {
  if (nodes_.empty()) return {-1, 0.0f};
  float pmf = 1.0f;
  const Node* node = &nodes_[0];
  while (!node->isLeaf()) {
    const float p0 = leftProbability(*node, x, n);
    if (u < p0) {
      u = std::min(u / p0, kOneMinusEpsilon);
      pmf *= p0;
      node = &nodes_[size_t(node->left)];
    } else {
      u = std::min((u - p0) / (1.0f - p0), kOneMinusEpsilon);
      pmf *= 1.0f - p0;
      node = &nodes_[size_t(node->right)];
    }
  }
  float weights[kLeafLights];
  const float total = leafWeights(*node, x, n, weights);
  // The first light whose running sum passes u x total (one of positive weight).
  const float target = u * total;
  float sum = 0.0f;
  uint32_t chosen = 0;
  for (uint32_t i = 0; i < node->count; ++i) {
    if (!(weights[i] > 0.0f)) continue;
    chosen = i;
    sum += weights[i];
    if (target < sum) break;
  }
  return {int32_t(leafLights_[node->first + chosen]), pmf * (weights[chosen] / total)};
}

float LightTree::pmf(const vec3& x, const vec3& n, uint32_t light) const {
  if (nodes_.empty() || light >= trail_.size()) return 0.0f;
  float pmf = 1.0f;
  const Node* node = &nodes_[0];
  for (int depth = 0; !node->isLeaf(); ++depth) {
    const float p0 = leftProbability(*node, x, n);
    if (trail_[light] >> depth & 1) {
      pmf *= 1.0f - p0;
      node = &nodes_[size_t(node->right)];
    } else {
      pmf *= p0;
      node = &nodes_[size_t(node->left)];
    }
  }
  for (uint32_t i = 0; i < node->count; ++i)
    if (leafLights_[node->first + i] == light) {
      float weights[kLeafLights];
      const float total = leafWeights(*node, x, n, weights);
      return pmf * (weights[i] / total);
    }
  return 0.0f;  // a light of zero power: not in the tree
}

}  // namespace tessera
