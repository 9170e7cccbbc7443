#pragma once
// The render core's transcendental functions, each implemented once, as a
// template over the lane type of lane_math.h: a lone float for the one-path
// code, Float4 (and wider lanes) for kernels over many paths. Every step is
// a correctly rounded IEEE operation or an exact bit manipulation, so each
// lane of a wide call returns the bits of the scalar call: a path shaded in
// lanes and the same path shaded alone agree to the last bit, on every x86
// host, which libm cannot promise (its float and double routines, and the
// FMA variants it picks at run time, differ).
//
// Each function reduces its argument exactly to a small interval and
// evaluates a polynomial there (tools/fit_lane_polynomials.py fits the
// coefficients and measures the error): at most 2 ulp over the domains
// below (3 for laneExp2m1, laneAtan2 and laneAcos: lane_transcendentals_test),
// where libm's double routines rounded to float gave 0.5. Domains:
//   laneLog2       x >= 0 (0: -inf; negative or NaN: NaN; +inf: +inf)
//   laneExp2       any x (underflows gradually to 0, overflows to +inf; NaN: NaN)
//   laneExp       e^x = 2^(x log2 e), any x
//   laneExp2m1     2^x - 1, accurate near 0 too; any x
//   lanePow        x >= 0, y finite: exp2(y log2 x), relative error ~ |y log2 x| ulp
//   laneSinCos2Pi  sin and cos of 2 pi u (u in turns), |u| < 2^20
//   laneAtan2      finite y, x; NaN: NaN. Unlike libm it ignores the sign of
//                  a zero: atan2(+-0, x) = 0 for x >= 0 and pi for x < 0
//                  (never -pi), and atan2(+-0, +-0) = 0
//   laneAcos       x in [-1, 1]
#include <cstddef>

#include "lane_math.h"

namespace tessera {
inline namespace TESSERA_LANE_ISA {

namespace lane_detail {

// Coefficients of the reduced polynomials, lowest power first.
constexpr float kLog2[] = {1.442695022e+00f,  -7.213475108e-01f, 4.809107780e-01f,
                           -3.606921136e-01f, 2.879017591e-01f,  -2.391948998e-01f,
                           2.161191255e-01f,  -2.057056129e-01f, 1.228052825e-01f};  // log2(1 + f) / f
constexpr float kExp2[] = {1.000000000e+00f, 6.931471825e-01f, 2.402264625e-01f, 5.550329015e-02f,
                           9.618519805e-03f, 1.339985989e-03f, 1.533757750e-04f};  // 2^r
constexpr float kExp2m1[] = {6.931471825e-01f, 2.402265072e-01f, 5.550410971e-02f,
                             9.618132375e-03f, 1.333354623e-03f, 1.540235244e-04f,
                             1.525420430e-05f, 1.337386834e-06f, 1.016687037e-07f};  // (2^r - 1) / r, |r| <= 1
constexpr float kSin2Pi[] = {6.283185482e+00f, -4.134170151e+01f, 8.160520172e+01f, -7.669776917e+01f,
                             4.146983337e+01f};  // sin(2 pi r) / r, in r^2
constexpr float kCos2Pi[] = {1.000000000e+00f, -1.973920822e+01f, 6.493930817e+01f, -8.544229126e+01f,
                             5.920267868e+01f};  // cos(2 pi r), in r^2
constexpr float kAtan[] = {1.000000000e+00f,  -3.333330750e-01f, 1.999818981e-01f,
                           -1.423963308e-01f, 1.057049558e-01f,  -6.027851999e-02f};  // atan(z) / z, in z^2

template <class F, size_t N>
F horner(const float (&c)[N], F t) {
  F r = F(c[N - 1]);
  for (size_t i = N - 1; i-- > 0;) r = r * t + F(c[i]);
  return r;
}

// The integer nearest x (ties to even), for |x| < 2^22: adding 1.5 2^23
// leaves no fraction bits, and the subtraction is exact.
template <class F>
F roundToInteger(F x) {
  const F magic(12582912.0f);
  return (x + magic) - magic;
}

}  // namespace lane_detail

template <class F>
F laneLog2(F x) {
  using namespace lane_detail;
  constexpr float kInf = __builtin_inff();
  // Denormals are scaled into the normal range first.
  const auto tiny = x < F(1.17549435e-38f);
  F e, m;
  laneSplitExponent(select(tiny, x * F(16777216.0f), x), e, m);
  // m in [sqrt(1/2), sqrt(2)): f = m - 1 is exact and small on both sides of 1.
  const auto high = m > F(1.41421354f);
  m = select(high, m * F(0.5f), m);
  e = select(high, e + F(1.0f), e) - select(tiny, F(24.0f), F(0.0f));
  const F f = m - F(1.0f);
  F r = e + f * horner(kLog2, f);
  r = select(x == F(0.0f), F(-kInf), r);
  r = select(x == F(kInf), F(kInf), r);
  return select(!(x >= F(0.0f)), F(__builtin_nanf("")), r);
}

template <class F>
F laneExp2(F x) {
  using namespace lane_detail;
  // Beyond [-151, 129] the result is 0 or +inf whatever the fraction.
  const F xc = laneMin(laneMax(x, F(-151.0f)), F(129.0f));
  const F n = roundToInteger(xc);
  const F p = horner(kExp2, xc - n);  // 2^r, r in [-1/2, 1/2], exact reduction
  // 2^n in two factors, each a normal float, so that a result in the
  // denormal range is rounded once and an overflow reaches +inf.
  const F n1 = roundToInteger(n * F(0.5f));
  const F r = p * lanePow2(n1) * lanePow2(n - n1);
  return select(laneIsNan(x), x, r);
}

// e^x as 2^(x log2 e): the product's rounding is a relative error of |x| ulp
// in the result (Beer-Lambert attenuation, where |x| is a few units).
template <class F>
F laneExp(F x) {
  return laneExp2(x * F(1.442695041f));
}

template <class F>
F laneExp2m1(F x) {
  using namespace lane_detail;
  const auto near = laneAbs(x) <= F(1.0f);
  // Near 0, r Q(r) keeps the relative precision that 2^x - 1 would lose.
  return select(near, x * horner(kExp2m1, x), laneExp2(x) - F(1.0f));
}

template <class F>
F lanePow(F x, F y) {
  // x^0 = 1 for every x, 0 and +inf included (where y log2 x would be NaN).
  return select(y == F(0.0f), F(1.0f), laneExp2(y * laneLog2(x)));
}

template <class F>
struct LaneSinCos {
  F sin, cos;
};

template <class F>
LaneSinCos<F> laneSinCos2Pi(F u) {
  using namespace lane_detail;
  // u = n / 4 + r, |r| <= 1/8: quarter turns n, exact (r is a multiple of
  // u's ulp no larger than u).
  const F n = roundToInteger(u * F(4.0f));
  const F r = u - n * F(0.25f);
  const F r2 = r * r;
  const F s = r * horner(kSin2Pi, r2), c = horner(kCos2Pi, r2);
  // The quadrant n mod 4 (floor(n / 4) is the integer nearest (n - 1.5) / 4, never a tie).
  const F q = n - F(4.0f) * roundToInteger((n - F(1.5f)) * F(0.25f));
  const auto q1 = q == F(1.0f), q2 = q == F(2.0f), q3 = q == F(3.0f);
  const F minusS = s * F(-1.0f), minusC = c * F(-1.0f);
  LaneSinCos<F> out;
  out.sin = select(q1, c, select(q2, minusS, select(q3, minusC, s)));
  out.cos = select(q1, minusS, select(q2, minusC, select(q3, s, c)));
  return out;
}

template <class F>
F laneAtan2(F y, F x) {
  using namespace lane_detail;
  // pi, pi/2 and pi/4 as float plus the float of what that leaves out: the
  // reflections below add the small part last, one rounding each.
  constexpr float kPiHi = 3.141592741e+00f, kPiLo = -8.742277657e-08f;
  constexpr float kHalfPiHi = 1.570796371e+00f, kHalfPiLo = -4.371138829e-08f;
  constexpr float kQuarterPiHi = 7.853981853e-01f, kQuarterPiLo = -2.185569414e-08f;
  const F ax = laneAbs(x), ay = laneAbs(y);
  const F big = laneMax(ax, ay), small = laneMin(ax, ay);
  const F t = select(big == F(0.0f), F(0.0f), small / big);  // in [0, 1]
  // Above tan(pi/8), atan t = pi/4 + atan((t - 1) / (t + 1)).
  const auto upper = t > F(0.414213568f);
  const F z = select(upper, (t - F(1.0f)) / (t + F(1.0f)), t);
  const F p = z * horner(kAtan, z * z);
  F a = select(upper, F(kQuarterPiHi) + (p + F(kQuarterPiLo)), p);
  a = select(ay > ax, F(kHalfPiHi) + (F(kHalfPiLo) - a), a);
  a = select(x < F(0.0f), F(kPiHi) + (F(kPiLo) - a), a);
  a = select(y < F(0.0f), a * F(-1.0f), a);
  return select(laneIsNan(x) || laneIsNan(y), x + y, a);
}

// acos x as the angle of (x, sqrt(1 - x^2)): 1 - x and 1 + x are exact
// where x is near 1 or -1, so the angle keeps its precision there.
template <class F>
F laneAcos(F x) {
  return laneAtan2(laneSafeSqrt((F(1.0f) - x) * (F(1.0f) + x)), x);
}

}  // namespace TESSERA_LANE_ISA
}  // namespace tessera
