#pragma once
// Sample allocation between the two techniques of MIS (Kondapaneni, Vévoda,
// Grittmann, Skřivan, Slusallek & Křivánek 2019, "Optimal multiple importance
// sampling"; Grittmann, Georgiev, Slusallek & Křivánek 2019, "Variance-aware
// multiple importance sampling"). BRDF sampling is always done (it also
// extends the path); next-event estimation is done at a vertex with
// probability q, from the uniform number that picks the light, which is
// rescaled to stay uniform. That makes the light technique's sample count
// n_l = q, and the balance heuristic with n_l = q,
//     a light sample adds   f L / (q p_l + p_b)   (drawn with probability q),
//     a BRDF sample adds    f L / (q p_l + p_b),
// is unbiased for every q > 0 and, where BRDF sampling reaches every light
// (no delta lights), for q = 0 too. q = 1 is the seed's MIS, bit for bit.
//
// q is chosen per 8 x 8 block of pixels (clipped to the tile) from a pilot:
// the first two samples of the task's sample range, rendered with q = 1. For
// each candidate q the pilot estimates the second moment of the MIS terms
// (technique_allocation.cpp), so that the variance at q is the pilot's (two
// samples a pixel) plus the change of that moment, each pixel's relative to
// its value as relMSE weighs it. The block takes the q of least variance x
// cost, the cost being extension rays plus q times the shadow rays at a
// fixed relative price. The rest of the task's samples use it.
//
// The decision is a function of the task's own samples, fixed by (seed,
// pixel, sample index) like every other number: a tile's bits do not depend
// on who renders it, in what order, or how often (tile sizes that are
// multiples of 8 see the same blocks). Unbiased: the samples after the pilot
// are independent of it given q.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace tessera {

enum class MisAllocation : uint8_t {
  Even,      // one light sample and one BRDF sample at every vertex (q = 1)
  Adaptive,  // q per block from the pilot (above)
};

constexpr int kAllocationCandidates = 4;
constexpr std::array<float, kAllocationCandidates> kAllocationQ = {0.0f, 0.25f, 0.5f, 1.0f};
// Pixel blocks that share a decision, aligned to the image.
constexpr int kAllocationBlock = 8;
// Pilot samples per pixel; ranges shorter than kAllocationMinRange stay at q = 1.
constexpr uint32_t kAllocationPilot = 2, kAllocationMinRange = 4;

// One light sample's term, with its two pdfs (solid angle): h is luminance
// of throughput x BRDF x Li x cos before any weight (divided by the light's
// selection probability for a delta light, which BRDF sampling cannot find).
struct TechniqueTerm {
  float h = 0.0f, lightPdf = 0.0f, brdfPdf = 0.0f;
  bool delta = false;
};

// What one pilot path contributes to the candidates' second moments.
struct TechniqueRecord {
  std::array<double, kAllocationCandidates> moment{};
  // The light term of the last vertex at each q, waiting for the BRDF term
  // that the same vertex's continuation finds.
  std::array<float, kAllocationCandidates> pending{};
  uint32_t extensions = 0, shadowRays = 0;

  // A light sample whose shadow ray was not blocked (q = 1 in the pilot).
  void addLightSample(const TechniqueTerm& t);
  // Emission found by BRDF sampling: v = luminance(throughput x Le), where
  // throughput already holds f cos / p_b; p_b and p_l of the same direction.
  void addBrdfHit(float v, float brdfPdf, float lightPdf);
  // A new vertex: what the last one's light sample waited for is past.
  void clearPending() { pending.fill(0.0f); }
};

// Sums over a block of pixels of the pilot's per-sample figures.
struct BlockPilot {
  double variance = 0.0;  // sum over pixels of the sample variance of luminance
  std::array<double, kAllocationCandidates> moment{};
  double extensions = 0.0, shadowRays = 0.0;
  uint32_t samples = 0;  // per pixel, the same for every pixel of the block
  bool deltaLights = false;
};

// The q of least estimated variance x cost; q = 1 unless another is clearly better.
float chooseLightSampleProbability(const BlockPilot& b);

std::optional<MisAllocation> parseMisAllocation(const std::string& name);  // "even" | "adaptive"
const char* misAllocationName(MisAllocation a);

}  // namespace tessera
