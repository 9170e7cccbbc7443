#include "film.h"

#include <algorithm>
#include <stdexcept>


namespace tessera {

Film::Film(int width, int height)
    : width_(width), height_(height), sum_(size_t(width) * height * 3, 0.0), sumSq_(sum_.size(), 0.0),
      counts_(size_t(width) * height, 0) {}

Film::Film(int width, int height, std::vector<double> sum, std::vector<double> sumSq, std::vector<uint32_t> counts,
           uint64_t nonFinite)
    : width_(width), height_(height), sum_(std::move(sum)), sumSq_(std::move(sumSq)), counts_(std::move(counts)),
      nonFinite_(nonFinite) {
  const size_t pixels = size_t(width) * size_t(height);
  if (sum_.size() != 3 * pixels || sumSq_.size() != 3 * pixels || counts_.size() != pixels)
    throw std::invalid_argument("checkpoint does not match the film size");
}

void Film::add(const TileResult& t) {
  const TileRect& r = t.rect;
  if (r.x0 < 0 || r.y0 < 0 || r.x1 > width_ || r.y1 > height_ || r.x0 >= r.x1 || r.y0 >= r.y1 ||
      t.sum.size() != r.pixelCount() * 3 || t.sumSquares.size() != t.sum.size())
    throw std::invalid_argument("tile does not fit the film");
  for (int y = r.y0; y < r.y1; ++y)
    for (int x = r.x0; x < r.x1; ++x) {
      const size_t src = (size_t(y - r.y0) * r.width() + (x - r.x0)) * 3;
      const size_t dst = (size_t(y) * width_ + x) * 3;
      for (int k = 0; k < 3; ++k) {
        sum_[dst + k] += t.sum[src + k];
        sumSq_[dst + k] += t.sumSquares[src + k];
      }
      counts_[size_t(y) * width_ + x] += t.samples.count();
    }
  nonFinite_ += t.nonFinite;
}

uint32_t Film::minSamples() const {
  return counts_.empty() ? 0 : *std::min_element(counts_.begin(), counts_.end());
}

std::vector<float> Film::mean() const {
  std::vector<float> m(sum_.size(), 0.0f);
  for (size_t p = 0; p < counts_.size(); ++p)
    if (counts_[p])
      for (int k = 0; k < 3; ++k) m[p * 3 + k] = float(sum_[p * 3 + k] / counts_[p]);
  return m;
}

std::vector<float> Film::varianceOfMean() const {
  std::vector<float> v(sum_.size(), 0.0f);
  for (size_t p = 0; p < counts_.size(); ++p) {
    const double n = counts_[p];
    if (n < 2) continue;
    for (int k = 0; k < 3; ++k) {
      const double mean = sum_[p * 3 + k] / n;
      const double var = std::max(0.0, (sumSq_[p * 3 + k] - n * mean * mean) / (n - 1.0));
      v[p * 3 + k] = float(var / n);
    }
  }
  return v;
}

double Film::estimatedRelativeError() const {
  const std::vector<float> m = mean(), v = varianceOfMean();
  double total = 0.0;
  for (size_t i = 0; i < m.size(); ++i) total += v[i] / (double(m[i]) * m[i] + 1e-2);
  return m.empty() ? 0.0 : total / double(m.size());
}

ExrLayers Film::toExr(bool withVariance) const {
  ExrLayers e;
  e.width = width_;
  e.height = height_;
  e.rgb = mean();
  if (withVariance) {
    e.variance = varianceOfMean();
    e.sampleCount.assign(counts_.begin(), counts_.end());
  }
  e.metadata["nonfinite_samples"] = std::to_string(nonFinite_);
  return e;
}

}  // namespace tessera
