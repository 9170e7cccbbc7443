#include "statistics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace tessera::stats {

namespace {

// Regularised lower incomplete gamma P(a, x) by its series, upper Q by a continued fraction.
double gammaP(double a, double x) {
  double sum = 1.0 / a, term = sum;
  for (int n = 1; n < 100000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-15) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

double gammaQContinuedFraction(double a, double x) {
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double chi2Survival(double x, double dof) {
  if (x <= 0.0) return 1.0;
  const double a = 0.5 * dof, hx = 0.5 * x;
  return hx < a + 1.0 ? 1.0 - gammaP(a, hx) : gammaQContinuedFraction(a, hx);
}

double normalTwoSidedP(double z) { return std::erfc(std::abs(z) / std::sqrt(2.0)); }

double sidakAlpha(double alpha, int tests) { return 1.0 - std::pow(1.0 - alpha, 1.0 / std::max(tests, 1)); }

Chi2Result chi2Test(const std::vector<double>& observed, const std::vector<double>& expected, double alpha,
                    double minExpected) {
  if (observed.size() != expected.size()) throw std::invalid_argument("chi2Test: size mismatch");
  Chi2Result r;
  std::ostringstream out;
  struct Cell {
    size_t index;
    double obs, exp, contribution;
  };
  std::vector<Cell> cells;
  double pooledObs = 0, pooledExp = 0;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] <= 0.0) {
      if (observed[i] > 0.0) {
        out << "cell " << i << ": " << observed[i] << " samples where the pdf is zero\n";
        r.report = out.str();
        return r;
      }
      continue;
    }
    if (expected[i] < minExpected) {
      pooledObs += observed[i];
      pooledExp += expected[i];
      continue;
    }
    const double d = observed[i] - expected[i];
    cells.push_back({i, observed[i], expected[i], d * d / expected[i]});
  }
  if (pooledExp > 0.0) {
    // The pooled cell joins the test when it is large enough; otherwise it is
    // merged into the smallest regular cell.
    if (pooledExp >= minExpected || cells.empty()) {
      const double d = pooledObs - pooledExp;
      cells.push_back({size_t(-1), pooledObs, pooledExp, d * d / pooledExp});
    } else {
      auto smallest = std::min_element(cells.begin(), cells.end(), [](const Cell& a, const Cell& b) { return a.exp < b.exp; });
      smallest->obs += pooledObs;
      smallest->exp += pooledExp;
      const double d = smallest->obs - smallest->exp;
      smallest->contribution = d * d / smallest->exp;
    }
  }
  for (const Cell& c : cells) r.statistic += c.contribution;
  r.dof = int(cells.size()) - 1;
  r.pValue = r.dof > 0 ? chi2Survival(r.statistic, r.dof) : 1.0;
  r.passed = r.dof <= 0 ? true : r.pValue >= alpha;

  std::vector<Cell> worst = cells;
  std::sort(worst.begin(), worst.end(), [](const Cell& a, const Cell& b) { return a.contribution > b.contribution; });
  out << "chi2 = " << r.statistic << ", dof = " << r.dof << ", p = " << r.pValue << " (alpha " << alpha << ")\n";
  out << "  worst cells:   cell   observed   expected   (o-e)^2/e\n";
  for (size_t i = 0; i < std::min<size_t>(8, worst.size()); ++i) {
    out << "  " << (worst[i].index == size_t(-1) ? std::string("pooled") : std::to_string(worst[i].index)) << "  "
        << worst[i].obs << "  " << worst[i].exp << "  " << worst[i].contribution << "\n";
  }
  r.report = out.str();
  return r;
}

SphereHistogram::SphereHistogram(int cosBins, int phiBins, const vec3& axis)
    : cosBins_(cosBins), phiBins_(phiBins), frame_(glm::normalize(axis)), counts_(size_t(cosBins) * phiBins, 0.0) {}

void SphereHistogram::add(const vec3& d) {
  const vec3 l = frame_.toLocal(glm::normalize(d));
  const double cosTheta = std::clamp(double(l.z), -1.0, 1.0);
  double phi = std::atan2(double(l.y), double(l.x));
  if (phi < 0) phi += 2.0 * M_PI;
  const int ci = std::min(cosBins_ - 1, int((cosTheta + 1.0) * 0.5 * cosBins_));
  const int pi = std::min(phiBins_ - 1, int(phi / (2.0 * M_PI) * phiBins_));
  counts_[size_t(ci) * phiBins_ + pi] += 1.0;
}

vec3 SphereHistogram::direction(double cosTheta, double phi) const {
  const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
  return frame_.toWorld(vec3(float(sinTheta * std::cos(phi)), float(sinTheta * std::sin(phi)), float(cosTheta)));
}

std::vector<double> SphereHistogram::expected(const std::function<double(const vec3&)>& pdf, double n,
                                              int resolution) const {
  std::vector<double> e(counts_.size(), 0.0);
  const double dc = 2.0 / cosBins_, dp = 2.0 * M_PI / phiBins_;
  for (int ci = 0; ci < cosBins_; ++ci)
    for (int pi = 0; pi < phiBins_; ++pi) {
      double sum = 0.0;
      for (int a = 0; a < resolution; ++a)
        for (int b = 0; b < resolution; ++b) {
          const double c = -1.0 + dc * (ci + (a + 0.5) / resolution);
          const double p = dp * (pi + (b + 0.5) / resolution);
          sum += pdf(direction(c, p));
        }
      // dω = d(cos theta) d(phi)
      e[size_t(ci) * phiBins_ + pi] = n * sum * dc * dp / (double(resolution) * resolution);
    }
  return e;
}

double SphereHistogram::integrate(const std::function<double(const vec3&)>& pdf, int resolution) const {
  const std::vector<double> e = expected(pdf, 1.0, resolution);
  return std::accumulate(e.begin(), e.end(), 0.0);
}

double zScore(double a, double varA, double b, double varB) {
  const double s = std::sqrt(varA + varB);
  return s > 0 ? (a - b) / s : (a == b ? 0.0 : INFINITY);
}

MeanEstimate estimateMean(const std::vector<double>& values) {
  MeanEstimate m;
  m.n = values.size();
  if (values.empty()) return m;
  m.mean = std::accumulate(values.begin(), values.end(), 0.0) / double(m.n);
  double ss = 0.0;
  for (double v : values) ss += (v - m.mean) * (v - m.mean);
  m.varianceOfMean = m.n > 1 ? ss / double(m.n - 1) / double(m.n) : 0.0;
  return m;
}

}  // namespace tessera::stats
