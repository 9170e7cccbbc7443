#include "probe_mapping.h"

#include <algorithm>
#include <cmath>

#include "lane_transcendentals.h"

namespace tessera {

std::optional<ProbeMapping> parseProbeMapping(const std::string& name) {
  if (name == "latlong") return ProbeMapping::LatLong;
  if (name == "angular") return ProbeMapping::Angular;
  return std::nullopt;
}

const char* probeMappingName(ProbeMapping mapping) {
  return mapping == ProbeMapping::LatLong ? "latlong" : "angular";
}

bool probeMappingFits(ProbeMapping mapping, int width, int height) {
  if (mapping == ProbeMapping::LatLong) return width == 2 * height || (width == 1 && height == 1);
  return width == height;
}

vec2 directionToImage(ProbeMapping mapping, const vec3& d) {
  if (mapping == ProbeMapping::LatLong) {
    const float s = 0.5f + laneAtan2(d.x, -d.z) / kTwoPi;
    const float t = laneAcos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    return vec2(s, t);
  }
  const float planar = std::sqrt(d.x * d.x + d.y * d.y);
  float u = 0.0f, v = 0.0f;
  if (planar > 0.0f) {
    // atan2, not acos(-d.z): near straight back d.z rounds to 1 and acos loses the angle.
    const float r = laneAtan2(planar, -d.z) / (kPi * planar);
    u = d.x * r;
    v = d.y * r;
  } else if (d.z > 0.0f) {
    u = 1.0f;  // straight back: anywhere on the rim
  }
  return vec2(0.5f * (u + 1.0f), 0.5f * (1.0f - v));
}

std::optional<vec3> imageToDirection(ProbeMapping mapping, vec2 st) {
  if (mapping == ProbeMapping::LatLong) {
    // phi = 2 pi (s - 1/2), theta = pi t, in turns.
    const LaneSinCos<float> phi = laneSinCos2Pi(st.x - 0.5f), theta = laneSinCos2Pi(0.5f * st.y);
    return vec3(theta.sin * phi.sin, theta.cos, -theta.sin * phi.cos);
  }
  const float u = 2.0f * st.x - 1.0f, v = 1.0f - 2.0f * st.y;
  const float rho = std::sqrt(u * u + v * v);
  if (rho > 1.0f) return std::nullopt;
  if (rho <= 0.0f) return vec3(0.0f, 0.0f, -1.0f);
  const LaneSinCos<float> phi = laneSinCos2Pi(0.5f * rho);  // phi = pi rho
  return vec3(phi.sin * u / rho, phi.sin * v / rho, -phi.cos);
}

float imageJacobian(ProbeMapping mapping, vec2 st) {
  if (mapping == ProbeMapping::LatLong) return 2.0f * kPi * kPi * laneSinCos2Pi(0.5f * st.y).sin;
  const float u = 2.0f * st.x - 1.0f, v = 1.0f - 2.0f * st.y;
  const float rho = std::sqrt(u * u + v * v);
  if (rho > 1.0f) return 0.0f;
  if (rho < 1e-6f) return 4.0f * kPi * kPi;  // limit of sin(pi rho) / rho
  return 4.0f * kPi * laneSinCos2Pi(0.5f * rho).sin / rho;
}

}  // namespace tessera
