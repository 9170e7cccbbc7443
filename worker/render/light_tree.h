#pragma once
// Choosing one light among many by its importance at the shading point
// (Conty Estevez & Kulla 2018, "Importance sampling of many lights with
// adaptive tree splitting"; the bounds and importance of pbrt-v4's
// BVHLightSampler), instead of by power alone (the seed's DIGEST item 5).
//
// The finite lights (emissive triangles, point and spot lights) are the
// leaves of a tree of up to four children a node. Each node bounds its lights' positions (a box),
// their emission directions (a cone: axis w, half-angle theta_o of the
// normals, plus theta_e, how far past a normal they emit) and their power.
// From a point x, a node's importance is
//   I = power * cos(theta') / d^2,
//   theta' = max(0, theta_w - theta_o - theta_b),
// times, where the receiver's normal n is known, cos(max(0, theta_i -
// theta_b)) with theta_i the angle between n and the direction to the node
// (either side of n: glass transmits),
// d the distance to the box's centre (at least half its diagonal), theta_w
// the angle between the cone's axis and the direction to x, theta_b the
// half-angle the box subtends from x, and I = 0 where theta' >= theta_e:
// no light in the node can shine towards x (the bound is conservative, so a
// light that can is never given probability 0; where both children are
// ruled out, they are chosen by power, so the probabilities sum to 1). Sampling
// walks down from the root, taking each child with probability
// I_child / (sum of its siblings' I and its own), to a leaf of at most kLeafLights lights,
// and takes one of those in proportion to its own importance (its exact
// position, normal and power: the importance a node's merged bounds blur);
// the probability of a light is the product along its path, which pmf()
// recomputes from the light's bit trail with the same arithmetic, so sample
// and pmf agree to the bit. Importances are weighed four lanes at a time
// (a leaf's lights, or a node's children), by the same template as
// importance() of one node: four children a node is what fills the lanes.
#include <cstdint>
#include <vector>
#include "lane_math.h"
#include "math.h"

namespace tessera {

// What the tree knows of one light.
struct LightBounds {
  vec3 lo{0.0f}, hi{0.0f};  // positions it emits from
  vec3 axis{0, 0, 1};       // cone of emission directions
  float cosThetaO = -1.0f;  // half-angle of the normals around axis (-1: every direction)
  float cosThetaE = 0.0f;   // and how far beyond a normal it emits (pi/2 for a Lambertian emitter; at most pi/2)
  float power = 0.0f;
  bool twoSided = false;
};

// A node's bounds as importance() reads them: the box as its centre and
// half-diagonal, the cone's sines worked out once at build. F is float for
// one node, or Float4 for four (lane_math.h), side by side: a leaf's lights
// and an interior node's two children are weighed four at a time, with the
// same arithmetic in every lane as for one.
template <class F>
struct ImportanceBounds {
  F centreX, centreY, centreZ;
  F radius2;  // (half the box's diagonal)^2
  F axisX, axisY, axisZ;
  F cosThetaO, sinThetaO, cosThetaE;
  F power;
  F twoSided;  // 1 or 0
};

class LightTree {
 public:
  // Lights a leaf holds, at most, and chooses among by their own importance.
  static constexpr size_t kLeafLights = 16;
  static_assert(kLeafLights % 4 == 0, "a leaf's weights are written four at a time");
  LightTree() = default;
  // lights[i] becomes leaf i; lights of zero power are left out (pmf 0).
  explicit LightTree(const std::vector<LightBounds>& lights);

  bool empty() const { return nodes_.empty(); }
  // The light chosen from x with `u` in [0, 1), and its probability (-1 only
  // for an empty tree). Summed over the lights, the probabilities are 1.
  struct Choice {
    int32_t light;
    float pmf;
  };
  // n: the receiver's unit normal, or zero where it is not known.
  // remapped (optional): where u fell within the chosen light's share, uniform in [0, 1) again.
  Choice sample(const vec3& x, const vec3& n, float u, float* remapped = nullptr) const;
  float pmf(const vec3& x, const vec3& n, uint32_t light) const;

  // A node's importance from x, one at a time: the reference the lanes
  // must equal bit for bit (exposed for tests).
  static float importance(const LightBounds& b, const vec3& x, const vec3& n);
  // The importance from x of four lights at once (lanes of zero power
  // weigh 0), into out[0, 4): the kernel sample() and pmf() use.
  static void importance4(const LightBounds* four[4], const vec3& x, const vec3& n, float out[4]);

 private:
  using LaneBounds = ImportanceBounds<Float4>;
  // Four children a node at most: one four-lane weighing a level.
  static constexpr uint32_t kFanOut = 4;
  struct Node {
    // interior: 2 to 4 children, whose bounds are the lanes of blocks_[block]
    int32_t child[kFanOut] = {-1, -1, -1, -1};
    float childPower[kFanOut] = {};  // what they are chosen by where importance rules them all out
    // leaf: its lights, leafLights_[first, first + count), weighed from
    // blocks_[block, block + ceil(count / 4))
    uint32_t first = 0, count = 0;  // count: children, for an interior node
    uint32_t block = 0;
    bool leaf = false;
  };
  // The importance from x of each child of an interior node, or each light
  // of a leaf (by power where none has any), into weights[0, count);
  // returns their sum, taken in order (sample and pmf add the same way).
  float weights(const Node& node, const vec3& x, const vec3& n, float* weights) const;
  // `full`: each node's bounds as the unions need them, beside nodes_ while building.
  int32_t build(std::vector<uint32_t>& ids, size_t begin, size_t end, const std::vector<LightBounds>& lights,
                uint64_t trail, int depth, std::vector<LightBounds>& full);
  // These bounds in the first lanes, the rest of zero power (a null bound: zero power too).
  static LaneBounds lanesOf(const LightBounds* const* bounds, size_t count);
  // Appends lanesOf(bounds, count) to blocks_, returning its index.
  uint32_t addBlock(const LightBounds* const* bounds, size_t count);
  std::vector<Node> nodes_;
  std::vector<uint32_t> leafLights_;  // the leaves' lights, leaf by leaf
  std::vector<float> leafPower_;      // and their powers
  std::vector<LaneBounds> blocks_;
  std::vector<uint64_t> trail_;       // per light: the child taken at each depth k from the root, in bits 2k and 2k + 1
};

}  // namespace tessera
