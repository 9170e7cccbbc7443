#!/usr/bin/env python3
"""Fits the polynomials of worker/render/lane_transcendentals.h and checks them.

Each function is reduced to a small interval where a polynomial in float
arithmetic (Horner's rule, no FMA) is accurate to about an ulp. The fit is
least squares on Chebyshev nodes, weighted by 1/|target| so that the error
is relative, in double; the coefficients are then rounded to float and the
whole reduced evaluation is replayed in float32 against double references.
Prints C++ initialisers and the worst error in ulps over a dense grid.

usage: fit_lane_polynomials.py
"""
import numpy as np

f32 = np.float32


def fit(target, lo, hi, degree, basis="x", nodes=4000):
    """Coefficients c[0..degree] (float32) of sum c_k b(x)^k, relative LSQ fit."""
    k = np.arange(nodes)
    x = 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (k + 0.5) / nodes)
    t = x * x if basis == "x2" else x
    y = target(x)
    w = 1.0 / np.maximum(np.abs(y), 1e-300)
    a = np.vstack([t ** j for j in range(degree + 1)]).T
    c, *_ = np.linalg.lstsq(a * w[:, None], y * w, rcond=None)
    return [f32(v) for v in c]


def horner(c, t):
    r = np.full_like(t, c[-1], dtype=np.float32)
    for v in reversed(c[:-1]):
        r = f32(r * t) + v
        r = r.astype(np.float32)
    return r


def ulps(got, want):
    want32 = want.astype(np.float32)
    spacing = np.spacing(np.abs(want32)).astype(np.float64)
    return np.abs(got.astype(np.float64) - want) / spacing


def show(name, c):
    print("// %s" % name)
    print("constexpr float %s[] = {%s};" % (name, ", ".join("%.9ef" % v for v in c)))


# log2(1 + f) = f * P(f), f = m - 1, m in [sqrt(1/2), sqrt(2))
lo, hi = np.sqrt(0.5) - 1.0, np.sqrt(2.0) - 1.0
P = fit(lambda f: np.where(f == 0, 1 / np.log(2), np.log2(1 + f) / np.where(f == 0, 1, f)), lo, hi, 8)
show("kLog2", P)
f = np.linspace(lo, hi, 200001).astype(np.float32)
f = f[f != 0]
print("  log2(1+f): max %.2f ulp" % ulps(f32(f) * horner(P, f), np.log2(1 + f.astype(np.float64))).max())

# 2^r, r in [-1/2, 1/2]
E = fit(lambda r: 2.0 ** r, -0.5, 0.5, 6)
show("kExp2", E)
r = np.linspace(-0.5, 0.5, 200001).astype(np.float32)
print("  2^r: max %.2f ulp" % ulps(horner(E, r), 2.0 ** r.astype(np.float64)).max())

# 2^r - 1 = r * Q(r), r in [-1, 1] (beyond, 2^r - 1 loses at most an ulp to cancellation)
Q = fit(lambda r: np.where(r == 0, np.log(2), np.expm1(r * np.log(2)) / np.where(r == 0, 1, r)), -1.0, 1.0, 8)
show("kExp2m1", Q)
r = np.linspace(-1, 1, 200001).astype(np.float32)
r = r[r != 0]
print("  2^r-1: max %.2f ulp" % ulps(f32(r) * horner(Q, r), np.expm1(r.astype(np.float64) * np.log(2))).max())

# sin(2 pi r) = r * S(r^2), cos(2 pi r) = C(r^2), r in [-1/8, 1/8]
S = fit(lambda r: np.where(r == 0, 2 * np.pi, np.sin(2 * np.pi * r) / np.where(r == 0, 1, r)), -0.125, 0.125, 4, "x2")
C = fit(lambda r: np.cos(2 * np.pi * r), -0.125, 0.125, 4, "x2")
show("kSin2Pi", S)
show("kCos2Pi", C)
r = np.linspace(-0.125, 0.125, 200001).astype(np.float32)
r2 = (r * r).astype(np.float32)
rr = r[r != 0]
print("  sin(2 pi r): max %.2f ulp" % ulps(f32(rr) * horner(S, (rr * rr).astype(np.float32)), np.sin(2 * np.pi * rr.astype(np.float64))).max())
print("  cos(2 pi r): max %.2f ulp" % ulps(horner(C, r2), np.cos(2 * np.pi * r.astype(np.float64))).max())

# atan(z) = z * A(z^2), z in [0, tan(pi/8)]
t8 = np.tan(np.pi / 8)
A = fit(lambda z: np.where(z == 0, 1.0, np.arctan(z) / np.where(z == 0, 1, z)), -t8, t8, 5, "x2")
show("kAtan", A)
z = np.linspace(1e-6, t8, 200001).astype(np.float32)
print("  atan(z): max %.2f ulp" % ulps(f32(z) * horner(A, (z * z).astype(np.float32)), np.arctan(z.astype(np.float64))).max())
