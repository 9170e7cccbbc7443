#pragma once
// Choosing one light among many by its importance at the shading point
// (Conty Estevez & Kulla 2018, "Importance sampling of many lights with
// adaptive tree splitting"; the bounds and importance of pbrt-v4's
// BVHLightSampler), instead of by power alone (the seed's DIGEST item 5).
//
// The finite lights (emissive triangles, point and spot lights) are the
// leaves of a binary tree. Each node bounds its lights' positions (a box),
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
// I_child / (I_left + I_right), to a leaf of at most kLeafLights lights,
// and takes one of those in proportion to its own importance (its exact
// position, normal and power: the importance a node's merged bounds blur);
// the probability of a light is the product along its path, which pmf()
// recomputes from the light's bit trail with the same arithmetic, so sample
// and pmf agree to the bit.
#include <cstdint>
#include <vector>
#include "math.h"

namespace tessera {

// What the tree knows of one light.
struct LightBounds {
  vec3 lo{0.0f}, hi{0.0f};  // positions it emits from
  vec3 axis{0, 0, 1};       // cone of emission directions
  float cosThetaO = -1.0f;  // half-angle of the normals around axis (-1: every direction)
  float cosThetaE = 0.0f;   // and how far beyond a normal it emits (pi/2 for a Lambertian emitter)
  float power = 0.0f;
  bool twoSided = false;
};

class LightTree {
 public:
  // Lights a leaf holds and chooses among by their own importance.
  static constexpr size_t kLeafLights = 16;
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
  Choice sample(const vec3& x, const vec3& n, float u) const;
  float pmf(const vec3& x, const vec3& n, uint32_t light) const;

  // A node's importance from x (exposed for tests).
  static float importance(const LightBounds& b, const vec3& x, const vec3& n);

 private:
  // What importance() reads of a node's bounds, worked out once at build:
  // the box as its centre and half-diagonal, the cone's sines.
  struct Bounds {
    vec3 centre{0.0f};
    float radius2 = 0.0f;  // (half the box's diagonal)^2
    vec3 axis{0, 0, 1};
    float cosThetaO = -1.0f, sinThetaO = 0.0f, cosThetaE = 0.0f;
    float power = 0.0f;
    bool twoSided = false;
  };
  static Bounds compact(const LightBounds& b);
  static float importance(const Bounds& b, const vec3& x, const vec3& n);
  struct Node {
    Bounds bounds;
    int32_t left = -1, right = -1;  // interior: the children
    // leaf (left < 0): its lights, leafLights_[first, first + count)
    uint32_t first = 0, count = 0;
    bool isLeaf() const { return left < 0; }
  };
  // The probability of taking an interior node's left child from x.
  float leftProbability(const Node& node, const vec3& x, const vec3& n) const;
  // The importance from x of each light of a leaf (by power where none has
  // any), into weights[0, count); returns their sum.
  float leafWeights(const Node& leaf, const vec3& x, const vec3& n, float* weights) const;
  // `full`: each node's bounds as the unions need them, beside nodes_ while building.
  int32_t build(std::vector<uint32_t>& ids, size_t begin, size_t end, const std::vector<LightBounds>& lights,
                uint64_t trail, int depth, std::vector<LightBounds>& full);
  std::vector<Node> nodes_;
  std::vector<uint32_t> leafLights_;  // the leaves' lights, leaf by leaf
  std::vector<Bounds> leafBounds_;    // and their own bounds
  std::vector<uint64_t> trail_;       // per light: the turns from the root (bit k set: right at depth k)
};

}  // namespace tessera
