#pragma once
// Discrete distributions (seed DIGEST items 6 and 7).
//
// Distribution1D: a cdf P(i) with P(0) = 0 over n non-negative weights; a
// uniform u picks the largest i with P(i) <= u, and the same u, rescaled
// inside the chosen cell, is returned for reuse (inversion of the
// piecewise-constant density). The search starts from a guide table (Chen &
// Asau's cutpoint method: for each of n equal slices of [0,1), the cell its
// start falls in), so it takes a step or two instead of log2(n) cache misses,
// and finds exactly the cell a binary search would.
// Distribution2D: a row from the marginal distribution of row sums, then a
// column from that row's conditional distribution.
#include <cstddef>
#include <cstdint>
#include <vector>
#include "math.h"

namespace tessera {

class Distribution1D {
 public:
  Distribution1D() = default;
  // Weights must be finite and >= 0; the total may be 0 (then nothing can be sampled).
  explicit Distribution1D(std::vector<double> weights);

  size_t size() const { return pmf_.size(); }
  double total() const { return total_; }
  bool empty() const { return total_ <= 0.0; }

  // Picks an index; `remapped` receives u rescaled to [0,1) within the cell.
  size_t sample(float u, float* remapped = nullptr) const;
  // Probability of index i.
  float pmf(size_t i) const { return pmf_[i]; }

 private:
  size_t search(double u) const;

  std::vector<double> cdf_;  // size n+1, cdf_[0] = 0, cdf_[n] = 1
  std::vector<uint32_t> guide_;  // guide_[j]: largest i with cdf_[i] <= j / n
  std::vector<float> pmf_;
  double total_ = 0.0;
};

class Distribution2D {
 public:
  Distribution2D() = default;
  // weights[row * width + col]
  Distribution2D(const std::vector<double>& weights, size_t width, size_t height);

  size_t width() const { return width_; }
  size_t height() const { return height_; }
  bool empty() const { return marginal_.empty(); }

  struct Cell {
    size_t col, row;
    vec2 offset;  // position inside the cell, each in [0,1)
    float pmf;
  };
  Cell sample(vec2 u) const;
  float pmf(size_t col, size_t row) const;

 private:
  size_t width_ = 0, height_ = 0;
  Distribution1D marginal_;
  std::vector<Distribution1D> conditional_;
};

}  // namespace tessera
