#pragma once
// Deterministic sample values: every number a path uses is a pure function of
// (seed, pixel, sample index, dimension), so an image is bit-identical however
// its tiles and passes are scheduled, threaded or distributed.
//
// Two generators share one interface:
//  - Independent: a counter-based hash; samples are i.i.d. U[0,1). The
//    statistical tests use it, because their tolerances assume independence.
//  - Sobol (default): Owen-scrambled 2D Sobol points, one independently
//    shuffled and scrambled pair per pair of dimensions (Burley 2020, "Practical
//    hash-based Owen scrambling"). Each pair is a (0,2)-sequence in every prefix
//    of power-of-two length, which lowers the error of the low dimensions
//    (pixel jitter, first-bounce light and BRDF samples) below i.i.d. sampling
//    while staying unbiased.
#include <cstdint>
#include "math.h"

namespace tessera {

enum class SamplerKind { Sobol, Independent };

// Pairs of dimensions drawn from scrambled Sobol points: the camera pair and
// three vertices x 3 pairs (the integrator's light point, light and lobe
// choice, direction). Deeper pairs use the cheaper independent hash.
constexpr uint32_t kSobolPairs = 10;

// What all samples of one pixel share: the pixel's hash key and the shuffle and
// scramble seeds of its Sobol pairs. Hashed once per pixel rather than once per
// pair per sample: a render loops over many samples of each pixel.
class PixelSampler {
 public:
  PixelSampler(SamplerKind kind, uint64_t seed, uint32_t pixelIndex);

 private:
  friend class Sampler;
  struct PairSeeds {
    uint32_t shuffle, scrambleX, scrambleY;
  };

  SamplerKind kind_;
  uint64_t key_;
  PairSeeds pairs_[kSobolPairs]{};  // unused (zero) for the Independent kind
};

// The sample values of one sample of a pixel, dimension after dimension. Holds
// a reference: the PixelSampler must outlive it.
class Sampler {
 public:
  Sampler(const PixelSampler& pixel, uint32_t sampleIndex);
  Sampler(PixelSampler&&, uint32_t) = delete;  // it would dangle

  // Next dimension, in [0, 1).
  float get1D();
  // Next two dimensions as one stratified pair.
  vec2 get2D();

  uint32_t dimension() const { return dimension_; }

  // Works out the next `pairs` (at most kAheadPairs) pairs of each sampler
  // ahead of their draws, all at once: the same values get2D would compute,
  // but eight samples' scrambles run side by side in vector registers where
  // the CPU has AVX2 (elsewhere it does nothing). A wave calls this for the
  // paths about to take a vertex.
  static constexpr uint32_t kAheadPairs = 3;
  static void computeAhead(Sampler* const* samplers, int count, uint32_t pairs);

  // The pure function behind the sampler, for tests.
  static float value(SamplerKind kind, uint64_t seed, uint32_t pixelIndex, uint32_t sampleIndex,
                     uint32_t dimension);

 private:
  vec2 pairAt(uint32_t pairIndex) const;

  const PixelSampler& pixel_;
  uint32_t sampleIndex_;
  uint32_t reversedSampleIndex_;  // the first step of every pair's shuffle
  uint32_t dimension_ = 0;
  // Pairs [aheadFirst_, aheadFirst_ + aheadCount_) computed by computeAhead.
  uint32_t aheadFirst_ = 0, aheadCount_ = 0;
  vec2 ahead_[kAheadPairs];
};

// splitmix64 finaliser: a bijection with full avalanche.
inline uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}

// 24 high bits -> exactly representable floats in [0, 1).
inline float toUnitFloat(uint32_t bits) { return float(bits >> 8) * (1.0f / 16777216.0f); }

}  // namespace tessera
