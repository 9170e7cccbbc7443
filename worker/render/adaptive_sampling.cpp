#include "adaptive_sampling.h"

#include <algorithm>
#include <cmath>

namespace tessera {

void applyPass(TileProgress& t, const PassError& e, uint32_t samplesAfter, const StoppingRule& rule) {
  ++t.rendered;
  for (int h = 0; h < 2; ++h) {
    t.latest[h] = e.known(h) ? float(e.mean(h)) : -1.0f;
    if (!t.active[h]) continue;
    t.counted[h] = t.rendered;
    t.error[h] = t.latest[h];
  }
  if (!rule.adaptive() || samplesAfter < rule.minSamples) return;
  // Both decisions read the estimates before either changes: each is a
  // function of the other half alone.
  auto meets = [&](int other) {
    return e.terms[other] >= 3 * kMinDecisionPixels && e.mean(other) <= rule.targetError;
  };
  const bool met[2] = {meets(1), meets(0)};
  for (int h = 0; h < 2; ++h)
    if (met[h]) t.active[h] = false;
}

uint32_t halfPixels(const TileRect& r, int half) {
  // Rows alternate which parity comes first; a row of odd width has one more of its first.
  uint32_t n = 0;
  for (int y = r.y0; y < r.y1; ++y) {
    const int first = pixelHalf(r.x0, y);
    const uint32_t w = uint32_t(r.width());
    n += first == half ? (w + 1) / 2 : w / 2;
  }
  return n;
}

uint32_t expectedStop(const TileProgress& t, const TileRect& rect, const std::vector<SampleRange>& passes,
                      const StoppingRule& rule) {
  if (passes.empty()) return 0;
  if (!rule.adaptive()) return passes.back().end;
  const uint32_t done = t.rendered ? passes[t.rendered - 1].end : 0;
  // The tile is rendered until both halves stop.
  double need = 0.0;
  for (int h = 0; h < 2; ++h) {
    if (!t.active[h] || halfPixels(rect, h) == 0) continue;
    if (!halfCanStop(rect, h)) return passes.back().end;
    const float decision = t.latest[1 - h];
    const double expected = decision < 0.0f ? 0.0 : done * double(decision) / rule.targetError;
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
