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

class Sampler {
 public:
  Sampler(SamplerKind kind, uint64_t seed, uint32_t pixelIndex, uint32_t sampleIndex)
      : kind_(kind), key_(pixelKey(seed, pixelIndex)), sampleIndex_(sampleIndex) {}

  // Next dimension, in [0, 1).
  float get1D();
  // Next two dimensions as one stratified pair.
  vec2 get2D();

  uint32_t dimension() const { return dimension_; }

  // The pure function behind the sampler, for tests.
  static float value(SamplerKind kind, uint64_t seed, uint32_t pixelIndex, uint32_t sampleIndex,
                     uint32_t dimension);

 private:
  static uint64_t pixelKey(uint64_t seed, uint32_t pixelIndex);
  vec2 pairAt(uint32_t pairIndex) const;

  SamplerKind kind_;
  uint64_t key_;
  uint32_t sampleIndex_;
  uint32_t dimension_ = 0;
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
