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
    : cosBins_(cosBins), phiBins_(phiBins), frame_(glm::normalize(axis)), counts_(size_t(cosBins) * phiBins, 0.0) {
  cosEdges_.resize(size_t(cosBins) + 1);
  for (int i = 0; i <= cosBins; ++i) cosEdges_[size_t(i)] = -1.0 + 2.0 * i / cosBins;
}

SphereHistogram::SphereHistogram(std::vector<double> cosEdges, int phiBins, const vec3& axis)
    : cosBins_(int(cosEdges.size()) - 1), phiBins_(phiBins), uniform_(false), cosEdges_(std::move(cosEdges)),
      frame_(glm::normalize(axis)) {
  if (cosBins_ < 1 || cosEdges_.front() != -1.0 || cosEdges_.back() != 1.0 ||
      !std::is_sorted(cosEdges_.begin(), cosEdges_.end()) ||
      std::adjacent_find(cosEdges_.begin(), cosEdges_.end()) != cosEdges_.end())
    throw std::invalid_argument("SphereHistogram: cos edges must ascend strictly from -1 to 1");
  counts_.assign(size_t(cosBins_) * phiBins_, 0.0);
}

std::vector<double> SphereHistogram::lobeCosEdges(double scale, int geometricBins, int linearBins) {
  if (!(scale > 0.0) || geometricBins < 1 || linearBins < 1)
    throw std::invalid_argument("lobeCosEdges: bad arguments");
  // Edges in x = 1 - cos(theta), ascending from 0 to 2.
  std::vector<double> x{0.0};
  const double xMax = std::min(40.0 * scale, 1.0), xMin = std::min(scale / 50.0, 0.5 * xMax);
  if (geometricBins == 1) {
    x.push_back(xMax);
  } else {
    for (int k = 0; k < geometricBins; ++k) x.push_back(xMin * std::pow(xMax / xMin, double(k) / (geometricBins - 1)));
  }
  x.back() = xMax;
  int upper = 0;
  if (xMax < 1.0 && linearBins >= 2) {
    upper = (linearBins + 1) / 2;
    for (int k = 1; k <= upper; ++k) x.push_back(xMax + (1.0 - xMax) * k / upper);
    x.back() = 1.0;
  }
  const int lower = linearBins - upper;
  const double from = x.back();
  for (int k = 1; k <= lower; ++k) x.push_back(from + (2.0 - from) * k / lower);
  x.back() = 2.0;
  std::vector<double> cosEdges(x.size());
  for (size_t i = 0; i < x.size(); ++i) cosEdges[x.size() - 1 - i] = 1.0 - x[i];
  cosEdges.front() = -1.0;
  cosEdges.back() = 1.0;
  return cosEdges;
}

int SphereHistogram::cellOf(const vec3& d) const {
  // Local coordinates in double; 1 - cos(theta) from the tangential part, so
  // that bins a few 1e-7 wide around the axis are resolved.
  const double lx = double(d.x) * frame_.s.x + double(d.y) * frame_.s.y + double(d.z) * frame_.s.z;
  const double ly = double(d.x) * frame_.t.x + double(d.y) * frame_.t.y + double(d.z) * frame_.t.z;
  const double lz = double(d.x) * frame_.n.x + double(d.y) * frame_.n.y + double(d.z) * frame_.n.z;
  const double len = std::sqrt(lx * lx + ly * ly + lz * lz);
  if (!(len > 0.0)) return -1;
  double phi = std::atan2(ly, lx);
  if (phi < 0) phi += 2.0 * M_PI;
  const int pi = std::min(phiBins_ - 1, int(phi / (2.0 * M_PI) * phiBins_));
  int ci;
  if (uniform_) {
    const double cosTheta = std::clamp(lz / len, -1.0, 1.0);
    ci = std::min(cosBins_ - 1, int((cosTheta + 1.0) * 0.5 * cosBins_));
  } else {
    const double x = lz > 0.0 ? (lx * lx + ly * ly) / (len * (len + lz)) : 1.0 - lz / len;
    // Largest i with 1 - cosEdges_[i] >= x, i.e. cos(theta) >= cosEdges_[i].
    int lo = 0, hi = cosBins_;  // cosEdges_[lo] <= cos < cosEdges_[hi]
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      if (1.0 - cosEdges_[size_t(mid)] >= x)
        lo = mid;
      else
        hi = mid;
    }
    ci = lo;
  }
  return ci * phiBins_ + pi;
}

void SphereHistogram::add(const vec3& d) {
  const int cell = cellOf(d);
  if (cell < 0)
    ++failures_;
  else
    counts_[size_t(cell)] += 1.0;
}

vec3 SphereHistogram::direction(double cosTheta, double phi) const {
  const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
  return frame_.toWorld(vec3(float(sinTheta * std::cos(phi)), float(sinTheta * std::sin(phi)), float(cosTheta)));
}

vec3 SphereHistogram::directionFromOneMinusCos(double x, double phi) const {
  const double sinTheta = std::sqrt(std::max(0.0, x * (2.0 - x)));
  const double l[3] = {sinTheta * std::cos(phi), sinTheta * std::sin(phi), 1.0 - x};
  return vec3(float(l[0] * frame_.s.x + l[1] * frame_.t.x + l[2] * frame_.n.x),
              float(l[0] * frame_.s.y + l[1] * frame_.t.y + l[2] * frame_.n.y),
              float(l[0] * frame_.s.z + l[1] * frame_.t.z + l[2] * frame_.n.z));
}

std::vector<double> SphereHistogram::expected(const std::function<double(const vec3&)>& pdf, double n,
                                              int resolution) const {
  std::vector<double> e(counts_.size(), 0.0);
  const double dp = 2.0 * M_PI / phiBins_;
  for (int ci = 0; ci < cosBins_; ++ci) {
    const double c0 = cosEdges_[size_t(ci)], dc = cosEdges_[size_t(ci) + 1] - c0;
    for (int pi = 0; pi < phiBins_; ++pi) {
      double sum = 0.0;
      for (int a = 0; a < resolution; ++a)
        for (int b = 0; b < resolution; ++b) {
          const double c = c0 + dc * ((a + 0.5) / resolution);
          const double p = dp * (pi + (b + 0.5) / resolution);
          sum += pdf(direction(c, p));
        }
      // dω = d(cos theta) d(phi)
      e[size_t(ci) * phiBins_ + pi] = n * sum * dc * dp / (double(resolution) * resolution);
    }
  }
  return e;
}

namespace {

// 3-point Gauss-Legendre nodes and weights on [0, 1].
constexpr double kGaussNode[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
constexpr double kGaussWeight[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};

struct AdaptiveNode {
  double a0, a1, b0, b1;
  double quarter[4];  // Gauss estimates of the four quarters
  double fine, error;
  bool operator<(const AdaptiveNode& o) const { return error < o.error; }
};

// Global adaptive quadrature on one rectangle: the cell with the largest
// error estimate (its 3x3 Gauss value against the sum over its quarters) is
// split until the estimates add up to less than tolerance(current integral).
double adaptiveRectangle(const std::function<double(double, double)>& f, double a0, double a1, double b0, double b1,
                         const std::function<double(double)>& tolerance, int maxSplits) {
  auto gauss = [&](double x0, double x1, double y0, double y1) {
    double sum = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        sum += kGaussWeight[i] * kGaussWeight[j] * f(x0 + (x1 - x0) * kGaussNode[i], y0 + (y1 - y0) * kGaussNode[j]);
    return sum * (x1 - x0) * (y1 - y0);
  };
  auto make = [&](double x0, double x1, double y0, double y1, double coarse) {
    AdaptiveNode node{x0, x1, y0, y1, {}, 0.0, 0.0};
    const double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
    node.quarter[0] = gauss(x0, xm, y0, ym);
    node.quarter[1] = gauss(xm, x1, y0, ym);
    node.quarter[2] = gauss(x0, xm, ym, y1);
    node.quarter[3] = gauss(xm, x1, ym, y1);
    node.fine = node.quarter[0] + node.quarter[1] + node.quarter[2] + node.quarter[3];
    node.error = std::abs(node.fine - coarse);
    return node;
  };
  std::vector<AdaptiveNode> heap{make(a0, a1, b0, b1, gauss(a0, a1, b0, b1))};
  double total = heap[0].fine, error = heap[0].error;
  for (int split = 0; split < maxSplits && error > tolerance(total); ++split) {
    std::pop_heap(heap.begin(), heap.end());
    const AdaptiveNode node = heap.back();
    heap.pop_back();
    total -= node.fine;
    error -= node.error;
    const double am = 0.5 * (node.a0 + node.a1), bm = 0.5 * (node.b0 + node.b1);
    const AdaptiveNode children[4] = {make(node.a0, am, node.b0, bm, node.quarter[0]),
                                      make(am, node.a1, node.b0, bm, node.quarter[1]),
                                      make(node.a0, am, bm, node.b1, node.quarter[2]),
                                      make(am, node.a1, bm, node.b1, node.quarter[3])};
    for (const AdaptiveNode& c : children) {
      total += c.fine;
      error += c.error;
      heap.push_back(c);
      std::push_heap(heap.begin(), heap.end());
    }
    error = std::max(error, 0.0);
  }
  return total;
}

}  // namespace

double integrateRectangle(const std::function<double(double, double)>& f, double a0, double a1, double b0,
                          double b1, double tolerance, int maxSplits) {
  return adaptiveRectangle(f, a0, a1, b0, b1, [tolerance](double) { return tolerance; }, maxSplits);
}

double SphereHistogram::adaptiveCell(const std::function<double(const vec3&)>& f, double x0, double x1, double p0,
                                     double p1, const std::function<double(double)>& tolerance,
                                     int maxSplits) const {
  // Measure dω = dx dphi with x = 1 - cos(theta).
  return adaptiveRectangle([&](double x, double phi) { return f(directionFromOneMinusCos(x, phi)); }, x0, x1, p0, p1,
                           tolerance, maxSplits);
}

std::vector<double> SphereHistogram::expectedAdaptive(const std::function<double(const vec3&)>& pdf, double n,
                                                      double tolerance, int maxSplits) const {
  std::vector<double> e(counts_.size(), 0.0);
  const double dp = 2.0 * M_PI / phiBins_;
  // Error allowed in a bin, in probability: tolerance sqrt(expected count) / n,
  // and never below 1e-3 counts.
  const auto tol = [&](double integral) { return std::max(tolerance * std::sqrt(std::max(n * integral, 0.0)), 1e-3) / n; };
  for (int ci = 0; ci < cosBins_; ++ci) {
    const double x0 = 1.0 - cosEdges_[size_t(ci) + 1], x1 = 1.0 - cosEdges_[size_t(ci)];
    for (int pi = 0; pi < phiBins_; ++pi) {
      const size_t cell = size_t(ci) * phiBins_ + pi;
      const double p0 = dp * pi, p1 = dp * (pi + 1);
      e[cell] = n * adaptiveCell(pdf, x0, x1, p0, p1, tol, maxSplits);
      if (e[cell] == 0.0 && counts_[cell] > 0.0) {
        // Samples landed where every node read a zero pdf: the pdf may be
        // non-zero on a sliver of the cell (behind a horizon, a texel edge)
        // that the nodes straddled. Look again on a fine grid of sub-cells.
        constexpr int kSub = 16;
        double sum = 0.0;
        for (int a = 0; a < kSub; ++a)
          for (int b = 0; b < kSub; ++b)
            sum += adaptiveCell(pdf, x0 + (x1 - x0) * a / kSub, x0 + (x1 - x0) * (a + 1) / kSub,
                                p0 + (p1 - p0) * b / kSub, p0 + (p1 - p0) * (b + 1) / kSub, tol, maxSplits / 16);
        e[cell] = n * sum;
      }
    }
  }
  return e;
}

double SphereHistogram::integrate(const std::function<double(const vec3&)>& pdf, int resolution) const {
  const std::vector<double> e = expected(pdf, 1.0, resolution);
  return std::accumulate(e.begin(), e.end(), 0.0);
}

double SphereHistogram::integrateAdaptive(const std::function<double(const vec3&)>& f, double tolerance,
                                          int maxSplits) const {
  const double perCell = tolerance / double(counts_.size());
  const double dp = 2.0 * M_PI / phiBins_;
  double sum = 0.0;
  for (int ci = 0; ci < cosBins_; ++ci) {
    const double x0 = 1.0 - cosEdges_[size_t(ci) + 1], x1 = 1.0 - cosEdges_[size_t(ci)];
    for (int pi = 0; pi < phiBins_; ++pi)
      sum += adaptiveCell(f, x0, x1, dp * pi, dp * (pi + 1), [perCell](double) { return perCell; }, maxSplits);
  }
  return sum;
}

void appendFailureCell(std::vector<double>& observed, std::vector<double>& expected, double failures, double n,
                       double failureProbability) {
  observed.push_back(failures);
  expected.push_back(n * failureProbability);
}

vec3 Rng::direction() {
  const double z = 1.0 - 2.0 * uniformDouble();
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double phi = 2.0 * M_PI * uniformDouble();
  return vec3(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z));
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
