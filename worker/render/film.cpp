#include "film.h"

#include <algorithm>
#include <stdexcept>

namespace tessera {

Film::Film(int width, int height, bool keepRenderedSums)
    : width_(width), height_(height), sum_(size_t(width) * height * 3, 0.0), sumSq_(sum_.size(), 0.0),
      counts_(size_t(width) * height, 0) {
  if (keepRenderedSums) renderedSum_.assign(sum_.size(), 0.0);
}

Film::Film(int width, int height, std::vector<double> sum, std::vector<double> sumSq, std::vector<uint32_t> counts,
           uint64_t nonFinite, std::vector<double> renderedSum)
    : width_(width), height_(height), sum_(std::move(sum)), sumSq_(std::move(sumSq)), counts_(std::move(counts)),
      renderedSum_(std::move(renderedSum)), nonFinite_(nonFinite) {
  const size_t pixels = size_t(width) * size_t(height);
  if (sum_.size() != 3 * pixels || sumSq_.size() != 3 * pixels || counts_.size() != pixels ||
      (!renderedSum_.empty() && renderedSum_.size() != 3 * pixels))
    throw std::invalid_argument("checkpoint does not match the film size");
}

std::vector<PassError> Film::add(const TileResult& t, const std::vector<CountedHalves>& counted) {
  const TileRect& r = t.rect;
  if (r.x0 < 0 || r.y0 < 0 || r.x1 > width_ || r.y1 > height_ || r.x0 >= r.x1 || r.y0 >= r.y1 ||
      t.sum.size() != r.pixelCount() * 3 || t.sumSquares.size() != t.sum.size() || t.samples.count() == 0)
    throw std::invalid_argument("tile does not fit the film");
  const size_t blocks = decisionBlockCount(r);
  if (!counted.empty() && counted.size() != blocks) throw std::invalid_argument("the tile's blocks do not match");
  bool every = true;
  for (const CountedHalves& c : counted) every = every && c.half[0] && c.half[1];
  if (!keepsRenderedSums() && !every) throw std::invalid_argument("a film without rendered sums counts every pixel");
  std::vector<PassError> errors(blocks);
  const double nA = t.samples.begin, nB = t.samples.count(), n = nA + nB;
  const double weight = nA * nB / (n * n);
  std::vector<double>& rendered = keepsRenderedSums() ? renderedSum_ : sum_;
  forEachDecisionBlock(r, [&](size_t index, const TileRect& block) {
    const CountedHalves halves = counted.empty() ? CountedHalves{} : counted[index];
    if (!halves.half[0] && !halves.half[1]) return;  // not rendered
    PassError& error = errors[index];
    for (int y = block.y0; y < block.y1; ++y)
      for (int x = block.x0; x < block.x1; ++x) {
        const int half = pixelHalf(x, y);
        const size_t src = (size_t(y - r.y0) * r.width() + (x - r.x0)) * 3;
        const size_t pixel = size_t(y) * width_ + x, dst = pixel * 3;
        if (nA > 0)
          for (int k = 0; k < 3; ++k) {
            const double before = rendered[dst + k], pass = t.sum[src + k];
            const double a = before / nA, b = pass / nB, mean = (before + pass) / n;
            error.sum[half] += (a - b) * (a - b) * weight / (mean * mean + 1e-2);
            error.terms[half] += 1;
          }
        if (keepsRenderedSums())
          for (int k = 0; k < 3; ++k) renderedSum_[dst + k] += t.sum[src + k];
        if (!halves.half[half]) continue;
        for (int k = 0; k < 3; ++k) {
          sum_[dst + k] += t.sum[src + k];
          sumSq_[dst + k] += t.sumSquares[src + k];
        }
        counts_[pixel] += t.samples.count();
      }
  });
  nonFinite_ += t.nonFinite;
  return errors;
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
