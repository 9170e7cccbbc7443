#pragma once
// Shared vector types and small helpers. Geometry is single precision (what
// Embree traces); image accumulation is double precision (see film.h).
#include <glm/glm.hpp>
#include <cmath>
#include <cstdint>

namespace tessera {

using glm::vec2;
using glm::vec3;
using glm::vec4;
using glm::mat3;
using glm::mat4;
using Color = glm::vec3;  // linear RGB radiance or reflectance

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 1.0f / kPi;
constexpr float kTwoPi = 2.0f * kPi;
// The largest float below 1: where a rescaled uniform must stay in [0, 1).
constexpr float kOneMinusEpsilon = 0x1.fffffep-1f;

inline float luminance(const Color& c) { return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b; }
inline float maxComponent(const Color& c) { return std::max(c.r, std::max(c.g, c.b)); }
inline bool isFinite(const Color& c) { return std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b); }

// Scene geometry, lights and cameras must lie within +-kMaxCoordinate: past
// it, a scene's extent, the distance at which it is framed and the squared
// distances of light sampling overflow single precision.
constexpr float kMaxCoordinate = 1e15f;
inline bool isUsableCoordinate(const vec3& p) {
  return std::abs(p.x) <= kMaxCoordinate && std::abs(p.y) <= kMaxCoordinate && std::abs(p.z) <= kMaxCoordinate;
}
inline bool isBlack(const Color& c) { return c.r <= 0.0f && c.g <= 0.0f && c.b <= 0.0f; }

// Orthonormal frame with n as the local z axis (Duff et al. 2017, branchless).
struct Frame {
  vec3 s, t, n;
  Frame() = default;
  explicit Frame(const vec3& normal) : n(normal) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    s = vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    t = vec3(b, sign + n.y * n.y * a, -n.y);
  }
  vec3 toLocal(const vec3& v) const { return vec3(glm::dot(v, s), glm::dot(v, t), glm::dot(v, n)); }
  vec3 toWorld(const vec3& v) const { return s * v.x + t * v.y + n * v.z; }
};

// Mirror of w about n: R = 2 (n.w) n - w. (Not named reflect: glm::reflect,
// found by argument-dependent lookup, mirrors the other way.)
inline vec3 mirror(const vec3& w, const vec3& n) { return 2.0f * glm::dot(n, w) * n - w; }
inline glm::dvec3 mirror(const glm::dvec3& w, const glm::dvec3& n) { return 2.0 * glm::dot(n, w) * n - w; }

}  // namespace tessera
