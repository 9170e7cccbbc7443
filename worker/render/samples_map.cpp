#include "samples_map.h"

#include <algorithm>
#include <cmath>

#include "image_write.h"

namespace tessera {

namespace {

// sRGB stops of a blue-green-yellow ramp, evenly spaced.
constexpr float kStops[5][3] = {
    {0.16f, 0.05f, 0.35f}, {0.18f, 0.35f, 0.60f}, {0.13f, 0.60f, 0.52f}, {0.50f, 0.80f, 0.25f}, {0.99f, 0.91f, 0.15f}};

}  // namespace

std::vector<float> samplesHeatMap(const Film& film, uint32_t cap) {
  const std::vector<uint32_t>& counts = film.counts();
  std::vector<float> rgb(counts.size() * 3, 0.0f);
  const double top = std::log2(double(std::max(cap, 2u)));
  for (size_t p = 0; p < counts.size(); ++p) {
    if (counts[p] == 0) continue;
    const double t = std::clamp(std::log2(double(counts[p])) / top, 0.0, 1.0) * 4.0;
    const int i = std::min(int(t), 3);
    const float f = float(t - i);
    for (int k = 0; k < 3; ++k) rgb[p * 3 + k] = srgbToLinear(kStops[i][k] + f * (kStops[i + 1][k] - kStops[i][k]));
  }
  return rgb;
}

}  // namespace tessera
