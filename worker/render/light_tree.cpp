#include "light_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tessera {

namespace {

float safeSqrt(float x) { return std::sqrt(std::max(0.0f, x)); }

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

namespace {

ImportanceBounds<float> compact(const LightBounds& b) {
  ImportanceBounds<float> c;
  c.centreX = 0.5f * (b.lo.x + b.hi.x);
  c.centreY = 0.5f * (b.lo.y + b.hi.y);
  c.centreZ = 0.5f * (b.lo.z + b.hi.z);
  const float halfDiagonal = 0.5f * glm::length(b.hi - b.lo);
  c.radius2 = halfDiagonal * halfDiagonal;
  c.axisX = b.axis.x;
  c.axisY = b.axis.y;
  c.axisZ = b.axis.z;
  c.cosThetaO = b.cosThetaO;
  c.sinThetaO = safeSqrt(1.0f - b.cosThetaO * b.cosThetaO);
  c.cosThetaE = b.cosThetaE;
  c.power = b.power;
  c.twoSided = b.twoSided ? 1.0f : 0.0f;
  return c;
}

// cos and sin of max(0, a - b) from those of a and b.
template <class F>
F cosSubClamped(F sinA, F cosA, F sinB, F cosB) {
  return select(cosA > cosB, F(1.0f), cosA * cosB + sinA * sinB);
}
template <class F>
F sinSubClamped(F sinA, F cosA, F sinB, F cosB) {
  return select(cosA > cosB, F(0.0f), sinA * cosB - cosA * sinB);
}

// The importance of the header's comment, for one node (F = float) or four
// (F = Float4), without branches on the node: each lane takes its own side
// by a select, so all lanes do the arithmetic one node would.
template <class F>
F weigh(const ImportanceBounds<F>& b, const vec3& x, const vec3& n) {
  const F zero(0.0f), one(1.0f);
  const F toX = F(x.x) - b.centreX, toY = F(x.y) - b.centreY, toZ = F(x.z) - b.centreZ;
  const F dist2 = toX * toX + toY * toY + toZ * toZ;
  const auto apart = dist2 > zero;
  // Inside or near the box, 1/d^2 would explode: no closer than its half-diagonal.
  const F d2 = laneMax(b.radius2, dist2);
  const F invDist = select(apart, one / laneSqrt(dist2), zero);
  // The half-angle of the box's bounding sphere seen from x (everything when inside).
  const F cosB = select(dist2 > b.radius2, laneSafeSqrt(one - b.radius2 / dist2), F(-1.0f));
  const F sinB = laneSafeSqrt(one - cosB * cosB);
  // The least angle at which any of the node's lights emits towards x; a
  // node that emits every way (point lights, mixed orientations) faces x.
  F cosW = select(apart, (toX * b.axisX + toY * b.axisY + toZ * b.axisZ) * invDist, one);
  cosW = select(b.twoSided > zero, laneAbs(cosW), cosW);
  const F sinW = laneSafeSqrt(one - cosW * cosW);
  const F cosX = cosSubClamped(sinW, cosW, b.sinThetaO, b.cosThetaO);
  const F sinX = sinSubClamped(sinW, cosW, b.sinThetaO, b.cosThetaO);
  const F coneCosThetaP = cosSubClamped(sinX, cosX, sinB, cosB);
  const auto hasCone = b.cosThetaO > F(-1.0f);
  const F cosThetaP = select(hasCone, coneCosThetaP, one);
  // No light in the node can shine towards x.
  const auto facesAway = hasCone && coneCosThetaP <= b.cosThetaE;
  F importance = b.power * cosThetaP / d2;
  if (n.x != 0.0f || n.y != 0.0f || n.z != 0.0f) {
    const F cosI = select(apart, laneAbs(toX * F(n.x) + toY * F(n.y) + toZ * F(n.z)) * invDist, one);
    const F sinI = laneSafeSqrt(one - cosI * cosI);
    importance = importance * cosSubClamped(sinI, cosI, sinB, cosB);
  }
  return select(b.power > zero && !facesAway && laneIsFinite(importance), importance, zero);
}

}  // namespace

float LightTree::importance(const LightBounds& b, const vec3& x, const vec3& n) { return weigh(compact(b), x, n); }

void LightTree::importance4(const LightBounds* four[4], const vec3& x, const vec3& n, float out[4]) {
  weigh(lanesOf(four, 4), x, n).store(out);
}

// ImportanceBounds' fields, in one order for the loops that move them between forms.
template <class F>
constexpr F ImportanceBounds<F>::*kImportanceFields[] = {
    &ImportanceBounds<F>::centreX,   &ImportanceBounds<F>::centreY,   &ImportanceBounds<F>::centreZ,
    &ImportanceBounds<F>::radius2,   &ImportanceBounds<F>::axisX,     &ImportanceBounds<F>::axisY,
    &ImportanceBounds<F>::axisZ,     &ImportanceBounds<F>::cosThetaO, &ImportanceBounds<F>::sinThetaO,
    &ImportanceBounds<F>::cosThetaE, &ImportanceBounds<F>::power,     &ImportanceBounds<F>::twoSided};
constexpr size_t kImportanceFieldCount = sizeof(kImportanceFields<float>) / sizeof(kImportanceFields<float>[0]);

LightTree::LaneBounds LightTree::lanesOf(const LightBounds* const* bounds, size_t count) {
  // Field by field, lane by lane; a missing lane has zero power and weighs 0.
  float lanes[kImportanceFieldCount][4] = {};
  for (size_t i = 0; i < count && i < 4; ++i) {
    if (!bounds[i]) continue;
    const ImportanceBounds<float> c = compact(*bounds[i]);
    for (size_t f = 0; f < kImportanceFieldCount; ++f) lanes[f][i] = c.*kImportanceFields<float>[f];
  }
  LaneBounds b;
  for (size_t f = 0; f < kImportanceFieldCount; ++f) b.*kImportanceFields<Float4>[f] = Float4::load(lanes[f]);
  return b;
}

uint32_t LightTree::addBlock(const LightBounds* const* bounds, size_t count) {
  blocks_.push_back(lanesOf(bounds, count));
  return uint32_t(blocks_.size() - 1);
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
    nodes_[size_t(index)].leaf = true;
    nodes_[size_t(index)].first = uint32_t(leafLights_.size());
    nodes_[size_t(index)].count = uint32_t(end - begin);
    LightBounds all = lights[ids[begin]];
    const LightBounds* four[4] = {};
    for (size_t i = begin; i < end; ++i) {
      const uint32_t light = ids[i];
      leafLights_.push_back(light);
      leafPower_.push_back(lights[light].power);
      trail_[light] = trail;
      if (i > begin) all = unionBounds(all, lights[light]);
      four[(i - begin) % 4] = &lights[light];
      if ((i - begin) % 4 == 3 || i + 1 == end) {
        const uint32_t block = addBlock(four, (i - begin) % 4 + 1);
        if (i - begin < 4) nodes_[size_t(index)].block = block;
      }
    }
    full[size_t(index)] = all;
    return index;
  }
  // Split at the median of the centroids along their widest axis, and each
  // half that is more than a leaf again: 2 to 4 children. Ties by light
  // index, so the groups (and so the tree) are the same on any standard library.
  auto split = [&](size_t b, size_t e) {
    vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    for (size_t i = b; i < e; ++i) {
      const vec3 c = 0.5f * (lights[ids[i]].lo + lights[ids[i]].hi);
      lo = glm::min(lo, c);
      hi = glm::max(hi, c);
    }
    const vec3 extent = hi - lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
    const size_t mid = b + (e - b) / 2;
    std::nth_element(ids.begin() + long(b), ids.begin() + long(mid), ids.begin() + long(e), [&](uint32_t p, uint32_t q) {
      const float cp = lights[p].lo[axis] + lights[p].hi[axis], cq = lights[q].lo[axis] + lights[q].hi[axis];
      return cp < cq || (cp == cq && p < q);
    });
    return mid;
  };
  const size_t mid = split(begin, end);
  size_t groups[kFanOut + 1];
  uint32_t count = 0;
  groups[count++] = begin;
  if (mid - begin > kLeafLights) groups[count++] = split(begin, mid);
  groups[count++] = mid;
  if (end - mid > kLeafLights) groups[count++] = split(mid, end);
  groups[count] = end;
  // Depth 32 would overflow the trail; each level halves the lights at least, so 2^32 of them would be needed.
  int32_t children[kFanOut];
  for (uint32_t c = 0; c < count; ++c)
    children[c] = build(ids, groups[c], groups[c + 1], lights, trail | (uint64_t(c) << (2 * depth)), depth + 1, full);
  Node& node = nodes_[size_t(index)];
  node.count = count;
  const LightBounds* bounds[kFanOut] = {};
  LightBounds all = full[size_t(children[0])];
  for (uint32_t c = 0; c < count; ++c) {
    node.child[c] = children[c];
    bounds[c] = &full[size_t(children[c])];
    node.childPower[c] = bounds[c]->power;
    if (c > 0) all = unionBounds(all, *bounds[c]);
  }
  node.block = addBlock(bounds, count);
  full[size_t(index)] = all;
  return index;
}

float LightTree::weights(const Node& node, const vec3& x, const vec3& n, float* weights) const {
  const uint32_t blocks = node.leaf ? (node.count + 3) / 4 : 1;
  for (uint32_t b = 0; b < blocks; ++b) weigh(blocks_[node.block + b], x, n).store(weights + 4 * b);
  float total = 0.0f;
  for (uint32_t i = 0; i < node.count; ++i) total += weights[i];
  if (total > 0.0f) return total;
  // Ruled out, all of them (the merged bounds above did not): by power.
  // Then every light keeps a probability, and the probabilities always sum
  // to 1 (such a light then contributes nothing).
  for (uint32_t i = 0; i < node.count; ++i)
    total += weights[i] = node.leaf ? leafPower_[node.first + i] : node.childPower[i];
  return total;
}

LightTree::Choice LightTree::sample(const vec3& x, const vec3& n, float u, float* remapped) const {
  if (nodes_.empty()) return {-1, 0.0f};
  float pmf = 1.0f;
  const Node* node = &nodes_[0];
  for (;;) {
    float w[kLeafLights];
    const float total = weights(*node, x, n, w);
    // The first one whose running sum passes u x total (one of positive weight).
    const float target = u * total;
    float before = 0.0f, sum = 0.0f;
    uint32_t chosen = 0;
    for (uint32_t i = 0; i < node->count; ++i) {
      if (!(w[i] > 0.0f)) continue;
      chosen = i;
      before = sum;
      sum += w[i];
      if (target < sum) break;
    }
    pmf *= w[chosen] / total;
    // Where in the chosen one's share u fell, uniform again for the next level.
    u = std::min(std::max(0.0f, (target - before) / w[chosen]), kOneMinusEpsilon);
    if (node->leaf) {
      if (remapped) *remapped = u;
      return {int32_t(leafLights_[node->first + chosen]), pmf};
    }
    node = &nodes_[size_t(node->child[chosen])];
  }
}

float LightTree::pmf(const vec3& x, const vec3& n, uint32_t light) const {
  if (nodes_.empty() || light >= trail_.size()) return 0.0f;
  float pmf = 1.0f;
  const Node* node = &nodes_[0];
  for (int depth = 0; !node->leaf; ++depth) {
    const uint32_t c = uint32_t(trail_[light] >> (2 * depth)) & 3u;
    float w[kFanOut];
    const float total = weights(*node, x, n, w);
    pmf *= w[c] / total;
    node = &nodes_[size_t(node->child[c])];
  }
  for (uint32_t i = 0; i < node->count; ++i)
    if (leafLights_[node->first + i] == light) {
      float w[kLeafLights];
      const float total = weights(*node, x, n, w);
      return pmf * (w[i] / total);
    }
  return 0.0f;  // a light of zero power: not in the tree
}

}  // namespace tessera
