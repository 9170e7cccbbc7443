#pragma once
// Every function of lane_transcendentals.h on N lanes of F (float with N = 1,
// Float4, Float8): out[f][i] is function f on lane i, in the order of
// kFunctionNames. One body for the scalar reference and every lane width,
// so the lane tests compare the functions and nothing else.
#include <type_traits>

#include "lanes_avx2.h"
#include "render/lane_transcendentals.h"

namespace tessera::lane_test {

constexpr const char* kFunctionNames[kFunctions] = {"log2", "exp2", "exp", "exp2m1", "pow",
                                                     "sin",  "cos",  "atan2", "acos"};

template <class F, int N>
void transcendentalsInLanes(const float* x, const float* y, float (*out)[N]) {
  auto load = [](const float* p) {
    if constexpr (std::is_same_v<F, float>) return *p;
    else return F::load(p);
  };
  auto store = [](F v, float* p) {
    if constexpr (std::is_same_v<F, float>) *p = v;
    else v.store(p);
  };
  const F X = load(x), Y = load(y);
  store(laneLog2(X), out[0]);
  store(laneExp2(X), out[1]);
  store(laneExp(X), out[2]);
  store(laneExp2m1(X), out[3]);
  store(lanePow(laneAbs(X), Y), out[4]);
  const LaneSinCos<F> sc = laneSinCos2Pi(X);
  store(sc.sin, out[5]);
  store(sc.cos, out[6]);
  store(laneAtan2(Y, X), out[7]);
  store(laneAcos(X), out[8]);
}

}  // namespace tessera::lane_test
