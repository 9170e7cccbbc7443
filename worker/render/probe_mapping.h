#pragma once
// Where a direction lands on a light probe (CONTRACT "Environment").
// Image coordinates (s, t) in [0,1]^2: s to the right, t down, row 0 at the top.
// Directions are in the probe's own frame (before probe rotation).
//
// latlong: s = 0.5 + atan2(d.x, -d.z) / (2 pi), t = acos(d.y) / pi
//          (the centre column looks along -Z);
//          dω = 2 pi^2 sin(theta) ds dt.
// angular (Debevec, seed DIGEST item 12): u = 2s - 1, v = 1 - 2t (v up),
//          rho = sqrt(u^2 + v^2), phi = pi rho is the angle from forward (-Z),
//          so (u, v) = (d.x, d.y) * acos(-d.z) / (pi sqrt(d.x^2 + d.y^2));
//          dω = pi sin(phi) / rho du dv = 4 pi sin(pi rho) / rho ds dt, rho <= 1.
#include <optional>
#include <string>
#include "math.h"

namespace tessera {

enum class ProbeMapping { LatLong, Angular };

std::optional<ProbeMapping> parseProbeMapping(const std::string& name);
const char* probeMappingName(ProbeMapping mapping);
// Whether a width x height image can be read with `mapping`: latlong needs
// 2:1 (or a single texel), angular a square.
bool probeMappingFits(ProbeMapping mapping, int width, int height);

vec2 directionToImage(ProbeMapping mapping, const vec3& d);
// nullopt where the image point is not a direction (outside the angular disk).
std::optional<vec3> imageToDirection(ProbeMapping mapping, vec2 st);
// dω / (ds dt) at image point st; 0 outside the map.
float imageJacobian(ProbeMapping mapping, vec2 st);

}  // namespace tessera
