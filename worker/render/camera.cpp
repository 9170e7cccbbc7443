#include "camera.h"

#include <algorithm>
#include <cmath>

namespace tessera {

Camera Camera::fromMatrix(const mat4& m, float yfov) {
  Camera c;
  c.position = vec3(m[3]);
  c.right = glm::normalize(vec3(m[0]));
  c.up = glm::normalize(vec3(m[1]));
  c.forward = -glm::normalize(vec3(m[2]));
  // Re-orthonormalise: glTF allows scale on camera nodes.
  c.up = glm::normalize(c.up - glm::dot(c.up, c.forward) * c.forward);
  c.right = glm::cross(c.forward, c.up);
  c.yfov = yfov;
  return c;
}

Camera Camera::lookAt(const vec3& position, const vec3& target, const vec3& up, float yfov) {
  Camera c;
  c.position = position;
  c.forward = glm::normalize(target - position);
  vec3 right = glm::cross(c.forward, up);
  if (glm::length(right) < 1e-6f) right = glm::cross(c.forward, std::abs(c.forward.y) < 0.9f ? vec3(0, 1, 0) : vec3(1, 0, 0));
  c.right = glm::normalize(right);
  c.up = glm::cross(c.right, c.forward);
  c.yfov = yfov;
  return c;
}

Camera Camera::framing(const vec3& lo, const vec3& hi, float aspect) {
  Camera c;
  const vec3 centre = 0.5f * lo + 0.5f * hi;
  const float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
  c.yfov = 2.0f * std::atan(std::tan(0.5f * 0.8f));  // 45.8 degrees
  const float halfFov = 0.5f * std::min(c.yfov, 2.0f * std::atan(std::tan(0.5f * c.yfov) * aspect));
  const float distance = radius / std::sin(halfFov);
  // Raised and turned 25 degrees each way from +Z: a flat model seen from
  // straight ahead vanishes edge-on, and a box reads as a square.
  constexpr float kTurn = 25.0f * kPi / 180.0f;
  const vec3 away(std::sin(kTurn) * std::cos(kTurn), std::sin(kTurn), std::cos(kTurn) * std::cos(kTurn));
  return lookAt(centre + distance * away, centre, vec3(0, 1, 0), c.yfov);
}

bool Camera::isUsable() const {
  auto unit = [](const vec3& v) { return std::abs(glm::dot(v, v) - 1.0f) < 1e-3f; };  // false for NaN
  return isUsableCoordinate(position) && unit(right) && unit(up) && unit(forward) &&
         std::abs(glm::dot(right, up)) < 1e-3f && std::abs(glm::dot(up, forward)) < 1e-3f &&
         std::abs(glm::dot(forward, right)) < 1e-3f && yfov > 0.0f && yfov < kPi;
}

ImagePlane Camera::imagePlane(int width, int height) const {
  const float tanHalf = std::tan(0.5f * yfov);
  const float aspect = float(width) / float(height);
  return ImagePlane{position, right, up, forward, tanHalf * aspect, tanHalf, 1.0f / float(width), 1.0f / float(height)};
}

}  // namespace tessera
