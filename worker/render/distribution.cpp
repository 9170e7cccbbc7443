#include "distribution.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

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

constexpr size_t kCountedSearch = 8;

size_t Distribution1D::search(double u) const {
  // Largest i in [0, n] with cdf_[i] <= u (what upper_bound - 1 gives), from
  // the guide of u's slice; the backward step only matters where u * n
  // rounded up into the next slice.
  const size_t n = pmf_.size();
  // A few entries (a quad light, a handful of lamps): count the cdf values
  // at or below u without a branch that u decides; the same index.
  if (n <= kCountedSearch) {
    size_t i = 0;
    for (size_t j = 1; j <= n; ++j) i += cdf_[j] <= u ? 1 : 0;
    return i;
  }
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

size_t Distribution1D::memoryBytes() const {
  return cdf_.capacity() * sizeof(double) + guide_.capacity() * sizeof(uint32_t) + pmf_.capacity() * sizeof(float);
}

namespace {

// The smallest float >= x, and the largest float <= x (x in [0, 1]).
float roundUp(double x) {
  const float f = float(x);
  return double(f) < x ? std::nextafter(f, 2.0f) : f;
}
float roundDown(double x) {
  const float f = float(x);
  return double(f) > x ? std::nextafter(f, -1.0f) : f;
}

const std::vector<double>& checkSize(const std::vector<double>& weights, size_t width, size_t height) {
  if (weights.size() != width * height) throw std::invalid_argument("Distribution2D: size mismatch");
  return weights;
}

}  // namespace

Distribution2D::Distribution2D(const std::vector<double>& weights, size_t width, size_t height)
    : Distribution2D(width, height, [&w = checkSize(weights, width, height), width](size_t row, double* out) {
        std::copy(w.begin() + ptrdiff_t(row * width), w.begin() + ptrdiff_t((row + 1) * width), out);
      }) {}

Distribution2D::Distribution2D(size_t width, size_t height, const RowWeights& rowWeights)
    : width_(width), height_(height) {
  if (width > uint32_t(-1) - 1) throw std::invalid_argument("Distribution2D: rows too wide");
  if (width == 0 || height == 0) {
    marginal_ = Distribution1D(std::vector<double>(height, 0.0));
    return;
  }
  guideSlices_ = (width + kCellsPerGuide - 1) / kCellsPerGuide;
  cdf_.resize((width - 1) * height);
  split_.resize(height);
  guide_.resize((guideSlices_ + 1) * height);
  std::vector<double> rowSums(height, 0.0);
  // Rows are independent: each is built from its own weights alone, so the
  // table is the same whichever thread builds which row.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, height), [&](const tbb::blocked_range<size_t>& rows) {
    std::vector<double> w(width);
    for (size_t r = rows.begin(); r != rows.end(); ++r) {
      rowWeights(r, w.data());
      buildRow(r, w.data(), rowSums[r]);
    }
  });
  marginal_ = Distribution1D(std::move(rowSums));
}

void Distribution2D::buildRow(size_t row, const double* weights, double& rowSum) {
  const size_t n = width_;
  // The sums in Distribution1D's order, so that the double cdf rounded here
  // is the one it would hold.
  double total = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (!(weights[i] >= 0.0) || !std::isfinite(weights[i]))
      throw std::invalid_argument("Distribution2D: weights must be finite and non-negative");
    total += weights[i];
  }
  rowSum = total;
  float* stored = cdf_.data() + row * (n - 1);
  uint32_t split = uint32_t(n);
  if (total > 0.0) {
    double prefix = 0.0;
    for (size_t i = 1; i < n; ++i) {
      prefix += weights[i - 1];
      const double p = prefix / total;
      if (split == n && p > 0.5) split = uint32_t(i);
      stored[i - 1] = i < split ? roundUp(p) : roundDown(1.0 - p);  // 1 - p is exact for p >= 1/2
    }
  } else {
    std::fill(stored, stored + (n - 1), 0.0f);  // never picked: the marginal gives the row no mass
  }
  split_[row] = split;
  uint32_t* guide = guide_.data() + row * (guideSlices_ + 1);
  size_t i = 0;
  for (size_t j = 0; j <= guideSlices_; ++j) {
    const double start = double(j) / double(guideSlices_);
    while (i + 1 < n && cdf(row, i + 1) <= start) ++i;
    guide[j] = uint32_t(i);
  }
}

double Distribution2D::cdf(size_t row, size_t i) const {
  if (i == 0) return 0.0;
  if (i >= width_) return 1.0;
  const double g = cdf_[row * (width_ - 1) + i - 1];
  return i < split_[row] ? g : 1.0 - g;
}

size_t Distribution2D::searchRow(size_t row, double u) const {
  // Between the guides of u's slice, a binary search; the steps after it
  // only matter where u * slices rounded into the neighbouring slice. Every
  // index probed lies in [1, width - 1], where the cdf is stored.
  const float* stored = cdf_.data() + row * (width_ - 1);  // stored[i - 1] holds P'(i)
  const size_t split = split_[row];
  const auto at = [&](size_t i) { return i < split ? double(stored[i - 1]) : 1.0 - double(stored[i - 1]); };
  const uint32_t* guide = guide_.data() + row * (guideSlices_ + 1);
  const size_t j = std::min(size_t(u * double(guideSlices_)), guideSlices_ - 1);
  size_t lo = guide[j], hi = guide[j + 1];
  while (lo < hi) {
    const size_t mid = lo + (hi - lo + 1) / 2;
    if (at(mid) <= u) lo = mid;
    else hi = mid - 1;
  }
  while (lo > 0 && at(lo) > u) --lo;
  while (lo + 1 < width_ && at(lo + 1) <= u) ++lo;
  return lo;
}

Distribution2D::Cell Distribution2D::sample(vec2 u) const {
  Cell c;
  c.row = marginal_.sample(u.y, &c.offset.y);
  const double ux = u.x;
  c.col = searchRow(c.row, ux);
  const double lo = cdf(c.row, c.col), width = cdf(c.row, c.col + 1) - lo;
  const double r = width > 0.0 ? (ux - lo) / width : 0.0;
  c.offset.x = float(std::min(std::max(r, 0.0), double(kOneMinusEpsilon)));
  c.pmf = marginal_.pmf(c.row) * float(width);
  return c;
}

float Distribution2D::pmf(size_t col, size_t row) const { return marginal_.pmf(row) * conditionalPmf(row, col); }

size_t Distribution2D::memoryBytes() const {
  return marginal_.memoryBytes() + cdf_.capacity() * sizeof(float) + split_.capacity() * sizeof(uint32_t) +
         guide_.capacity() * sizeof(uint32_t);
}

}  // namespace tessera
