#include "lanes_avx2.h"

#include "lane_functions.h"

namespace tessera::lane_test {

void transcendentalsInEightLanes(const float x[8], const float y[8], float out[kFunctions][8]) {
  transcendentalsInLanes<Float8, 8>(x, y, out);
}

}  // namespace tessera::lane_test
