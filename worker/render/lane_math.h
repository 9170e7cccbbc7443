#pragma once
// Four floats handled as one value (SSE2 on x86-64, plain arrays elsewhere),
// and the same operations on a lone float, so that one template written
// against either computes the same bits in every lane as the scalar code
// does: every operation is a correctly rounded IEEE one (no FMA: the build
// has -ffp-contract=off) and max, comparisons and selects are defined the
// way SSE defines them, NaN included (laneMax(a, b) = a > b ? a : b).
//
// Branches become selects: a template computes both sides and picks per
// lane, so a side that a lane does not take may divide by zero or take the
// root of a negative number harmlessly (its result is never selected).
//
// Eight floats (Float8) where the file is compiled for AVX2 (-mavx2, never
// -mfma): the same operations, so eight lanes give the scalar bits too. Such
// a file is built apart from the rest and chosen at run time; everything
// here lives in a namespace named after the instruction set it was compiled
// for, so that its inline functions can never stand in for the baseline
// build's at link time (an AVX2 body called on a host without AVX2).
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__AVX2__)
#include <immintrin.h>
#endif
// The namespace names every instruction-set level a file can be built for.
// Nothing in these headers calls the standard library's inline functions
// (compiler builtins instead): a weak copy of one, compiled for AVX2, could
// stand in for the baseline copy at link time, and the namespace cannot
// rename it.
#if defined(__AVX512F__)
#define TESSERA_LANE_ISA avx512
#elif defined(__AVX2__)
#define TESSERA_LANE_ISA avx2
#elif defined(__AVX__)
#define TESSERA_LANE_ISA avx
#else
#define TESSERA_LANE_ISA baseline
#endif

namespace tessera {
inline namespace TESSERA_LANE_ISA {

// ---- one lane ----
inline float laneMax(float a, float b) { return a > b ? a : b; }
inline float laneSqrt(float x) { return __builtin_sqrtf(x); }
inline float laneAbs(float x) { return __builtin_fabsf(x); }
inline float select(bool mask, float a, float b) { return mask ? a : b; }
inline bool anyLane(bool mask) { return mask; }
inline bool allLanes(bool mask) { return mask; }
// +1 or -1 with the sign bit of x (zeros and NaN included): copysign(1, x).
inline float laneSignOne(float x) { return __builtin_copysignf(1.0f, x); }
// Not NaN and not infinite.
inline bool laneIsFinite(float x) { return __builtin_fabsf(x) < __builtin_inff(); }
inline bool laneIsNan(float x) { return !(x == x); }
// 2^n for an integer-valued n in [-126, 127], from its exponent bits.
inline float lanePow2(float n) {
  const uint32_t bits = uint32_t(int32_t(n) + 127) << 23;
  float r;
  __builtin_memcpy(&r, &bits, sizeof r);
  return r;
}
// x = m 2^e with m in [1, 2), for a positive normal x (other inputs give
// numbers the callers select away).
inline void laneSplitExponent(float x, float& e, float& m) {
  uint32_t bits;
  __builtin_memcpy(&bits, &x, sizeof bits);
  e = float(int32_t(bits >> 23) - 127);
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  __builtin_memcpy(&m, &bits, sizeof m);
}

// ---- four lanes ----
#if defined(__SSE2__)
struct Mask4 {
  __m128 m;
};
struct Float4 {
  __m128 v;
  Float4() = default;
  explicit Float4(__m128 x) : v(x) {}
  Float4(float x) : v(_mm_set1_ps(x)) {}  // NOLINT: a scalar broadcasts, as in the scalar template
  static Float4 load(const float* p) { return Float4(_mm_loadu_ps(p)); }
  void store(float* p) const { _mm_storeu_ps(p, v); }
};
inline Float4 operator+(Float4 a, Float4 b) { return Float4(_mm_add_ps(a.v, b.v)); }
inline Float4 operator-(Float4 a, Float4 b) { return Float4(_mm_sub_ps(a.v, b.v)); }
inline Float4 operator*(Float4 a, Float4 b) { return Float4(_mm_mul_ps(a.v, b.v)); }
inline Float4 operator/(Float4 a, Float4 b) { return Float4(_mm_div_ps(a.v, b.v)); }
inline Mask4 operator>(Float4 a, Float4 b) { return {_mm_cmpgt_ps(a.v, b.v)}; }
inline Mask4 operator<(Float4 a, Float4 b) { return {_mm_cmplt_ps(a.v, b.v)}; }
inline Mask4 operator<=(Float4 a, Float4 b) { return {_mm_cmple_ps(a.v, b.v)}; }
inline Mask4 operator>=(Float4 a, Float4 b) { return {_mm_cmpge_ps(a.v, b.v)}; }
inline Mask4 operator==(Float4 a, Float4 b) { return {_mm_cmpeq_ps(a.v, b.v)}; }
inline Mask4 operator&&(Mask4 a, Mask4 b) { return {_mm_and_ps(a.m, b.m)}; }
inline Mask4 operator||(Mask4 a, Mask4 b) { return {_mm_or_ps(a.m, b.m)}; }
inline Mask4 operator!(Mask4 a) { return {_mm_xor_ps(a.m, _mm_castsi128_ps(_mm_set1_epi32(-1)))}; }
inline Float4 laneMax(Float4 a, Float4 b) { return Float4(_mm_max_ps(a.v, b.v)); }
inline Float4 laneSqrt(Float4 x) { return Float4(_mm_sqrt_ps(x.v)); }
inline Float4 laneAbs(Float4 x) { return Float4(_mm_andnot_ps(_mm_set1_ps(-0.0f), x.v)); }
inline Float4 select(Mask4 mask, Float4 a, Float4 b) {
  return Float4(_mm_or_ps(_mm_and_ps(mask.m, a.v), _mm_andnot_ps(mask.m, b.v)));
}
inline Mask4 laneIsFinite(Float4 x) { return laneAbs(x) < Float4(__builtin_inff()); }
inline Mask4 laneIsNan(Float4 x) { return {_mm_cmpunord_ps(x.v, x.v)}; }
inline bool anyLane(Mask4 mask) { return _mm_movemask_ps(mask.m) != 0; }
inline bool allLanes(Mask4 mask) { return _mm_movemask_ps(mask.m) == 0xf; }
inline Float4 laneSignOne(Float4 x) {
  return Float4(_mm_or_ps(_mm_and_ps(x.v, _mm_set1_ps(-0.0f)), _mm_set1_ps(1.0f)));
}
inline Float4 lanePow2(Float4 n) {
  return Float4(_mm_castsi128_ps(_mm_slli_epi32(_mm_add_epi32(_mm_cvttps_epi32(n.v), _mm_set1_epi32(127)), 23)));
}
inline void laneSplitExponent(Float4 x, Float4& e, Float4& m) {
  const __m128i bits = _mm_castps_si128(x.v);
  e = Float4(_mm_cvtepi32_ps(_mm_sub_epi32(_mm_srli_epi32(bits, 23), _mm_set1_epi32(127))));
  m = Float4(_mm_castsi128_ps(
      _mm_or_si128(_mm_and_si128(bits, _mm_set1_epi32(0x007fffff)), _mm_set1_epi32(0x3f800000))));
}
#else
struct Mask4 {
  bool m[4];
};
struct Float4 {
  float v[4];
  Float4() = default;
  Float4(float x) : v{x, x, x, x} {}  // NOLINT: as above
  static Float4 load(const float* p) {
    Float4 r;
    for (int i = 0; i < 4; ++i) r.v[i] = p[i];
    return r;
  }
  void store(float* p) const {
    for (int i = 0; i < 4; ++i) p[i] = v[i];
  }
};
#define TESSERA_LANEWISE_BINARY(op, R, field)                   \
  inline R operator op(Float4 a, Float4 b) {                    \
    R r;                                                        \
    for (int i = 0; i < 4; ++i) r.field[i] = a.v[i] op b.v[i];  \
    return r;                                                   \
  }
TESSERA_LANEWISE_BINARY(+, Float4, v)
TESSERA_LANEWISE_BINARY(-, Float4, v)
TESSERA_LANEWISE_BINARY(*, Float4, v)
TESSERA_LANEWISE_BINARY(/, Float4, v)
TESSERA_LANEWISE_BINARY(>, Mask4, m)
TESSERA_LANEWISE_BINARY(<, Mask4, m)
TESSERA_LANEWISE_BINARY(<=, Mask4, m)
TESSERA_LANEWISE_BINARY(>=, Mask4, m)
TESSERA_LANEWISE_BINARY(==, Mask4, m)
#undef TESSERA_LANEWISE_BINARY
inline Mask4 operator&&(Mask4 a, Mask4 b) { return {{a.m[0] && b.m[0], a.m[1] && b.m[1], a.m[2] && b.m[2], a.m[3] && b.m[3]}}; }
inline Mask4 operator||(Mask4 a, Mask4 b) { return {{a.m[0] || b.m[0], a.m[1] || b.m[1], a.m[2] || b.m[2], a.m[3] || b.m[3]}}; }
inline Mask4 operator!(Mask4 a) { return {{!a.m[0], !a.m[1], !a.m[2], !a.m[3]}}; }
#define TESSERA_LANEWISE_UNARY(name)                         \
  inline Float4 name(Float4 x) {                             \
    Float4 r;                                                \
    for (int i = 0; i < 4; ++i) r.v[i] = name(x.v[i]);       \
    return r;                                                \
  }
TESSERA_LANEWISE_UNARY(laneSqrt)
TESSERA_LANEWISE_UNARY(laneAbs)
TESSERA_LANEWISE_UNARY(lanePow2)
#undef TESSERA_LANEWISE_UNARY
inline Mask4 laneIsNan(Float4 x) { return {{laneIsNan(x.v[0]), laneIsNan(x.v[1]), laneIsNan(x.v[2]), laneIsNan(x.v[3])}}; }
inline void laneSplitExponent(Float4 x, Float4& e, Float4& m) {
  for (int i = 0; i < 4; ++i) laneSplitExponent(x.v[i], e.v[i], m.v[i]);
}
inline Float4 laneMax(Float4 a, Float4 b) {
  Float4 r;
  for (int i = 0; i < 4; ++i) r.v[i] = laneMax(a.v[i], b.v[i]);
  return r;
}
inline Float4 select(Mask4 mask, Float4 a, Float4 b) {
  Float4 r;
  for (int i = 0; i < 4; ++i) r.v[i] = mask.m[i] ? a.v[i] : b.v[i];
  return r;
}
inline Mask4 laneIsFinite(Float4 x) { return laneAbs(x) < Float4(__builtin_inff()); }
inline bool anyLane(Mask4 mask) { return mask.m[0] || mask.m[1] || mask.m[2] || mask.m[3]; }
inline bool allLanes(Mask4 mask) { return mask.m[0] && mask.m[1] && mask.m[2] && mask.m[3]; }
inline Float4 laneSignOne(Float4 x) {
  Float4 r;
  for (int i = 0; i < 4; ++i) r.v[i] = laneSignOne(x.v[i]);
  return r;
}
#endif

// ---- eight lanes (AVX2 builds only) ----
#if defined(__AVX2__)
struct Mask8 {
  __m256 m;
};
struct Float8 {
  __m256 v;
  Float8() = default;
  explicit Float8(__m256 x) : v(x) {}
  Float8(float x) : v(_mm256_set1_ps(x)) {}  // NOLINT: a scalar broadcasts, as in the scalar template
  static Float8 load(const float* p) { return Float8(_mm256_loadu_ps(p)); }
  void store(float* p) const { _mm256_storeu_ps(p, v); }
};
inline Float8 operator+(Float8 a, Float8 b) { return Float8(_mm256_add_ps(a.v, b.v)); }
inline Float8 operator-(Float8 a, Float8 b) { return Float8(_mm256_sub_ps(a.v, b.v)); }
inline Float8 operator*(Float8 a, Float8 b) { return Float8(_mm256_mul_ps(a.v, b.v)); }
inline Float8 operator/(Float8 a, Float8 b) { return Float8(_mm256_div_ps(a.v, b.v)); }
// Ordered, quiet predicates: false where either side is NaN, as SSE's cmpps.
inline Mask8 operator>(Float8 a, Float8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask8 operator<(Float8 a, Float8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask8 operator<=(Float8 a, Float8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
inline Mask8 operator>=(Float8 a, Float8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
inline Mask8 operator==(Float8 a, Float8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_EQ_OQ)}; }
inline Mask8 operator&&(Mask8 a, Mask8 b) { return {_mm256_and_ps(a.m, b.m)}; }
inline Mask8 operator||(Mask8 a, Mask8 b) { return {_mm256_or_ps(a.m, b.m)}; }
inline Mask8 operator!(Mask8 a) { return {_mm256_xor_ps(a.m, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))}; }
inline Float8 laneMax(Float8 a, Float8 b) { return Float8(_mm256_max_ps(a.v, b.v)); }
inline Float8 laneSqrt(Float8 x) { return Float8(_mm256_sqrt_ps(x.v)); }
inline Float8 laneAbs(Float8 x) { return Float8(_mm256_andnot_ps(_mm256_set1_ps(-0.0f), x.v)); }
inline Float8 select(Mask8 mask, Float8 a, Float8 b) { return Float8(_mm256_blendv_ps(b.v, a.v, mask.m)); }
inline Mask8 laneIsFinite(Float8 x) { return laneAbs(x) < Float8(__builtin_inff()); }
inline Mask8 laneIsNan(Float8 x) { return {_mm256_cmp_ps(x.v, x.v, _CMP_UNORD_Q)}; }
inline bool anyLane(Mask8 mask) { return _mm256_movemask_ps(mask.m) != 0; }
inline bool allLanes(Mask8 mask) { return _mm256_movemask_ps(mask.m) == 0xff; }
inline Float8 laneSignOne(Float8 x) {
  return Float8(_mm256_or_ps(_mm256_and_ps(x.v, _mm256_set1_ps(-0.0f)), _mm256_set1_ps(1.0f)));
}
inline Float8 lanePow2(Float8 n) {
  return Float8(
      _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(_mm256_cvttps_epi32(n.v), _mm256_set1_epi32(127)), 23)));
}
inline void laneSplitExponent(Float8 x, Float8& e, Float8& m) {
  const __m256i bits = _mm256_castps_si256(x.v);
  e = Float8(_mm256_cvtepi32_ps(_mm256_sub_epi32(_mm256_srli_epi32(bits, 23), _mm256_set1_epi32(127))));
  m = Float8(_mm256_castsi256_ps(
      _mm256_or_si256(_mm256_and_si256(bits, _mm256_set1_epi32(0x007fffff)), _mm256_set1_epi32(0x3f800000))));
}
#endif

// Loads and stores of a lane value from consecutive floats, the same call
// for a lone float (one float) and for the lane types (their width).
inline float laneLoad(const float* p, float) { return *p; }
inline void laneStore(float x, float* p) { *p = x; }
inline Float4 laneLoad(const float* p, Float4) { return Float4::load(p); }
inline void laneStore(Float4 x, float* p) { x.store(p); }
#if defined(__AVX2__)
inline Float8 laneLoad(const float* p, Float8) { return Float8::load(p); }
inline void laneStore(Float8 x, float* p) { x.store(p); }
#endif
template <class F>
F laneLoad(const float* p) {
  return laneLoad(p, F(0.0f));
}
// A mask kept in memory as 1.0 (set) or 0.0 per lane.
template <class F, class M>
void laneStoreFlag(M mask, float* p) {
  laneStore(select(mask, F(1.0f), F(0.0f)), p);
}
template <class F>
auto laneLoadFlag(const float* p) {
  return laneLoad<F>(p) > F(0.5f);
}

template <class F>
F laneMin(F a, F b) {
  return select(a < b, a, b);
}

// sqrt(max(x, 0)): 0 for a negative or NaN x, in either form.
template <class F>
F laneSafeSqrt(F x) {
  return laneSqrt(laneMax(x, F(0.0f)));
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
