#include "spherical_triangle.h"

#include <algorithm>
#include <cmath>

namespace tessera {

namespace {

using glm::dvec2;
using glm::dvec3;

// The part of unit vector v perpendicular to unit vector n, written as
// (v - n) - (n.(v - n)) n: when v is close to n the difference v - n is
// small and exact to its own precision, where v - (n.v) n would subtract
// numbers near 1.
dvec3 perpendicularPart(const dvec3& v, const dvec3& n) {
  const dvec3 d = v - n;
  return d - glm::dot(n, d) * n;
}

// Sine and cosine of the spherical angle at vertex a between the great arcs
// to b and to c: the angle between the arcs' tangents at a. No inverse
// trigonometry: Arvo's formulas need only these two.
struct SinCos {
  double sin, cos;
};
SinCos angleAt(const dvec3& a, const dvec3& b, const dvec3& c) {
  const dvec3 tb = perpendicularPart(b, a), tc = perpendicularPart(c, a);
  const double s = glm::length(glm::cross(tb, tc)), co = glm::dot(tb, tc), invR = 1.0 / std::sqrt(s * s + co * co);
  return {s * invR, co * invR};
}

// 1 - cos of the angle between unit vectors u and v, as |u - v|^2 / 2:
// no cancellation when they are close.
double oneMinusCos(const dvec3& u, const dvec3& v) {
  const dvec3 d = u - v;
  return 0.5 * glm::dot(d, d);
}

}  // namespace

SphericalTriangle sphericalTriangle(const vec3& x, const vec3& p0, const vec3& p1, const vec3& p2) {
  SphericalTriangle t;
  const dvec3 X(x);
  // Differences of floats, exact in double for coordinates within a factor 2^29 of each other.
  const dvec3 d0 = dvec3(p0) - X, d1 = dvec3(p1) - X, d2 = dvec3(p2) - X;
  const double l0 = glm::length(d0), l1 = glm::length(d1), l2 = glm::length(d2);
  if (!(l0 > 0.0 && l1 > 0.0 && l2 > 0.0) || !std::isfinite(l0 + l1 + l2)) return t;
  t.a = d0 * (1.0 / l0);
  t.b = d1 * (1.0 / l1);
  t.c = d2 * (1.0 / l2);
  // a.(b x c) = a.((b - a) x (c - a)): the small edge vectors of a small
  // triangle are exact to their own precision, b x c of nearly parallel
  // vectors is not.
  const double det = glm::dot(t.a, glm::cross(t.b - t.a, t.c - t.a));
  const double denominator = 1.0 + glm::dot(t.a, t.b) + glm::dot(t.b, t.c) + glm::dot(t.c, t.a);
  // det = 0: x on the triangle's plane, whether beside the triangle (Omega 0)
  // or on it (the formula would say 2 pi, a hemisphere no ray from x can hit
  // through the plane): either way nothing to sample by solid angle.
  if (!(det != 0.0) || !std::isfinite(det) || !std::isfinite(denominator)) return t;
  t.solidAngle = 2.0 * std::atan2(std::abs(det), denominator);
  return t;
}

std::optional<glm::dvec3> sampleSphericalTriangle(const SphericalTriangle& t, vec2 u) {
  if (!(t.solidAngle > 0.0)) return std::nullopt;
  const dvec3 &a = t.a, &b = t.b, &c = t.c;
  const SinCos alpha = angleAt(a, b, c);
  const double cosAlpha = alpha.cos, sinAlpha = alpha.sin;
  if (!(sinAlpha > 0.0)) return std::nullopt;
  // The sub-triangle (a, b, c') of area A' = u.x Omega shares a and b with
  // the whole; its angle at c' follows from A' + pi - alpha = beta + gamma'
  // and the spherical law of cosines, which Arvo solves for cos |a c'|:
  //   s = sin(A' - alpha), t = cos(A' - alpha), u = t - cos(alpha),
  //   v = s + sin(alpha) cos|ab|, q = ((v t - u s) cos(alpha) - v) / ((v s + u t) sin(alpha)).
  const double area = double(u.x) * t.solidAngle;
  const double sinArea = std::sin(area), cosArea = std::cos(area);
  const double s = sinArea * cosAlpha - cosArea * sinAlpha, tt = cosArea * cosAlpha + sinArea * sinAlpha;
  const double uu = tt - cosAlpha;
  const double vv = s + sinAlpha * glm::dot(a, b);
  const double denominator = (vv * s + uu * tt) * sinAlpha;
  if (!(denominator != 0.0)) return std::nullopt;
  const double q = std::clamp(((vv * tt - uu * s) * cosAlpha - vv) / denominator, -1.0, 1.0);
  // c' on the great circle from a towards c, at cos q from a.
  const dvec3 towardsC = perpendicularPart(c, a);
  const double lc = glm::length(towardsC);
  if (!(lc > 0.0)) return std::nullopt;
  const dvec3 cp = q * a + (std::sqrt(std::max(0.0, (1.0 - q) * (1.0 + q))) / lc) * towardsC;
  // Along the arc from b to c', 1 - cos(theta) uniform in [0, 1 - b.c']:
  // the band of the sub-triangle between theta and theta + d theta has an
  // area proportional to sin(theta) d theta.
  const double h = double(u.y) * oneMinusCos(cp, b);  // 1 - cos(theta)
  const double cosTheta = 1.0 - h, sinTheta = std::sqrt(std::max(0.0, h * (2.0 - h)));
  const dvec3 towardsCp = perpendicularPart(cp, b);
  const double lcp = glm::length(towardsCp);
  // c' = b (u.x at the end where the sub-triangle is the arc itself): the direction is b.
  // Unit up to rounding: a combination of orthonormal b and towardsCp / lcp.
  const dvec3 w = lcp > 0.0 ? cosTheta * b + (sinTheta / lcp) * towardsCp : b;
  if (!std::isfinite(w.x + w.y + w.z)) return std::nullopt;
  return w;
}

bool sphericalTriangleContains(const SphericalTriangle& t, const glm::dvec3& w) {
  if (!(t.solidAngle > 0.0)) return false;
  // The orientation of (a, b, c); w must lie on its side of each edge's plane.
  const double sign = glm::dot(t.a, glm::cross(t.b, t.c)) > 0.0 ? 1.0 : -1.0;
  return sign * glm::dot(w, glm::cross(t.a, t.b)) >= 0.0 && sign * glm::dot(w, glm::cross(t.b, t.c)) >= 0.0 &&
         sign * glm::dot(w, glm::cross(t.c, t.a)) >= 0.0;
}

double sphericalTrianglePdf(const SphericalTriangle& t, const glm::dvec3& w) {
  return sphericalTriangleContains(t, w) ? 1.0 / t.solidAngle : 0.0;
}

std::optional<glm::dvec2> barycentricsAlong(const vec3& x, const glm::dvec3& w, const vec3& p0, const vec3& p1,
                                            const vec3& p2) {
  // x + s w = p0 + b1 (p1 - p0) + b2 (p2 - p0), by Cramer's rule (Moeller-Trumbore).
  const dvec3 o(p0), e1 = dvec3(p1) - o, e2 = dvec3(p2) - o, r = dvec3(x) - o;
  const dvec3 pv = glm::cross(w, e2);
  const double det = glm::dot(e1, pv);
  if (!(det != 0.0)) return std::nullopt;
  const double inv = 1.0 / det;
  const dvec3 qv = glm::cross(r, e1);
  const double b1 = glm::dot(r, pv) * inv, b2 = glm::dot(w, qv) * inv, s = glm::dot(e2, qv) * inv;
  if (!(s > 0.0) || !std::isfinite(b1 + b2)) return std::nullopt;
  return dvec2(b1, b2);
}

}  // namespace tessera
