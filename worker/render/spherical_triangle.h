#pragma once
// A planar triangle as seen from a point x: the spherical triangle its
// central projection covers on the unit sphere around x, its solid angle,
// uniform sampling of directions inside it (Arvo 1995, "Stratified sampling
// of spherical triangles") and the density of those directions.
//
// Everything is computed in double from the float inputs: the spherical
// excess alpha + beta + gamma - pi of a small triangle is a difference of
// numbers near pi, and Arvo's construction takes square roots of 1 - q^2
// with q near 1; in double a triangle down to ~1e-6 sr keeps its sampling
// density exact to ~1e-7 (in float, pbrt-v4 stops at 3e-4 sr). Below that,
// and where the triangle is seen edge-on, the caller samples by area.
#include <optional>

#include "math.h"

namespace tessera {

struct SphericalTriangle {
  glm::dvec3 a, b, c;       // unit directions from x to the vertices p0, p1, p2
  double solidAngle = 0.0;  // steradians, in [0, 2 pi]; 0 when degenerate
};

// The triangle (p0, p1, p2) seen from x. Its solid angle comes from the Van
// Oosterom-Strackee formula tan(Omega / 2) = |a.(b x c)| / (1 + a.b + b.c + c.a),
// which keeps its relative precision for tiny triangles (no difference of
// angles near pi). x on the triangle's plane (seen edge-on), at a vertex,
// or a degenerate triangle: solid angle 0.
SphericalTriangle sphericalTriangle(const vec3& x, const vec3& p0, const vec3& p1, const vec3& p2);

// A direction uniform in the solid angle of t (pdf 1 / t.solidAngle), by
// Arvo's inversion: u.x picks the sub-triangle (a, b, c') of area
// u.x * Omega, with c' on the arc from a to c; u.y picks the point on the arc
// from b to c' whose cosine to b is uniform. Nothing (nullopt) for a
// triangle of zero solid angle or where the construction breaks down.
std::optional<glm::dvec3> sampleSphericalTriangle(const SphericalTriangle& t, vec2 u);

// Whether the unit direction w from x points into t (on the same side of
// all three great circles through its edges as the opposite vertex).
bool sphericalTriangleContains(const SphericalTriangle& t, const glm::dvec3& w);

// The density of sampleSphericalTriangle: 1 / Omega inside t, 0 outside.
double sphericalTrianglePdf(const SphericalTriangle& t, const glm::dvec3& w);

// Barycentrics (b1, b2) of the point where the ray x + s w (s > 0) meets the
// plane of (p0, p1, p2) (b0 = 1 - b1 - b2): the point of the triangle that a
// sampled direction w stands for. Not clamped to the triangle (a direction
// on an edge may land a rounding error outside); nothing when w is parallel
// to the plane or the plane lies behind x.
std::optional<glm::dvec2> barycentricsAlong(const vec3& x, const glm::dvec3& w, const vec3& p0, const vec3& p1,
                                            const vec3& p2);

}  // namespace tessera
