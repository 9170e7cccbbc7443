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
}

size_t Distribution1D::sample(float u, float* remapped) const {
  // Largest i with cdf_[i] <= u; zero-weight cells have cdf_[i] == cdf_[i+1]
  // and are skipped because upper_bound lands past them.
  const double uu = u;
  auto it = std::upper_bound(cdf_.begin(), cdf_.end(), uu);
  size_t i = size_t(std::max<std::ptrdiff_t>(0, (it - cdf_.begin()) - 1));
  i = std::min(i, pmf_.size() - 1);
  while (i > 0 && pmf_[i] == 0.0f) --i;  // only reached through rounding at u ~ 1
  if (remapped) {
    const double width = cdf_[i + 1] - cdf_[i];
    double r = width > 0.0 ? (uu - cdf_[i]) / width : 0.0;
    *remapped = float(std::min(std::max(r, 0.0), double(0x1.fffffep-1f)));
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
