#include "distribution.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tessera {

Distribution1D::Distribution1D(std::vector<double> weights) {
  const size_t n = weights.size();
  cdf_.assign(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) {
    if (!(weights[i] >= 0.0) || !std::isfinite(weights[i]))
      throw std::invalid_argument("Distribution1D: weights must be finite and non-negative");
    cdf_[i + 1] = cdf_[i] + weights[i];
  }
  total_ = cdf_[n];
  pmf_.assign(n, 0.0f);
  if (total_ <= 0.0) return;
  for (size_t i = 0; i < n; ++i) {
    pmf_[i] = float(weights[i] / total_);
    cdf_[i + 1] /= total_;
  }
  cdf_[n] = 1.0;
  if (n > uint32_t(-1)) throw std::invalid_argument("Distribution1D: too many weights");
  guide_.resize(n);
  size_t i = 0;
  for (size_t j = 0; j < n; ++j) {
    const double start = double(j) / double(n);
    while (i < n && cdf_[i + 1] <= start) ++i;
    guide_[j] = uint32_t(i);
  }
}

size_t Distribution1D::search(double u) const {
  // Largest i in [0, n] with cdf_[i] <= u (what upper_bound - 1 gives), from
  // the guide of u's slice; the backward step only matters where u * n
  // rounded up into the next slice.
  const size_t n = pmf_.size();
  if (guide_.empty()) return size_t(std::max<std::ptrdiff_t>(0, (std::upper_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin()) - 1));
  size_t i = guide_[std::min(size_t(u * double(n)), n - 1)];
  while (i > 0 && cdf_[i] > u) --i;
  while (i < n && cdf_[i + 1] <= u) ++i;
  return i;
}

size_t Distribution1D::sample(float u, float* remapped) const {
  // Largest i with cdf_[i] <= u; zero-weight cells have cdf_[i] == cdf_[i+1]
  // and are skipped because the search goes past them.
  const double uu = u;
  size_t i = std::min(search(uu), pmf_.size() - 1);
  while (i > 0 && pmf_[i] == 0.0f) --i;  // only reached through rounding at u ~ 1
  if (remapped) {
    const double width = cdf_[i + 1] - cdf_[i];
    double r = width > 0.0 ? (uu - cdf_[i]) / width : 0.0;
    *remapped = float(std::min(std::max(r, 0.0), double(kOneMinusEpsilon)));
  }
  return i;
}

Distribution2D::Distribution2D(const std::vector<double>& weights, size_t width, size_t height)
    : width_(width), height_(height) {
  if (weights.size() != width * height) throw std::invalid_argument("Distribution2D: size mismatch");
  std::vector<double> rowSums(height, 0.0);
  conditional_.reserve(height);
  for (size_t r = 0; r < height; ++r) {
    std::vector<double> row(weights.begin() + r * width, weights.begin() + (r + 1) * width);
    for (double w : row) rowSums[r] += w;
    conditional_.emplace_back(std::move(row));
  }
  marginal_ = Distribution1D(std::move(rowSums));
}

Distribution2D::Cell Distribution2D::sample(vec2 u) const {
  Cell c;
  c.row = marginal_.sample(u.y, &c.offset.y);
  c.col = conditional_[c.row].sample(u.x, &c.offset.x);
  c.pmf = marginal_.pmf(c.row) * conditional_[c.row].pmf(c.col);
  return c;
}

float Distribution2D::pmf(size_t col, size_t row) const {
  return marginal_.pmf(row) * conditional_[row].pmf(col);
}

}  // namespace tessera
