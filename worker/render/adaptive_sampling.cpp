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

double predictedError(const std::vector<std::pair<double, double>>& halves, double lambda,
                      const std::vector<uint32_t>& stops) {
  // Each half stops at the first stop point n where s^2 / n^2 <= lambda
  // (the last: the cap), with error s^2 / n.
  if (stops.empty()) return 0.0;
  double error = 0.0, pixels = 0.0;
  for (const auto& [p, variance] : halves) {
    const double wanted = lambda > 0.0 ? std::sqrt(variance / lambda) : double(stops.back());
    const auto at = std::lower_bound(stops.begin(), stops.end(), wanted,
                                     [](uint32_t stop, double w) { return double(stop) < w; });
    const double n = at == stops.end() ? stops.back() : *at;
    error += p * variance / n;
    pixels += p;
  }
  return pixels > 0 ? error / pixels : 0.0;
}

double allowanceFor(const std::vector<std::pair<double, double>>& halves, double target,
                    const std::vector<uint32_t>& stops) {
  // The predicted error rises with lambda (in steps, a pass at a time): the
  // largest lambda that keeps it within the target.
  double lo = 1e-30, hi = 1e30;
  if (predictedError(halves, lo, stops) > target) return 0.0;  // not even the cap: every half to it
  if (predictedError(halves, hi, stops) <= target) return hi;  // the minimum is enough
  // Bisection in log lambda: the same operations, the same bits, everywhere.
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (predictedError(halves, mid, stops) <= target ? lo : hi) = mid;
  }
  return lo;
}

uint32_t halfPixels(const TileRect& r, int half) {
  // A checkerboard splits an even count evenly; an odd one (both sides odd)
  // gives the corner's half the one more. O(1): the job's status asks per tile.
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
  for (const SampleRange& p : passes)
    if (p.end >= need) return p.end;
  return passes.back().end;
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
