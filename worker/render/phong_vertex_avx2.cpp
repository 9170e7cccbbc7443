// The Phong vertex kernel in eight AVX2 lanes. This file alone is compiled
// with -mavx2 (never -mfma: the bits must be the scalar code's); everything
// it defines lives in tessera::avx2 (lane_math.h says why).
#include "phong_vertex.h"

namespace tessera {
inline namespace TESSERA_LANE_ISA {

void shadePhongVerticesInEightLanes(PhongVertexLanes& v, const PhongVertexRule& rule) {
  shadePhongVertexLanes<Float8>(v, 0, rule);
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
