#pragma once
// Image-based lighting (seed DIGEST items 12-13): a light probe in latlong or
// angular mapping, rotated about +Y and scaled. Radiance is piecewise constant
// per texel (nearest lookup). Importance sampling picks a texel from a 2D
// marginal/conditional table proportional to luminance x solid angle, then a
// direction inside the texel:
//   latlong: uniformly in solid angle inside the texel, pdf = P(texel) / Ω(texel),
//            so L / pdf is constant within a texel;
//   angular: uniformly in image space, pdf = P(texel) W H / (dω/ds dt), the
//            Jacobian of probe_mapping.h.
// Memory: the texels (12 bytes each) and the sampling table (about 4.5 bytes
// a texel, distribution.h); a probe read from a file is decoded once, into
// the array the environment keeps.
#include <optional>
#include <string>
#include "distribution.h"
#include "image_io.h"
#include "probe_mapping.h"

namespace tessera {

struct EnvironmentOptions {
  std::optional<ProbeMapping> mapping;  // default: by aspect ratio (2:1 latlong, 1:1 angular)
  float rotationDeg = 0.0f;             // about +Y
  float intensity = 1.0f;
};

struct EnvironmentSample {
  vec3 direction;  // world space, pointing away from the scene
  Color radiance;
  float pdf;  // solid angle
};

class Environment {
 public:
  // Throws InputError (naming `source`) for non-finite or negative texels, an
  // unknown mapping or a bad aspect ratio. The image's pixels become the
  // environment's texels (no copy when it has 3 channels); the const& form
  // copies them first.
  Environment(FloatImage&& image, const EnvironmentOptions& options, const std::string& source);
  Environment(const FloatImage& image, const EnvironmentOptions& options, const std::string& source)
      : Environment(FloatImage(image), options, source) {}
  static Environment load(const std::string& path, const EnvironmentOptions& options);
  // Uniform radiance in every direction (furnace tests).
  static Environment constant(Color radiance);

  Color eval(const vec3& worldDirection) const;
  std::optional<EnvironmentSample> sample(vec2 u) const;
  float pdf(const vec3& worldDirection) const;
  // eval and pdf of one direction, mapped to the image once.
  struct Lookup {
    Color radiance;
    float pdf;
  };
  Lookup lookup(const vec3& worldDirection) const;

  // ∫ luminance(L) dω, the environment's share in light selection.
  float integratedLuminance() const { return integratedLuminance_; }
  ProbeMapping mapping() const { return mapping_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // Heap bytes held: texels, sampling table and row tables (capacities).
  size_t memoryBytes() const;

 private:
  Color texel(int x, int y) const {
    const float* t = &texels_[(size_t(y) * width_ + x) * 3];
    return Color(t[0], t[1], t[2]);
  }
  void texelOf(vec2 st, int& x, int& y) const;
  float latlongTexelSolidAngle(int row) const;
  vec3 toProbe(const vec3& world) const;
  vec3 toWorld(const vec3& probe) const;

  int width_ = 0, height_ = 0;
  ProbeMapping mapping_ = ProbeMapping::LatLong;
  std::vector<float> texels_;  // RGB, row-major, already scaled by intensity
  float cosRot_ = 1.0f, sinRot_ = 0.0f;
  Distribution2D distribution_;
  std::vector<double> rowCos_;          // latlong: cos(theta) at the row boundaries, height + 1
  std::vector<float> rowSolidAngle_;    // latlong: solid angle of one texel of each row
  float integratedLuminance_ = 0.0f;
};

}  // namespace tessera
