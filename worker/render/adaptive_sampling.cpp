#include "adaptive_sampling.h"

#include <algorithm>
#include <cmath>

namespace tessera {

std::vector<CountedHalves> TileProgress::countedNext() const {
  std::vector<CountedHalves> counted(blocks.size());
  for (size_t b = 0; b < blocks.size(); ++b) counted[b] = {{blocks[b].active[0], blocks[b].active[1]}};
  return counted;
}

bool TileProgress::stopped() const {
  for (const BlockProgress& b : blocks)
    if (b.rendering()) return false;
  return true;
}

std::string liveBlockMask(const TileProgress& t) {
  bool all = true;
  std::string mask((t.blocks.size() + 7) / 8, '\0');
  for (size_t b = 0; b < t.blocks.size(); ++b) {
    if (t.blocks[b].rendering()) mask[b / 8] = char(uint8_t(mask[b / 8]) | (1u << (b % 8)));
    else all = false;
  }
  return all ? std::string() : mask;
}

void recordPass(TileProgress& t, const std::vector<PassError>& errors) {
  ++t.rendered;
  for (size_t b = 0; b < t.blocks.size() && b < errors.size(); ++b) {
    BlockProgress& block = t.blocks[b];
    if (!block.rendering()) continue;  // not rendered: its estimates stay
    const PassError& e = errors[b];
    for (int h = 0; h < 2; ++h) {
      block.latest[h] = e.known(h) ? float(e.mean(h)) : -1.0f;
      if (!block.active[h]) continue;
      block.counted[h] = t.rendered;
      block.error[h] = block.latest[h];
    }
  }
}

void decideStops(TileProgress& t, const TileRect& rect, uint32_t samplesAfter, const StoppingRule& rule) {
  if (!rule.adaptive() || !rule.allowanceChosen() || samplesAfter < rule.minSamples) return;
  forEachDecisionBlock(rect, [&](size_t b, const TileRect& r) {
    BlockProgress& block = t.blocks[b];
    if (!block.rendering()) return;
    // Both decisions read the estimates before either changes: each is a
    // function of the other half alone.
    bool stop[2];
    for (int h = 0; h < 2; ++h) {
      const float other = block.latest[1 - h];
      stop[h] = halfCanStop(r, h) && other >= 0.0f && double(other) / samplesAfter <= rule.allowance[h];
    }
    for (int h = 0; h < 2; ++h)
      if (stop[h]) block.active[h] = false;
  });
}

void applyPass(TileProgress& t, const TileRect& rect, const std::vector<PassError>& errors, uint32_t samplesAfter,
               const StoppingRule& rule) {
  recordPass(t, errors);
  decideStops(t, rect, samplesAfter, rule);
}

size_t allowancePass(const std::vector<SampleRange>& passes, const StoppingRule& rule) {
  for (size_t p = 0; p < passes.size(); ++p)
    if (passes[p].end == rule.minSamples) return p;
  return SIZE_MAX;
}

std::vector<uint32_t> stopPoints(const std::vector<SampleRange>& passes, uint32_t minSamples) {
  std::vector<uint32_t> stops;
  for (const SampleRange& p : passes)
    if (p.end >= minSamples) stops.push_back(p.end);
  return stops;
}

namespace {

// predictedError for any lambda in O(stops log halves): the halves sorted by
// variance, with running sums of pixels x variance, so that the halves
// stopping at each stop point (s^2 / n^2 <= lambda first at n: variance in
// (lambda n_prev^2, lambda n^2]) are a range. The sorted order is the one
// order the sums are taken in, whatever order the halves came in.
class PredictedError {
 public:
  PredictedError(std::vector<std::pair<double, double>> halves, const std::vector<uint32_t>& stops) : stops_(stops) {
    std::sort(halves.begin(), halves.end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second < b.second : a.first < b.first;
    });
    variance_.reserve(halves.size());
    weighted_.reserve(halves.size() + 1);
    weighted_.push_back(0.0);
    for (const auto& [p, v] : halves) {
      variance_.push_back(v);
      weighted_.push_back(weighted_.back() + p * v);
      pixels_ += p;
    }
  }
  double operator()(double lambda) const {
    if (stops_.empty() || pixels_ <= 0) return 0.0;
    if (!(lambda > 0.0)) return weighted_.back() / stops_.back() / pixels_;  // every half to the cap
    double error = 0.0;
    size_t from = 0;
    for (size_t k = 0; k < stops_.size() && from < variance_.size(); ++k) {
      const double n = stops_[k];
      // The last stop (the cap) takes every half left.
      const size_t to = k + 1 == stops_.size()
                            ? variance_.size()
                            : size_t(std::upper_bound(variance_.begin() + long(from), variance_.end(), lambda * n * n) -
                                     variance_.begin());
      error += (weighted_[to] - weighted_[from]) / n;
      from = to;
    }
    return error / pixels_;
  }

 private:
  std::vector<uint32_t> stops_;
  std::vector<double> variance_, weighted_;
  double pixels_ = 0.0;
};

}  // namespace

double predictedError(const std::vector<std::pair<double, double>>& halves, double lambda,
                      const std::vector<uint32_t>& stops) {
  // Each half stops at the first stop point n where s^2 / n^2 <= lambda
  // (the last: the cap), with error s^2 / n.
  return PredictedError(halves, stops)(lambda);
}

double allowanceFor(const std::vector<std::pair<double, double>>& halves, double target,
                    const std::vector<uint32_t>& stops) {
  // The predicted error rises with lambda (in steps, a pass at a time): the
  // largest lambda that keeps it within the target.
  const PredictedError predicted(halves, stops);
  double lo = 1e-30, hi = 1e30;
  if (predicted(lo) > target) return 0.0;  // not even the cap: every half to it
  if (predicted(hi) <= target) return hi;  // the minimum is enough
  // Bisection in log lambda, until lo and hi are neighbours: the same
  // operations, the same bits, everywhere.
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (!(mid > lo && mid < hi)) break;
    (predicted(mid) <= target ? lo : hi) = mid;
  }
  return lo;
}

uint32_t halfPixels(const TileRect& r, int half) {
  // A checkerboard splits an even count evenly; an odd one (both sides odd)
  // gives the corner's half the one more. O(1): the job's status asks per block.
  const uint32_t n = uint32_t(r.pixelCount());
  if (n % 2 == 0) return n / 2;
  return pixelHalf(r.x0, r.y0) == half ? (n + 1) / 2 : n / 2;
}

uint32_t expectedStop(const BlockProgress& block, const TileRect& rect, uint32_t done,
                      const std::vector<SampleRange>& passes, const StoppingRule& rule) {
  if (passes.empty()) return 0;
  if (!rule.adaptive()) return passes.back().end;
  // The block is rendered until both halves stop. With e = s^2 / n: n = s /
  // sqrt(lambda) once the allowance is chosen, n = s^2 / target before.
  double need = 0.0;
  for (int h = 0; h < 2; ++h) {
    if (!block.active[h] || halfPixels(rect, h) == 0) continue;
    if (!halfCanStop(rect, h)) return passes.back().end;
    const float decision = block.latest[1 - h];
    double expected = 0.0;
    if (decision >= 0.0f) {
      const double variance = done * double(decision);
      expected = !rule.allowanceChosen()   ? variance / rule.targetError
                 : rule.allowance[h] > 0.0 ? std::sqrt(variance / rule.allowance[h])
                                           : double(passes.back().end);
    }
    need = std::max(need, std::max(double(rule.minSamples), expected));
  }
  // The first pass to end at `need` or past it (the job's status asks per block).
  const auto at = std::lower_bound(passes.begin(), passes.end(), need,
                                   [](const SampleRange& p, double n) { return double(p.end) < n; });
  return at == passes.end() ? passes.back().end : at->end;
}

const char* stopReasonName(StopReason r) {
  switch (r) {
    case StopReason::TargetError: return "target_error";
    case StopReason::TimeLimit: return "time_limit";
    case StopReason::Samples: break;
  }
  return "spp";
}

}  // namespace tessera
