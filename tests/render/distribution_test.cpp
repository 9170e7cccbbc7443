// Discrete distributions (seed DIGEST items 6 and 7): Distribution1D picks
// cells in proportion to their weights by inversion of the cdf and hands back
// u rescaled inside the cell; Distribution2D picks a row from the marginal,
// then a column from that row. Chi-square tests with 1e6 samples each.
#include "render/distribution.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "stats/statistics.h"

namespace tessera {
namespace {

constexpr int kSamples = 1000000;
// Chi-square runs in this file: 1D weights, 1D high dynamic range, 1D joint
// (cell, remapped u), 1D single cell, 2D joint (cell, offset).
constexpr int kChi2Runs = 5;
const double kAlpha = stats::sidakAlpha(0.01, kChi2Runs);

constexpr float kLargestBelowOne = 1.0f - 0x1p-24f;

double sum(const std::vector<double>& w) { return std::accumulate(w.begin(), w.end(), 0.0); }

// Zero weights at both ends and in the middle.
const std::vector<double> kWeights = {0, 2, 0, 0, 5, 1, 0.25, 0, 9, 3, 0};

TEST(Distribution1D, SamplesFollowTheWeightsAndNeverPickZeroWeightCells) {
  const Distribution1D d(kWeights);
  ASSERT_EQ(d.size(), kWeights.size());
  stats::Rng rng(0xd157);
  std::vector<double> observed(kWeights.size(), 0.0), expected(kWeights.size());
  for (int i = 0; i < kSamples; ++i) {
    const size_t k = d.sample(rng.uniform());
    ASSERT_LT(k, kWeights.size());
    observed[k] += 1.0;
  }
  for (size_t k = 0; k < kWeights.size(); ++k) {
    expected[k] = kSamples * kWeights[k] / sum(kWeights);
    if (kWeights[k] == 0.0) {
      EXPECT_EQ(observed[k], 0.0) << "zero-weight cell " << k << " was sampled";
    }
  }
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(Distribution1D, SamplesFollowHighDynamicRangeWeights) {
  // 200 cells over eight decades; the smallest ones are pooled by the test.
  std::vector<double> w(200);
  for (size_t i = 0; i < w.size(); ++i) w[i] = std::pow(10.0, -4.0 + 8.0 * double((i * 37) % 200) / 199.0);
  const Distribution1D d(w);
  stats::Rng rng(0xd158);
  std::vector<double> observed(w.size(), 0.0), expected(w.size());
  for (int i = 0; i < kSamples; ++i) observed[d.sample(rng.uniform())] += 1.0;
  for (size_t k = 0; k < w.size(); ++k) expected[k] = kSamples * w[k] / sum(w);
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(Distribution1D, RemappedUIsUniformWithinTheChosenCell) {
  // Joint histogram of (cell, remapped u in 10 bins): each pair expects
  // n pmf(cell) / 10 if the remapped u is uniform and independent of the cell.
  constexpr int kBins = 10;
  const Distribution1D d(kWeights);
  stats::Rng rng(0xd159);
  std::vector<double> observed(kWeights.size() * kBins, 0.0), expected(kWeights.size() * kBins);
  for (int i = 0; i < kSamples; ++i) {
    float remapped = -1.0f;
    const size_t k = d.sample(rng.uniform(), &remapped);
    ASSERT_GE(remapped, 0.0f);
    ASSERT_LT(remapped, 1.0f);
    observed[k * kBins + std::min(kBins - 1, int(remapped * kBins))] += 1.0;
  }
  for (size_t k = 0; k < kWeights.size(); ++k)
    for (int b = 0; b < kBins; ++b) expected[k * kBins + b] = kSamples * kWeights[k] / sum(kWeights) / kBins;
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(Distribution1D, RemappedUIsTheInverseCdfWithinTheCell) {
  // u in cell k maps to (u - P(k)) / p(k): affine and continuous inside a cell.
  const Distribution1D d({1.0, 3.0});  // P = 0, 0.25, 1
  float r = 0.0f;
  EXPECT_EQ(d.sample(0.125f, &r), 0u);
  EXPECT_NEAR(r, 0.5f, 1e-6f);
  EXPECT_EQ(d.sample(0.625f, &r), 1u);
  EXPECT_NEAR(r, 0.5f, 1e-6f);
  EXPECT_EQ(d.sample(0.25f, &r), 1u);  // P(i) <= u < P(i+1)
  EXPECT_NEAR(r, 0.0f, 1e-6f);
}

TEST(Distribution1D, PmfIsWeightOverTotalAndSumsToOne) {
  const Distribution1D d(kWeights);
  EXPECT_DOUBLE_EQ(d.total(), sum(kWeights));
  EXPECT_FALSE(d.empty());
  double s = 0.0;
  for (size_t k = 0; k < d.size(); ++k) {
    EXPECT_NEAR(d.pmf(k), kWeights[k] / sum(kWeights), 1e-7) << k;
    if (kWeights[k] == 0.0) {
      EXPECT_EQ(d.pmf(k), 0.0f);
    }
    s += d.pmf(k);
  }
  // Each pmf is rounded to float: the sum is 1 within n half-ulps.
  EXPECT_NEAR(s, 1.0, double(d.size()) * 0x1p-24);
}

TEST(Distribution1D, ExtremeUPicksTheFirstAndLastNonZeroCells) {
  const Distribution1D d(kWeights);
  EXPECT_EQ(d.sample(0.0f), 1u);
  EXPECT_EQ(d.sample(kLargestBelowOne), 9u);
  float r = -1.0f;
  d.sample(kLargestBelowOne, &r);
  EXPECT_LT(r, 1.0f);
  EXPECT_GE(r, 0.0f);
  // A tiny weight next to huge ones is still reachable and never overshot.
  const Distribution1D tiny({1e-30, 1.0, 0.0});
  for (float u : {0.0f, 0.5f, kLargestBelowOne}) EXPECT_NE(tiny.sample(u), 2u);
}

TEST(Distribution1D, SingleCellAlwaysPicksItAndRemapsUToItself) {
  const Distribution1D d({3.5});
  EXPECT_EQ(d.size(), 1u);
  EXPECT_FLOAT_EQ(d.pmf(0), 1.0f);
  stats::Rng rng(0xd15a);
  constexpr int kBins = 20;
  std::vector<double> observed(kBins, 0.0), expected(kBins, double(kSamples) / kBins);
  for (int i = 0; i < kSamples; ++i) {
    const float u = rng.uniform();
    float r = -1.0f;
    ASSERT_EQ(d.sample(u, &r), 0u);
    ASSERT_NEAR(r, u, 1e-7f);
    observed[std::min(kBins - 1, int(r * kBins))] += 1.0;
  }
  const auto res = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(res.passed) << res.report;
}

TEST(Distribution1D, AllZeroWeightsMakeAnEmptyDistribution) {
  const Distribution1D d({0.0, 0.0, 0.0});
  EXPECT_TRUE(d.empty());
  EXPECT_EQ(d.total(), 0.0);
  EXPECT_EQ(d.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(d.pmf(k), 0.0f);
  EXPECT_TRUE(Distribution1D().empty());
  EXPECT_TRUE(Distribution1D(std::vector<double>{}).empty());
}

// The guide table only shortens the search: every u must land in the cell a
// binary search over the same cdf picks, on weights with runs of zeros,
// tiny and huge cells, and at u on and next to every cell boundary.
TEST(Distribution1D, GuidedSearchPicksTheSameCellAsABinarySearch) {
  std::vector<std::vector<double>> cases;
  cases.push_back({1.0, 0.0, 0.0, 3.0, 0.0});
  cases.push_back({0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 1e-12, 0.0});
  std::vector<double> hdr;
  for (int i = 0; i < 1000; ++i) hdr.push_back(i % 7 == 0 ? 0.0 : std::pow(10.0, double((i * 37) % 17) - 8.0));
  cases.push_back(hdr);
  cases.push_back(std::vector<double>(4096, 1.0));
  std::vector<double> spike(513, 1e-9);
  spike[200] = 1e6;
  cases.push_back(spike);
  for (const auto& w : cases) {
    const Distribution1D d(w);
    // The same cdf the class builds, searched with upper_bound.
    std::vector<double> cdf(w.size() + 1, 0.0);
    for (size_t i = 0; i < w.size(); ++i) cdf[i + 1] = cdf[i] + w[i];
    const double total = cdf.back();
    for (size_t i = 1; i < cdf.size(); ++i) cdf[i] /= total;
    cdf.back() = 1.0;
    auto reference = [&](float u) {
      size_t i = size_t(std::max<std::ptrdiff_t>(0, (std::upper_bound(cdf.begin(), cdf.end(), double(u)) - cdf.begin()) - 1));
      i = std::min(i, w.size() - 1);
      while (i > 0 && w[i] == 0.0) --i;
      return i;
    };
    std::vector<float> us;
    for (int k = 0; k < 20000; ++k) us.push_back(float(k) / 20000.0f);
    for (double c : cdf) {
      const float f = float(c);
      for (float u : {std::nextafter(f, 0.0f), f, std::nextafter(f, 1.0f)})
        if (u >= 0.0f && u < 1.0f) us.push_back(u);
    }
    us.push_back(std::nextafter(1.0f, 0.0f));
    size_t checked = 0;
    for (float u : us) {
      const size_t expected = reference(u);
      ASSERT_EQ(d.sample(u), expected) << "u = " << u << " over " << w.size() << " cells";
      ++checked;
    }
    EXPECT_GT(checked, 20000u);
  }
}

TEST(Distribution1D, RejectsNegativeOrNonFiniteWeights) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Distribution1D({1.0, -0.5, 2.0}), std::exception);
  EXPECT_THROW(Distribution1D({1.0, std::nan(""), 2.0}), std::exception);
  EXPECT_THROW(Distribution1D({1.0, inf}), std::exception);
  EXPECT_THROW(Distribution1D({-inf, 1.0}), std::exception);
  EXPECT_THROW(Distribution1D({-1e-300}), std::exception);
  EXPECT_NO_THROW(Distribution1D({0.0, 1e-300, 1e300}));
}

// 7 columns x 5 rows; row 2 and column 4 are all zero, as are a few cells.
std::vector<double> weights2D() {
  std::vector<double> w(35);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 7; ++c) w[size_t(r) * 7 + c] = (r == 2 || c == 4 || (r + c) % 5 == 0) ? 0.0 : 1.0 + (r * 7 + c) % 6;
  w[size_t(4) * 7 + 6] = 40.0;  // one bright cell
  return w;
}

TEST(Distribution2D, SamplesFollowTheWeightsWithOffsetsUniformInsideCells) {
  // Joint histogram of (cell, offset quadrant): n w / total / 4 each.
  const std::vector<double> w = weights2D();
  const Distribution2D d(w, 7, 5);
  ASSERT_FALSE(d.empty());
  stats::Rng rng(0xd2d0);
  std::vector<double> observed(w.size() * 4, 0.0), expected(w.size() * 4);
  for (int i = 0; i < kSamples; ++i) {
    const Distribution2D::Cell c = d.sample(rng.uniform2());
    ASSERT_LT(c.col, 7u);
    ASSERT_LT(c.row, 5u);
    ASSERT_GE(c.offset.x, 0.0f);
    ASSERT_LT(c.offset.x, 1.0f);
    ASSERT_GE(c.offset.y, 0.0f);
    ASSERT_LT(c.offset.y, 1.0f);
    ASSERT_GT(w[c.row * 7 + c.col], 0.0) << "zero-weight cell (" << c.col << ", " << c.row << ") sampled";
    const int q = (c.offset.x < 0.5f ? 0 : 1) + (c.offset.y < 0.5f ? 0 : 2);
    observed[(c.row * 7 + c.col) * 4 + size_t(q)] += 1.0;
  }
  for (size_t k = 0; k < w.size(); ++k)
    for (int q = 0; q < 4; ++q) expected[k * 4 + size_t(q)] = kSamples * w[k] / sum(w) / 4.0;
  const auto r = stats::chi2Test(observed, expected, kAlpha);
  EXPECT_TRUE(r.passed) << r.report;
}

TEST(Distribution2D, CellPmfIsWeightOverTotal) {
  const std::vector<double> w = weights2D();
  const Distribution2D d(w, 7, 5);
  EXPECT_EQ(d.width(), 7u);
  EXPECT_EQ(d.height(), 5u);
  double s = 0.0;
  for (size_t r = 0; r < 5; ++r)
    for (size_t c = 0; c < 7; ++c) {
      EXPECT_NEAR(d.pmf(c, r), w[r * 7 + c] / sum(w), 1e-7);
      s += d.pmf(c, r);
    }
  EXPECT_NEAR(s, 1.0, 35 * 2 * 0x1p-24);
  stats::Rng rng(0xd2d1);
  for (int i = 0; i < 1000; ++i) {
    const Distribution2D::Cell c = d.sample(rng.uniform2());
    EXPECT_FLOAT_EQ(c.pmf, d.pmf(c.col, c.row));
  }
}

TEST(Distribution2D, SingleCellAlwaysPicksItAndPassesUThrough) {
  const Distribution2D d({2.0}, 1, 1);
  stats::Rng rng(0xd2d2);
  for (int i = 0; i < 1000; ++i) {
    const vec2 u = rng.uniform2();
    const Distribution2D::Cell c = d.sample(u);
    EXPECT_EQ(c.col, 0u);
    EXPECT_EQ(c.row, 0u);
    EXPECT_FLOAT_EQ(c.pmf, 1.0f);
    EXPECT_NEAR(c.offset.x, u.x, 1e-7f);
    EXPECT_NEAR(c.offset.y, u.y, 1e-7f);
  }
}

TEST(Distribution2D, AllZeroWeightsMakeAnEmptyDistribution) {
  EXPECT_TRUE(Distribution2D(std::vector<double>(12, 0.0), 4, 3).empty());
  EXPECT_TRUE(Distribution2D().empty());
}

TEST(Distribution2D, RejectsASizeMismatchAndInvalidWeights) {
  EXPECT_THROW(Distribution2D(std::vector<double>(11, 1.0), 4, 3), std::exception);
  std::vector<double> w(12, 1.0);
  w[5] = -1.0;
  EXPECT_THROW(Distribution2D(w, 4, 3), std::exception);
  w[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Distribution2D(w, 4, 3), std::exception);
}

// Rows a light probe has: a sun of one cell amid a dim sky (in the middle
// and at either end), a uniform row, zeros and tiny weights.
std::vector<std::vector<double>> probeLikeRows(size_t n) {
  std::vector<std::vector<double>> rows;
  for (size_t sunAt : {n / 2, size_t(0), n - 1}) {
    std::vector<double> sky(n);
    for (size_t i = 0; i < n; ++i) sky[i] = 0.2 + 0.8 * double((i * 2654435761u) % 1000u) / 1000.0;
    sky[sunAt] = 1e7;
    rows.push_back(sky);
  }
  rows.push_back(std::vector<double>(n, 1.0));
  std::vector<double> sparse(n, 0.0);
  for (size_t i = 0; i < n; i += 5) sparse[i] = i % 3 == 0 ? 1e-12 : 3.0;
  rows.push_back(sparse);
  return rows;
}

// The table that Distribution1D would build: a double cdf, searched by
// upper_bound. The conditional rows of Distribution2D are stored as floats
// rounded so that every float u picks the same cell as this.
struct DoubleCdf {
  std::vector<double> cdf;
  explicit DoubleCdf(const std::vector<double>& w) : cdf(w.size() + 1, 0.0) {
    for (size_t i = 0; i < w.size(); ++i) cdf[i + 1] = cdf[i] + w[i];
    const double total = cdf.back();
    for (size_t i = 1; i < cdf.size(); ++i) cdf[i] /= total;
    cdf.back() = 1.0;
  }
  size_t cell(float u) const {
    const auto above = std::upper_bound(cdf.begin(), cdf.end(), double(u));
    return std::min(size_t(std::max<std::ptrdiff_t>(0, (above - cdf.begin()) - 1)), cdf.size() - 2);
  }
};

TEST(Distribution2D, EveryFloatUPicksTheColumnADoubleCdfPicks) {
  for (const std::vector<double>& row : probeLikeRows(4096)) {
    const Distribution2D d(row, row.size(), 1);  // one row: the column is the conditional's pick
    const DoubleCdf reference(row);
    std::vector<float> us;
    for (int k = 0; k < 20000; ++k) us.push_back(float(k) / 20000.0f);
    for (double c : reference.cdf) {  // on and next to every boundary
      const float f = float(c);
      for (float u : {std::nextafter(f, 0.0f), f, std::nextafter(f, 1.0f)})
        if (u >= 0.0f && u < 1.0f) us.push_back(u);
    }
    for (float u : us) ASSERT_EQ(d.sample(vec2(u, 0.5f)).col, reference.cell(u)) << "u = " << u;
  }
}

// pmf is the density of sample() for the table as stored: over the 2^24
// equally spaced u of [0, 1) (every float u above 1/2), each column is picked
// by a share within one spacing of its pmf, the sun's neighbours included.
TEST(Distribution2D, EachColumnsPmfIsTheShareOfUniformUThatPickIt) {
  constexpr uint32_t kSteps = 1u << 24;
  for (const std::vector<double>& row : probeLikeRows(4096)) {
    const Distribution2D d(row, row.size(), 1);
    std::vector<uint32_t> picked(row.size(), 0);
    for (uint32_t k = 0; k < kSteps; ++k) ++picked[d.sample(vec2(float(k) * 0x1p-24f, 0.5f)).col];
    double sum = 0.0;
    for (size_t i = 0; i < row.size(); ++i) {
      const double pmf = d.pmf(i, 0), share = double(picked[i]) / kSteps;
      ASSERT_NEAR(pmf, share, 0x1p-24 + 0x1p-23 * pmf) << "column " << i << " of weight " << row[i];
      if (row[i] == 0.0) {
        ASSERT_EQ(pmf, 0.0f);
      }
      sum += pmf;
    }
    EXPECT_NEAR(sum, 1.0, double(row.size()) * 0x1p-24);
  }
}

// Rows are built on TBB's threads: the table must not depend on how many.
TEST(Distribution2D, TableIsTheSameWhateverTheThreadCount) {
  const size_t width = 1000, height = 300;
  std::vector<double> w(width * height);
  for (size_t i = 0; i < w.size(); ++i) w[i] = (i * 7919) % 13 == 0 ? 0.0 : double((i * 2654435761u) % 997u) + 0.5;
  auto build = [&](int threads) {
    tbb::task_arena arena(threads);
    Distribution2D d;
    arena.execute([&] { d = Distribution2D(w, width, height); });
    return d;
  };
  const Distribution2D one = build(1), several = build(4);
  stats::Rng rng(0xd2d3);
  for (int i = 0; i < 100000; ++i) {
    const vec2 u = rng.uniform2();
    const Distribution2D::Cell a = one.sample(u), b = several.sample(u);
    ASSERT_EQ(a.col, b.col);
    ASSERT_EQ(a.row, b.row);
    ASSERT_EQ(a.offset, b.offset);
    ASSERT_EQ(a.pmf, b.pmf);
  }
  for (size_t r = 0; r < height; ++r)
    for (size_t c = 0; c < width; ++c) ASSERT_EQ(one.pmf(c, r), several.pmf(c, r));
}

// One float of cdf a cell and a guide entry per eight cells, besides the
// marginal over rows (16 bytes a row).
TEST(Distribution2D, HoldsAboutFourAndAHalfBytesACell) {
  for (const auto& [width, height] : {std::pair<size_t, size_t>{1024, 512}, {512, 512}, {4096, 16}}) {
    const Distribution2D d(width, height, [&](size_t row, double* out) {
      for (size_t c = 0; c < width; ++c) out[c] = double((row * 31 + c * 17) % 101);
    });
    const double perCell = double(d.memoryBytes()) / double(width * height);
    EXPECT_LE(perCell, 4.0 + 4.0 / Distribution2D::kCellsPerGuide + 24.0 / double(width)) << width << "x" << height;
  }
}

}  // namespace
}  // namespace tessera
