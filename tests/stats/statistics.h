#pragma once
// The statistical helpers every sampling and convergence test shares:
// Pearson's chi-square goodness of fit (cells with expected count < 5 pooled,
// Sidak-corrected significance), histograms of directions on the sphere with
// expected counts integrated from a pdf, and z/t tests of means. A failing
// test prints the table of cells that deviate most.
#include <functional>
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
  void add(const vec3& direction);
  void addFailure() { ++failures_; }
  // Expected counts for n samples of `pdf` (solid angle), integrated with a
  // `resolution` x `resolution` midpoint rule inside every bin.
  std::vector<double> expected(const std::function<double(const vec3&)>& pdf, double n, int resolution = 8) const;
  const std::vector<double>& observed() const { return counts_; }
  double failures() const { return failures_; }
  // Integral of the pdf over the sphere with the same rule (should be 1 or less).
  double integrate(const std::function<double(const vec3&)>& pdf, int resolution = 8) const;

 private:
  vec3 direction(double cosTheta, double phi) const;
  int cosBins_, phiBins_;
  Frame frame_;
  std::vector<double> counts_;
  double failures_ = 0;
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
