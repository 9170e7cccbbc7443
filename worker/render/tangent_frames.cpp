#include "tangent_frames.h"

#include <algorithm>
#include <cmath>

namespace tessera {

namespace {

float angleBetween(const vec3& a, const vec3& b) {
  const float la = glm::length(a), lb = glm::length(b);
  if (!(la > 0.0f) || !(lb > 0.0f)) return 0.0f;
  return std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0f, 1.0f));
}

bool finite(const vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

std::vector<vec4> generateTangents(const std::vector<vec3>& positions, const std::vector<vec3>& normals,
                                   const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices) {
  const size_t n = positions.size();
  std::vector<vec3> tangentSum(n, vec3(0.0f)), bitangentSum(n, vec3(0.0f)), normalSum(n, vec3(0.0f));
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    const uint32_t v[3] = {indices[t], indices[t + 1], indices[t + 2]};
    if (v[0] >= n || v[1] >= n || v[2] >= n || uvs.size() < n) continue;
    for (int corner = 0; corner < 3; ++corner) {
      const uint32_t a = v[corner], b = v[(corner + 1) % 3], c = v[(corner + 2) % 3];
      const vec3 e1 = positions[b] - positions[a], e2 = positions[c] - positions[a];
      // Texture axes: u right, "up" = -v (glTF's v runs down the image).
      const float du1 = uvs[b].x - uvs[a].x, du2 = uvs[c].x - uvs[a].x;
      const float dv1 = -(uvs[b].y - uvs[a].y), dv2 = -(uvs[c].y - uvs[a].y);
      const float det = du1 * dv2 - du2 * dv1;
      const float angle = angleBetween(e1, e2);
      const vec3 faceNormal = glm::cross(e1, e2);
      if (finite(faceNormal)) normalSum[a] += faceNormal;
      if (!(std::abs(det) > 0.0f) || !(angle > 0.0f)) continue;
      const vec3 tangent = (e1 * dv2 - e2 * dv1) / det;
      const vec3 bitangent = (e2 * du1 - e1 * du2) / det;
      const float lt = glm::length(tangent), lb = glm::length(bitangent);
      if (!(lt > 0.0f) || !std::isfinite(lt) || !(lb > 0.0f) || !std::isfinite(lb)) continue;
      // Directions only: a triangle's weight is its angle, not its uv scale.
      tangentSum[a] += tangent * (angle / lt);
      bitangentSum[a] += bitangent * (angle / lb);
    }
  }
  std::vector<vec4> out(n, vec4(0.0f, 0.0f, 0.0f, 1.0f));
  for (size_t i = 0; i < n; ++i) {
    vec3 normal = i < normals.size() && glm::dot(normals[i], normals[i]) > 0.0f ? normals[i] : normalSum[i];
    const float ln = glm::length(normal);
    if (!(ln > 0.0f) || !std::isfinite(ln)) continue;
    normal /= ln;
    vec3 t = tangentSum[i] - glm::dot(tangentSum[i], normal) * normal;
    const float lt = glm::length(t);
    if (!(lt > 1e-12f) || !std::isfinite(lt)) continue;
    t /= lt;
    const float w = glm::dot(glm::cross(normal, t), bitangentSum[i]) < 0.0f ? -1.0f : 1.0f;
    out[i] = vec4(t, w);
  }
  return out;
}

}  // namespace tessera
