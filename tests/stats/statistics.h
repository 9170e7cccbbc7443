#pragma once
// The statistical helpers every sampling and convergence test shares:
// Pearson's chi-square goodness of fit (cells with expected count < 5 pooled,
// Sidak-corrected significance), histograms of directions on the sphere with
// expected counts integrated from a pdf, and z/t tests of means. A failing
// test prints the table of cells that deviate most.
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "render/math.h"

namespace tessera::stats {

// P(X >= x) for X ~ chi-square with `dof` degrees of freedom.
double chi2Survival(double x, double dof);
// Two-sided p-value of a standard normal statistic.
double normalTwoSidedP(double z);
// Per-test significance so that `tests` tests together keep `alpha` (Sidak).
double sidakAlpha(double alpha, int tests);

struct Chi2Result {
  bool passed = false;
  double statistic = 0, pValue = 0;
  int dof = 0;
  std::string report;  // a readable table: the worst cells, the pooled counts
};

// observed and expected counts per cell. A cell with expected == 0 and
// observed > 0 fails at once (a sample where the pdf is zero).
Chi2Result chi2Test(const std::vector<double>& observed, const std::vector<double>& expected, double alpha,
                    double minExpected = 5.0);

// Histogram of unit directions over (cos(theta) in [-1,1]) x (phi in [0, 2pi))
// bins in the frame whose z axis is `axis`: equal-area bins.
class SphereHistogram {
 public:
  SphereHistogram(int cosBins, int phiBins, const vec3& axis = vec3(0, 0, 1));
  // Bins with arbitrary edges in cos(theta), ascending from -1 to 1, so that a
  // narrow lobe around `axis` can be resolved (see lobeCosEdges).
  SphereHistogram(std::vector<double> cosEdges, int phiBins, const vec3& axis);

  // cos(theta) edges for a lobe around the axis whose mass lies within
  // 1 - cos(theta) ~ `scale`: `geometricBins` bins growing geometrically in
  // 1 - cos(theta) from scale / 50 up to 40 scale (capped at 1), then
  // `linearBins` bins of equal area down to cos(theta) = -1; cos = 0 is an
  // edge whenever linearBins >= 2. (A lobe like exp(-x / scale) thus changes
  // by a bounded factor inside every bin that holds any of its mass, which
  // adaptive quadrature needs: it cannot see a peak between its nodes.)
  static std::vector<double> lobeCosEdges(double scale, int geometricBins, int linearBins);

  void add(const vec3& direction);
  void addFailure() { ++failures_; }
  // Expected counts for n samples of `pdf` (solid angle), integrated with a
  // `resolution` x `resolution` midpoint rule inside every bin.
  std::vector<double> expected(const std::function<double(const vec3&)>& pdf, double n, int resolution = 8) const;
  // Expected counts by adaptive quadrature (Gauss-Legendre cells split until
  // their error estimate is small), for pdfs with edges inside a bin: texel
  // boundaries, a horizon, a light's silhouette. A bin's estimated error is
  // kept below `tolerance` * sqrt(expected count) counts, so that it shifts
  // the chi-square statistic by at most tolerance^2 per cell.
  // A cell is split at most `maxSplits` times (integrands with float
  // rounding noise never meet a tight tolerance). A cell where samples landed
  // but every node read a zero pdf is integrated again on 16 x 16 sub-cells
  // (the pdf may live on a sliver of it that the nodes straddled).
  std::vector<double> expectedAdaptive(const std::function<double(const vec3&)>& pdf, double n,
                                       double tolerance = 0.1, int maxSplits = 1500) const;
  const std::vector<double>& observed() const { return counts_; }
  double failures() const { return failures_; }
  size_t cellCount() const { return counts_.size(); }
  // Integral of the pdf over the sphere with the same rule (should be 1 or less).
  double integrate(const std::function<double(const vec3&)>& pdf, int resolution = 8) const;
  // The same by adaptive quadrature, to an estimated absolute error of `tolerance`.
  double integrateAdaptive(const std::function<double(const vec3&)>& f, double tolerance = 1e-6,
                           int maxSplits = 1500) const;

 private:
  vec3 direction(double cosTheta, double phi) const;
  vec3 directionFromOneMinusCos(double x, double phi) const;
  int cellOf(const vec3& direction) const;
  double adaptiveCell(const std::function<double(const vec3&)>& f, double x0, double x1, double p0, double p1,
                      const std::function<double(double)>& tolerance, int maxSplits) const;
  int cosBins_, phiBins_;
  bool uniform_ = true;
  std::vector<double> cosEdges_;  // cosBins_ + 1 ascending edges
  Frame frame_;
  std::vector<double> counts_;
  double failures_ = 0;
};

// ∫∫ f(a, b) da db over [a0, a1] x [b0, b1] by adaptive Gauss-Legendre
// quadrature (the rule behind SphereHistogram::expectedAdaptive), to an
// estimated absolute error of `tolerance`, splitting at most maxSplits times.
double integrateRectangle(const std::function<double(double, double)>& f, double a0, double a1, double b0,
                          double b1, double tolerance, int maxSplits = 1500);

// Observed and expected counts of a histogram with one more cell for the
// samples that failed (a sampler returning nothing), whose expected share of
// the n samples is `failureProbability`.
void appendFailureCell(std::vector<double>& observed, std::vector<double>& expected, double failures, double n,
                       double failureProbability);

// Fixed-seed uniform numbers for the tests: std::mt19937_64 with floats that
// are exact multiples of 2^-24 in [0, 1) (never 1, unlike some
// std::generate_canonical implementations).
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  float uniform() { return float(engine_() >> 40) * (1.0f / 16777216.0f); }
  vec2 uniform2() {
    const float a = uniform();
    return vec2(a, uniform());
  }
  double uniformDouble() { return double(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  // A uniformly distributed unit vector.
  vec3 direction();

 private:
  std::mt19937_64 engine_;
};

// z statistic of (a - b) given the variances of the two estimates.
double zScore(double a, double varA, double b, double varB);

// Mean and variance of the mean of a sample.
struct MeanEstimate {
  double mean = 0, varianceOfMean = 0;
  size_t n = 0;
};
MeanEstimate estimateMean(const std::vector<double>& values);

}  // namespace tessera::stats
