#include "environment.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "errors.h"
#include "lane_transcendentals.h"

namespace tessera {

namespace {

ProbeMapping chooseMapping(const EnvironmentOptions& options, int width, int height, const std::string& source) {
  if (options.mapping) {
    if (*options.mapping == ProbeMapping::LatLong && !probeMappingFits(ProbeMapping::LatLong, width, height))
      throw InputError(source, "latlong probe must be 2:1 (got " + std::to_string(width) + "x" +
                                   std::to_string(height) + ")");
    if (*options.mapping == ProbeMapping::Angular && !probeMappingFits(ProbeMapping::Angular, width, height))
      throw InputError(source, "angular probe must be square (got " + std::to_string(width) + "x" +
                                   std::to_string(height) + ")");
    return *options.mapping;
  }
  if (width == 2 * height) return ProbeMapping::LatLong;
  if (width == height && width > 1) return ProbeMapping::Angular;
  if (width == 1 && height == 1) return ProbeMapping::LatLong;
  throw InputError(source, "cannot infer the probe mapping from a " + std::to_string(width) + "x" +
                               std::to_string(height) + " image: a probe must be 2:1 (latlong) or square (angular)");
}

}  // namespace

Environment::Environment(FloatImage&& image, const EnvironmentOptions& options, const std::string& source)
    : width_(image.width), height_(image.height) {
  if (width_ <= 0 || height_ <= 0) throw InputError(source, "probe has no pixels");
  if (image.channels <= 0 || image.pixels.size() != size_t(width_) * height_ * size_t(image.channels))
    throw InputError(source, "probe's pixels do not match its size");
  if (!std::isfinite(options.intensity) || options.intensity < 0.0f)
    throw InputError(source, "probe intensity must be finite and >= 0");
  if (!std::isfinite(options.rotationDeg)) throw InputError(source, "probe rotation must be finite");
  mapping_ = chooseMapping(options, width_, height_, source);
  // Reduced first: a huge (finite) angle times pi would overflow. For
  // |angle| < 360 the reduction is exact, so the usual bits are unchanged.
  const float rot = float(std::fmod(double(options.rotationDeg), 360.0)) * kPi / 180.0f;
  cosRot_ = std::cos(rot);
  sinRot_ = std::sin(rot);

  // The decoded pixels become the texels: a probe of millions of texels is
  // held once, not once as read and again as kept.
  const size_t count = size_t(width_) * height_;
  if (image.channels == 3) {
    texels_ = std::move(image.pixels);
  } else {
    texels_.resize(count * 3);
    for (size_t i = 0; i < count; ++i)
      for (int k = 0; k < 3; ++k) texels_[i * 3 + k] = image.pixels[i * image.channels + (image.channels >= 3 ? k : 0)];
    image.pixels = std::vector<float>();
  }
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x)
      for (int k = 0; k < 3; ++k) {
        float& c = texels_[(size_t(y) * width_ + x) * 3 + k];
        const float v = c;
        if (!std::isfinite(v) || v < 0.0f) {
          std::ostringstream msg;
          msg << "probe texel (" << x << ", " << y << ") channel " << k << " is " << v
              << ": radiance must be finite and non-negative";
          throw InputError(source, msg.str());
        }
        c = v * options.intensity;
        if (!std::isfinite(c)) {
          std::ostringstream msg;
          msg << "probe texel (" << x << ", " << y << ") times the intensity " << options.intensity
              << " overflows single precision";
          throw InputError(source, msg.str());
        }
      }

  if (mapping_ == ProbeMapping::LatLong) {
    rowCos_.resize(size_t(height_) + 1);
    for (int y = 0; y <= height_; ++y) rowCos_[size_t(y)] = std::cos(kPi * double(y) / height_);
    rowSolidAngle_.resize(size_t(height_));
    for (int y = 0; y < height_; ++y)
      rowSolidAngle_[size_t(y)] = float(2.0 * kPi / width_ * (rowCos_[size_t(y)] - rowCos_[size_t(y) + 1]));
  }

  // Sampling table: luminance x the texel's solid angle, built row by row
  // (in parallel) so that no weight array of the whole image is ever held.
  // With compensation, each row also leaves its solid angle (rows are
  // written by one call each, so the slots need no lock).
  std::vector<double> rowSolidAngleSums(options.misCompensation ? size_t(height_) : 0);
  distribution_ = Distribution2D(size_t(width_), size_t(height_), [&](size_t row, double* weights) {
    const int y = int(row);
    double solidAngleSum = 0.0;
    for (int x = 0; x < width_; ++x) {
      const double solidAngle = texelSolidAngle(x, y);
      weights[x] = double(luminance(texel(x, y))) * solidAngle;
      solidAngleSum += solidAngle;
    }
    if (!rowSolidAngleSums.empty()) rowSolidAngleSums[row] = solidAngleSum;
  });
  const double total = distribution_.total();
  // A path's estimate is of the order of this integral: past 1e32, light
  // sampling's radiance / pdf (and the pixel sums) would overflow floats.
  constexpr double kMaxIntegratedLuminance = 1e32;
  if (total > kMaxIntegratedLuminance) {
    std::ostringstream msg;
    msg << "the probe's luminance integrates to " << total
        << " over the sphere, too bright to render in single precision (at most 1e32; scale it down)";
    throw InputError(source, msg.str());
  }
  integratedLuminance_ = float(total);
  if (options.misCompensation && total > 0.0) buildCompensatedTable(rowSolidAngleSums);
}

void Environment::buildCompensatedTable(const std::vector<double>& rowSolidAngleSums) {
  // The mean over solid angle in the full table's own measure.
  double solidAngle = 0.0;
  for (double s : rowSolidAngleSums) solidAngle += s;  // in row order: the same bits on any thread count
  if (!(solidAngle > 0.0)) return;
  const double mean = distribution_.total() / solidAngle;
  compensationMean_ = mean;
  Distribution2D table(size_t(width_), size_t(height_), [&](size_t row, double* weights) {
    const int y = int(row);
    for (int x = 0; x < width_; ++x)
      weights[x] = std::max(0.0, double(luminance(texel(x, y))) - mean) * texelSolidAngle(x, y);
  });
  // Nothing above the mean (a uniform probe): an empty table, which light
  // sampling never draws from. A uniform probe's mean is its luminance only
  // up to the rounding of the sums, so an excess of that order (relative
  // 1e-16, here anything below 1e-6 of the whole) counts as nothing: a
  // table of rounding noise would steer MIS by noise.
  constexpr double kNegligibleExcess = 1e-6;
  if (!(table.total() > kNegligibleExcess * distribution_.total()) || !(float(table.total()) > 0.0f)) {
    compensatedEmpty_ = true;
    return;
  }
  compensated_ = std::move(table);
  compensatedIntegral_ = float(compensated_.total());
}

size_t Environment::memoryBytes() const {
  return texels_.capacity() * sizeof(float) + distribution_.memoryBytes() + compensated_.memoryBytes() +
         rowCos_.capacity() * sizeof(double) + rowSolidAngle_.capacity() * sizeof(float);
}

Environment Environment::load(const std::string& path, const EnvironmentOptions& options) {
  return Environment(readImageFile(path), options, path);
}

Environment Environment::constant(Color radiance) {
  FloatImage img;
  img.width = img.height = 1;
  img.channels = 3;
  img.pixels = {radiance.r, radiance.g, radiance.b};
  EnvironmentOptions options;
  options.mapping = ProbeMapping::LatLong;
  return Environment(img, options, "constant environment");
}

float Environment::latlongTexelSolidAngle(int row) const { return rowSolidAngle_[size_t(row)]; }

double Environment::texelSolidAngle(int x, int y) const {
  // Latlong: every texel of a row has the same solid angle.
  if (mapping_ == ProbeMapping::LatLong) return latlongTexelSolidAngle(y);
  // Angular: integrate the Jacobian over the part of the texel inside the disk.
  constexpr int kSub = 4;
  double sum = 0.0;
  for (int j = 0; j < kSub; ++j)
    for (int i = 0; i < kSub; ++i)
      sum += imageJacobian(mapping_, vec2((x + (i + 0.5f) / kSub) / width_, (y + (j + 0.5f) / kSub) / height_));
  return sum / (kSub * kSub) / (double(width_) * height_);
}

vec3 Environment::toProbe(const vec3& w) const {
  // Inverse of the rotation by +angle about +Y.
  return vec3(cosRot_ * w.x - sinRot_ * w.z, w.y, sinRot_ * w.x + cosRot_ * w.z);
}

vec3 Environment::toWorld(const vec3& p) const {
  return vec3(cosRot_ * p.x + sinRot_ * p.z, p.y, -sinRot_ * p.x + cosRot_ * p.z);
}

void Environment::texelOf(vec2 st, int& x, int& y) const {
  x = std::clamp(int(std::floor(st.x * width_)), 0, width_ - 1);
  y = std::clamp(int(std::floor(st.y * height_)), 0, height_ - 1);
}

Color Environment::eval(const vec3& worldDirection) const { return lookup(worldDirection).radiance; }

float Environment::pdf(const vec3& worldDirection, EnvironmentTable t) const { return lookup(worldDirection, t).pdf; }

Environment::Lookup Environment::lookup(const vec3& worldDirection, EnvironmentTable t) const {
  const vec2 st = directionToImage(mapping_, toProbe(worldDirection));
  int x, y;
  texelOf(st, x, y);
  const float pmf = integratedLuminance(t) > 0.0f ? table(t).pmf(size_t(x), size_t(y)) : 0.0f;
  if (mapping_ == ProbeMapping::LatLong)
    return Lookup{texel(x, y), pmf > 0.0f ? pmf / latlongTexelSolidAngle(y) : 0.0f};
  const float j = imageJacobian(mapping_, st);
  if (j <= 0.0f) return Lookup{Color(0.0f), 0.0f};  // outside the disk
  return Lookup{texel(x, y), pmf > 0.0f ? pmf * float(width_) * float(height_) / j : 0.0f};
}

std::optional<EnvironmentSample> Environment::sample(vec2 u, EnvironmentTable t) const {
  if (!(integratedLuminance(t) > 0.0f)) return std::nullopt;
  const Distribution2D::Cell cell = table(t).sample(u);
  if (cell.pmf <= 0.0f) return std::nullopt;
  vec3 local;
  float pdf;
  if (mapping_ == ProbeMapping::LatLong) {
    // Uniform in solid angle inside the texel: phi linear, cos(theta) linear.
    const double cos0 = rowCos_[cell.row], cos1 = rowCos_[cell.row + 1];
    const double cosTheta = cos0 + (cos1 - cos0) * cell.offset.y;
    const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
    // cos(theta) needs double near the poles; phi does not (float resolves a
    // texel of a 2^20-wide probe).
    const LaneSinCos<float> phi = laneSinCos2Pi((float(cell.col) + cell.offset.x) / float(width_) - 0.5f);
    local = vec3(float(sinTheta) * phi.sin, float(cosTheta), -float(sinTheta) * phi.cos);
    pdf = cell.pmf / latlongTexelSolidAngle(int(cell.row));
  } else {
    const vec2 st((cell.col + cell.offset.x) / width_, (cell.row + cell.offset.y) / height_);
    const std::optional<vec3> d = imageToDirection(mapping_, st);
    if (!d) return std::nullopt;  // the texel's corner outside the disk: a wasted sample
    local = *d;
    pdf = cell.pmf * float(width_) * float(height_) / imageJacobian(mapping_, st);
  }
  if (!(pdf > 0.0f) || !std::isfinite(pdf)) return std::nullopt;
  return EnvironmentSample{toWorld(local), texel(int(cell.col), int(cell.row)), pdf};
}

}  // namespace tessera
