#pragma once
// Three-vectors of lane values (lane_math.h): a lone float for the one-path
// code, Float4 or Float8 for kernels over many paths. Each operation is
// spelled out component by component, in one order, so that every lane of
// a wide call computes the bits of the scalar call; glm's vector
// operations leave that order to the library.
#include "lane_math.h"

namespace tessera {
inline namespace TESSERA_LANE_ISA {

template <class F>
struct LaneVec3 {
  F x, y, z;
};

template <class F>
LaneVec3<F> operator+(const LaneVec3<F>& a, const LaneVec3<F>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class F>
LaneVec3<F> operator-(const LaneVec3<F>& a, const LaneVec3<F>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class F>
LaneVec3<F> operator*(const LaneVec3<F>& a, const LaneVec3<F>& b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}
template <class F>
LaneVec3<F> operator*(const LaneVec3<F>& a, F s) {
  return {a.x * s, a.y * s, a.z * s};
}
template <class F>
LaneVec3<F> operator/(const LaneVec3<F>& a, F s) {
  return {a.x / s, a.y / s, a.z / s};
}
template <class F>
F dot(const LaneVec3<F>& a, const LaneVec3<F>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class F, class M>
LaneVec3<F> select(M mask, const LaneVec3<F>& a, const LaneVec3<F>& b) {
  return {select(mask, a.x, b.x), select(mask, a.y, b.y), select(mask, a.z, b.z)};
}
template <class F>
F maxComponent(const LaneVec3<F>& a) {
  return laneMax(a.x, laneMax(a.y, a.z));
}
// Black: no channel above zero.
template <class F>
auto isBlack(const LaneVec3<F>& c) {
  return c.x <= F(0.0f) && c.y <= F(0.0f) && c.z <= F(0.0f);
}
template <class F>
LaneVec3<F> normalize(const LaneVec3<F>& v) {
  return v * (F(1.0f) / laneSqrt(dot(v, v)));
}
// R = 2 (n.w) n - w: w mirrored about n.
template <class F>
LaneVec3<F> mirror(const LaneVec3<F>& w, const LaneVec3<F>& n) {
  return n * (F(2.0f) * dot(n, w)) - w;
}

// Orthonormal frame with n as its z axis (Duff et al. 2017, branchless).
template <class F>
struct LaneFrame {
  LaneVec3<F> s, t, n;
};
template <class F>
LaneFrame<F> frameAround(const LaneVec3<F>& n) {
  const F sign = laneSignOne(n.z);
  const F a = F(-1.0f) / (sign + n.z);
  const F b = n.x * n.y * a;
  const F minusOne(-1.0f);  // x * -1 negates exactly, zeros included
  return {{F(1.0f) + sign * n.x * n.x * a, sign * b, minusOne * sign * n.x}, {b, sign + n.y * n.y * a, minusOne * n.y}, n};
}
template <class F>
LaneVec3<F> toWorld(const LaneFrame<F>& f, const LaneVec3<F>& v) {
  return f.s * v.x + f.t * v.y + f.n * v.z;
}

// Lane vectors in structure-of-arrays memory: component c of lane i at p[c][i].
template <class F>
LaneVec3<F> laneLoadVec3(const float (*p)[8], int first) {
  return {laneLoad<F>(&p[0][first]), laneLoad<F>(&p[1][first]), laneLoad<F>(&p[2][first])};
}
template <class F>
void laneStoreVec3(const LaneVec3<F>& v, float (*p)[8], int first) {
  laneStore(v.x, &p[0][first]);
  laneStore(v.y, &p[1][first]);
  laneStore(v.z, &p[2][first]);
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
