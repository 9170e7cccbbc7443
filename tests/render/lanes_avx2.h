#pragma once
// The lane transcendentals in eight AVX2 lanes (lanes_avx2.cpp, the one file
// of the tests compiled with -mavx2), behind an interface of plain float
// arrays that baseline code can call on a host with AVX2.
namespace tessera::lane_test {

// out[f][i]: function f of lane_transcendentals.h on lane i, in the order
// log2, exp2, exp, exp2m1, pow(|x|, y), sin and cos of turns, atan2(y, x), acos.
constexpr int kFunctions = 9;
void transcendentalsInEightLanes(const float x[8], const float y[8], float out[kFunctions][8]);

}  // namespace tessera::lane_test
