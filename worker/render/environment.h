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
// MIS compensation (Karlik, Šik, Vévoda, Skřivan & Křivánek 2019, "MIS
// compensation: optimizing sampling techniques in multiple importance
// sampling"): a technique that MIS combines with BRDF sampling need not
// sample where BRDF sampling already does well. With the option on, a second
// table proportional to max(0, luminance - mean) x solid angle is built
// (mean = ∫ luminance dω / ∫ dω, both in the full table's measure), so that
// BRDF sampling covers the flat part of the sky and the table spends its
// samples on what stands above it (the sun). Its pdf is 0 wherever
// luminance <= mean: unbiased only next to a technique that covers those
// directions, so light sampling alone keeps the full table (EnvironmentTable).
// A probe with nothing above its mean (uniform) leaves the light technique
// nothing to do: its compensated table is empty (pdf 0 everywhere, never
// sampled), so that under MIS BRDF sampling alone lights the scene, as it
// does best (on a furnace sphere, with zero variance, and without the
// shadow rays).
// Memory: the texels (12 bytes each) and the sampling table (about 4.5 bytes
// a texel, distribution.h; twice that with compensation); a probe read from a
// file is decoded once, into the array the environment keeps.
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
  // Also build the MIS-compensated table (see above). Off: nothing is built
  // and the images are those of a renderer without the option. The render
  // core builds it only when asked; the CLI and the service ask by default
  // for strategy mis (it measured better on the probe scenes).
  bool misCompensation = false;
};

// Which sampling table a technique samples and asks the pdf of.
enum class EnvironmentTable : uint8_t {
  Full,         // luminance x solid angle: every lit direction has pdf > 0
  Compensated,  // max(0, luminance - mean) x solid angle where built, else Full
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
  // A direction drawn from `table`, with its pdf in that table (solid angle).
  std::optional<EnvironmentSample> sample(vec2 u, EnvironmentTable table = EnvironmentTable::Full) const;
  // The density of sample(·, table): the same table gives the same bits.
  float pdf(const vec3& worldDirection, EnvironmentTable table = EnvironmentTable::Full) const;
  // eval and pdf of one direction, mapped to the image once.
  struct Lookup {
    Color radiance;
    float pdf;
  };
  Lookup lookup(const vec3& worldDirection, EnvironmentTable table = EnvironmentTable::Full) const;

  // ∫ w dω of the table's weight w (luminance, or its excess over the mean),
  // the environment's share in light selection for that table.
  float integratedLuminance(EnvironmentTable table = EnvironmentTable::Full) const {
    return usesCompensated(table) ? compensatedIntegral_ : integratedLuminance_;
  }
  // Whether a compensated table was built (the option on, a probe not uniform).
  bool hasCompensatedTable() const { return compensatedIntegral_ > 0.0f; }
  // The option on and a uniform probe: the compensated table is empty.
  bool compensatedTableIsEmpty() const { return compensatedEmpty_; }
  // Whether requests for EnvironmentTable::Compensated get their own answer
  // (a table, or an empty one) rather than the full table's.
  bool isCompensated() const { return hasCompensatedTable() || compensatedEmpty_; }
  // The mean luminance the compensated table subtracts (0 when the option is off).
  double compensationMean() const { return compensationMean_; }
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
  // The solid angle the sampling tables give texel (x, y).
  double texelSolidAngle(int x, int y) const;
  bool usesCompensated(EnvironmentTable t) const { return t == EnvironmentTable::Compensated && isCompensated(); }
  const Distribution2D& table(EnvironmentTable t) const { return usesCompensated(t) ? compensated_ : distribution_; }
  void buildCompensatedTable(const std::vector<double>& rowSolidAngleSums);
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
  Distribution2D compensated_;  // empty unless EnvironmentOptions::misCompensation
  double compensationMean_ = 0.0;
  float compensatedIntegral_ = 0.0f;
  bool compensatedEmpty_ = false;
};

}  // namespace tessera
