#include "lanes_avx2.h"

#include "render/lane_transcendentals.h"

namespace tessera::lane_test {

void transcendentalsInEightLanes(const float x[8], const float y[8], float out[kFunctions][8]) {
  const Float8 X = Float8::load(x), Y = Float8::load(y);
  laneLog2(X).store(out[0]);
  laneExp2(X).store(out[1]);
  laneExp(X).store(out[2]);
  laneExp2m1(X).store(out[3]);
  lanePow(laneAbs(X), Y).store(out[4]);
  const LaneSinCos<Float8> sc = laneSinCos2Pi(X);
  sc.sin.store(out[5]);
  sc.cos.store(out[6]);
  laneAtan2(Y, X).store(out[7]);
  laneAcos(X).store(out[8]);
}

}  // namespace tessera::lane_test
