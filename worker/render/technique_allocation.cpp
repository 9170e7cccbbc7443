#include "technique_allocation.h"

#include <cmath>
#include <limits>

namespace tessera {

namespace {

// A shadow ray with its light sample and BRDF evaluation, against one
// extension ray with its vertex (intersection, shading, BRDF sampling).
// Equal time is what the choice is for, and in CPU time a light sample
// costs more than its instructions say (0.6 in callgrind on overcast): its
// steps are few instructions of long latency (square roots, divisions and
// trigonometry in a chain; the solid-angle sampler in float, tried, was no
// faster than in double). Measured as (T_mis / T_bsdf - 1) x
// extensions / shadow rays, one thread, 96x96 @ 64: 0.6-0.8 on cornell,
// 1.7-2.1 on big_near_light and veach, 2.2 on overcast. 1.0 is the price at
// which the pilot moves overcast towards BRDF sampling and leaves the six
// other scenes measured within 0.1% of even's relMSE (five of them bit for
// bit; docs/rendering.md); 1.5 already costs big_near_light 4% of relMSE
// for no time.
constexpr double kShadowRayCost = 1.0;
// Another q must beat q = 1 by this factor: the pilot's estimates are noisy,
// and a needless switch costs variance that the pilot cannot see.
constexpr double kSwitchMargin = 0.95;

}  // namespace

// Both techniques' samples of a vertex estimate, for every q, the second
// moment of the MIS terms, integral of f^2 / (q p_l + p_b), together: each
// adds f^2 / ((q p_l + p_b) (p_l + p_b)), the balance heuristic's estimate
// at q = 1 (the pilot's) of that integral. Estimating the moment of BRDF
// sampling alone (q = 0) from the light samples too is what keeps a small
// bright light, which the pilot's BRDF samples rarely find, from looking
// harmless.
// The variance also holds, per vertex, twice the product of the means of the
// light term and the BRDF term (a light sample and a BRDF sample are drawn
// from independent numbers, and their terms' means do depend on q): the
// product of the light sample's own term with the one the vertex's BRDF
// sample finds is an unbiased estimate of it.
void TechniqueRecord::addLightSample(const TechniqueTerm& t) {
  for (int c = 0; c < kAllocationCandidates; ++c) {
    const double q = kAllocationQ[size_t(c)];
    if (t.delta) {
      // Drawn with probability q and weighted 1 / q: second moment h^2 / q.
      moment[size_t(c)] += q > 0.0 ? double(t.h) * t.h / q : std::numeric_limits<double>::infinity();
      pending[size_t(c)] = t.h;
    } else {
      const double mis = q * t.lightPdf + t.brdfPdf;
      const double denominator = mis * (double(t.lightPdf) + t.brdfPdf);
      if (denominator > 0.0) moment[size_t(c)] += double(t.h) * t.h / denominator;
      pending[size_t(c)] = mis > 0.0 ? float(q * t.h / mis) : 0.0f;
    }
  }
}

void TechniqueRecord::addBrdfHit(float v, float brdfPdf, float lightPdf) {
  // The integrand f L cos: v holds f cos / p_b already.
  const double h = double(v) * brdfPdf;
  for (int c = 0; c < kAllocationCandidates; ++c) {
    const double mis = kAllocationQ[size_t(c)] * lightPdf + brdfPdf;
    const double denominator = mis * (double(lightPdf) + brdfPdf);
    if (denominator > 0.0) moment[size_t(c)] += h * h / denominator + 2.0 * double(pending[size_t(c)]) * (h / mis);
  }
}

float chooseLightSampleProbability(const BlockPilot& b) {
  if (b.samples == 0) return 1.0f;
  const double n = b.samples;
  const size_t one = kAllocationCandidates - 1;
  auto varianceTimesCost = [&](size_t c) {
    const double variance = std::max(0.0, b.variance + (b.moment[c] - b.moment[one]) / n);
    const double cost = (b.extensions + kShadowRayCost * kAllocationQ[c] * b.shadowRays) / n;
    return variance * cost;
  };
  const double even = varianceTimesCost(one);
  size_t best = one;
  double bestValue = even * kSwitchMargin;
  for (size_t c = 0; c < one; ++c) {
    if (b.deltaLights && kAllocationQ[c] == 0.0f) continue;  // delta lights need light samples
    const double v = varianceTimesCost(c);
    if (std::isfinite(v) && v < bestValue) {
      best = c;
      bestValue = v;
    }
  }
  return kAllocationQ[best];
}

std::optional<MisAllocation> parseMisAllocation(const std::string& name) {
  if (name == "even") return MisAllocation::Even;
  if (name == "adaptive") return MisAllocation::Adaptive;
  return std::nullopt;
}

const char* misAllocationName(MisAllocation a) { return a == MisAllocation::Adaptive ? "adaptive" : "even"; }

}  // namespace tessera
