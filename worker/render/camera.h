#pragma once
// A pinhole camera. Pixel (i, j): i to the right, j down; a sample is a point
// (i + jx, j + jy) with the jitter uniform in the pixel (box filter).
#include "math.h"

namespace tessera {

struct Ray {
  vec3 origin;
  vec3 direction;  // unit length
};

// A camera's rays for one image size, with the per-image constants worked out
// once: the loop over pixels calls ray() for every sample.
struct ImagePlane {
  vec3 position, right, up, forward;
  float xScale, yScale;  // tan(yfov / 2) * aspect, tan(yfov / 2)
  float invWidth, invHeight;

  Ray ray(float x, float y) const {
    const float sx = (2.0f * x * invWidth - 1.0f) * xScale;
    const float sy = (1.0f - 2.0f * y * invHeight) * yScale;
    return Ray{position, glm::normalize(forward + sx * right + sy * up)};
  }
};

struct Camera {
  vec3 position{0.0f};
  vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};  // orthonormal; looks along forward
  float yfov = 0.8f;  // vertical field of view, radians

  // From a camera-to-world transform whose -Z is the view direction (glTF).
  static Camera fromMatrix(const mat4& cameraToWorld, float yfov);
  // At `position`, looking at `target`, with `up` as near vertical as it can be.
  static Camera lookAt(const vec3& position, const vec3& target, const vec3& up, float yfov);
  // Looks at the bounding sphere of [lo, hi] so that it fills the view, from
  // the +Z side, raised and turned 25 degrees towards +Y and +X.
  static Camera framing(const vec3& lo, const vec3& hi, float aspect);

  // Finite, within +-kMaxCoordinate, with an orthonormal basis: what a
  // degenerate node transform (a zero scale) or an overflow breaks.
  bool isUsable() const;

  ImagePlane imagePlane(int width, int height) const;
  Ray generateRay(float x, float y, int width, int height) const { return imagePlane(width, height).ray(x, y); }
};

}  // namespace tessera
