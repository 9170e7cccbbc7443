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
// column from that row's conditional distribution. The conditional tables
// hold one float a cell (a light probe has millions), and the density they
// report is that of the table as stored (see below).
#include <cstddef>
#include <cstdint>
#include <functional>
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
  // Heap bytes held (capacities of the tables).
  size_t memoryBytes() const;

 private:
  size_t search(double u) const;

  std::vector<double> cdf_;  // size n+1, cdf_[0] = 0, cdf_[n] = 1
  std::vector<uint32_t> guide_;  // guide_[j]: largest i with cdf_[i] <= j / n
  std::vector<float> pmf_;
  double total_ = 0.0;
};

// The conditional cdf of a row is stored as floats, each rounded to a value
// no float u can tell from the double cdf P it comes from: up to 1/2, P(i)
// rounded up; above 1/2, 1 - P(i) rounded down. For every float u,
// "P'(i) <= u" then holds exactly when "P(i) <= u" does (P' is the smallest
// stored value >= P, and u is one), so the cell picked is the one a double
// cdf picks, bit for bit. Near either end of a row the table keeps float's
// relative precision: a cell's P' is off by less than 2^-23 of its distance to
// the nearer end, so the sky beside a sun keeps its digits on either side.
// The pmf is the stored cdf's step, P'(i+1) - P'(i): exactly the density of
// what sample() does for a uniform u; a cell too small to move the stored
// cdf has pmf 0 and is never picked. A guide table with one entry per
// kCellsPerGuide cells bounds a binary search to a few cells.
class Distribution2D {
 public:
  static constexpr size_t kCellsPerGuide = 8;

  Distribution2D() = default;
  // weights[row * width + col]
  Distribution2D(const std::vector<double>& weights, size_t width, size_t height);
  // rowWeights(row, out) writes the `width` weights of one row to out. It is
  // called once per row, for several rows at once on TBB's threads (so it
  // must be safe to call concurrently); the table does not depend on how
  // many threads build it.
  using RowWeights = std::function<void(size_t row, double* out)>;
  Distribution2D(size_t width, size_t height, const RowWeights& rowWeights);

  size_t width() const { return width_; }
  size_t height() const { return height_; }
  bool empty() const { return marginal_.empty(); }
  // Sum of all weights (of the row sums, in row order).
  double total() const { return marginal_.total(); }

  struct Cell {
    size_t col, row;
    vec2 offset;  // position inside the cell, each in [0,1)
    float pmf;
  };
  Cell sample(vec2 u) const;
  float pmf(size_t col, size_t row) const;
  // Heap bytes held: about 4 + 4 / kCellsPerGuide a cell, and the marginal.
  size_t memoryBytes() const;

 private:
  // Row `row`'s stored cdf P'(i), i in [0, width].
  double cdf(size_t row, size_t i) const;
  // Largest col with P'(col) <= u (and col < width).
  size_t searchRow(size_t row, double u) const;
  float conditionalPmf(size_t row, size_t col) const { return float(cdf(row, col + 1) - cdf(row, col)); }
  void buildRow(size_t row, const double* weights, double& rowSum);

  size_t width_ = 0, height_ = 0;
  size_t guideSlices_ = 0;  // per row
  Distribution1D marginal_;
  std::vector<float> cdf_;        // per row, width - 1 interior values (P(0) = 0 and P(width) = 1 are implicit)
  std::vector<uint32_t> split_;   // per row, the first i whose value is stored as 1 - P(i)
  std::vector<uint32_t> guide_;   // per row, guideSlices_ + 1: largest i with P'(i) <= j / guideSlices_
};

}  // namespace tessera
