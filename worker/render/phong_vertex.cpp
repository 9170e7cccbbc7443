#include "phong_vertex.h"

namespace tessera {

#if defined(TESSERA_AVX2_KERNELS)
// phong_vertex_avx2.cpp, compiled for AVX2; called only where the CPU has it.
namespace avx2 {
void shadePhongVerticesInEightLanes(PhongVertexLanes& v, const PhongVertexRule& rule);
}
#endif

namespace {

using PhongVertexKernel = void (*)(PhongVertexLanes&, int, const PhongVertexRule&);

void inFourLanes(PhongVertexLanes& v, int count, const PhongVertexRule& rule) {
  for (int first = 0; first < count; first += 4) shadePhongVertexLanes<Float4>(v, first, rule);
}

#if defined(TESSERA_AVX2_KERNELS)
void inEightLanes(PhongVertexLanes& v, int, const PhongVertexRule& rule) { avx2::shadePhongVerticesInEightLanes(v, rule); }
#endif

PhongVertexKernel widestKernel() {
#if defined(TESSERA_AVX2_KERNELS)
  if (laneWidthAvailable(8)) return inEightLanes;
#endif
  return inFourLanes;
}

}  // namespace

void padPhongVertexLanes(PhongVertexLanes& v, int count) {
  for (int lane = count; lane < kVertexLanes; ++lane) {
    for (int c = 0; c < 3; ++c) {
      v.ns[c][lane] = v.ns[c][0];
      v.ng[c][lane] = v.ng[c][0];
      v.wo[c][lane] = v.wo[c][0];
      v.kd[c][lane] = v.kd[c][0];
      v.ks[c][lane] = v.ks[c][0];
      v.throughput[c][lane] = v.throughput[c][0];
      v.lightWi[c][lane] = v.ns[c][0];
      v.lightLi[c][lane] = 0.0f;
      v.x[c][lane] = v.x[c][0];
      v.lightP0[c][lane] = v.lightP0[c][0];
      v.lightP1[c][lane] = v.lightP1[c][0];
      v.lightP2[c][lane] = v.lightP2[c][0];
      v.lightNg[c][lane] = v.lightNg[c][0];
      v.lightEmission[c][lane] = v.lightEmission[c][0];
    }
    v.lightArea[lane] = v.lightArea[0];
    v.lightDoubleSided[lane] = v.lightDoubleSided[0];
    v.lightSelectPdf[lane] = v.lightSelectPdf[0];
    v.lightU[0][lane] = v.lightU[1][lane] = 0.5f;
    v.exponent[lane] = v.exponent[0];
    v.rho[lane] = v.rho[0];
    v.q[lane] = 1.0f;
    v.uSurvive[lane] = 2.0f;  // never below rho <= 1
    v.uDirection[0][lane] = v.uDirection[1][lane] = 0.5f;
    v.hasLight[lane] = 0.0f;
    v.areaLight[lane] = 0.0f;
    v.lightPdf[lane] = 1.0f;
    v.lightIsDelta[lane] = 0.0f;
  }
}

bool laneWidthAvailable(int width) {
  if (width == 1 || width == 4) return true;
#if defined(TESSERA_AVX2_KERNELS)
  if (width == 8) return __builtin_cpu_supports("avx2");
#endif
  return false;
}

void shadePhongVertices(PhongVertexLanes& v, int count, const PhongVertexRule& rule) {
  static const PhongVertexKernel kernel = widestKernel();
  kernel(v, count, rule);
}

void shadePhongVerticesInWidth(PhongVertexLanes& v, int count, const PhongVertexRule& rule, int width) {
  switch (width) {
    case 1:
      for (int lane = 0; lane < count; ++lane) shadePhongVertex(v, lane, rule);
      return;
    case 4: inFourLanes(v, count, rule); return;
#if defined(TESSERA_AVX2_KERNELS)
    case 8:
      if (laneWidthAvailable(8)) inEightLanes(v, count, rule);
      return;
#endif
    default: return;
  }
}

void shadePhongVertex(PhongVertexLanes& v, int lane, const PhongVertexRule& rule) {
  shadePhongVertexLanes<float>(v, lane, rule);
}

}  // namespace tessera
