#include "sampler.h"

#include <algorithm>

#include "scrambled_sobol.h"

namespace tessera {

PixelSampler::PixelSampler(SamplerKind kind, uint64_t seed, uint32_t pixelIndex)
    : kind_(kind), key_(mix64(mix64(seed) ^ (uint64_t(pixelIndex) * 0xd6e8feb86659fd93ull + 0x2545f4914f6cdd1dull))) {
  if (kind == SamplerKind::Independent) return;  // only the key is used
  for (uint32_t pair = 0; pair < kSobolPairs; ++pair) {
    const uint64_t h0 = mix64(key_ ^ (uint64_t(pair) * 0x9e3779b97f4a7c15ull));
    const uint64_t h1 = mix64(h0 ^ 0x6a09e667f3bcc909ull);
    pairs_[pair] = {uint32_t(h0), uint32_t(h0 >> 32), uint32_t(h1)};
  }
}

Sampler::Sampler(const PixelSampler& pixel, uint32_t sampleIndex)
    : pixel_(pixel), sampleIndex_(sampleIndex), reversedSampleIndex_(scrambled_sobol::reverseBits(sampleIndex)) {}

vec2 Sampler::pairAt(uint32_t pairIndex) const {
  // Past the first pairs (pixel jitter, the first vertices' light, lobe and
  // direction choices) stratification no longer pays for itself: deep bounces
  // use the cheaper independent hash.
  if (pixel_.kind_ == SamplerKind::Independent || pairIndex >= kSobolPairs) {
    // splitmix64: state key + i * gamma, with i = (pair, sample) as one 64-bit
    // counter whose low half is the sample, so consecutive samples are
    // consecutive states (a gamma with 32 low zero bits would correlate them).
    const uint64_t counter = (uint64_t(pairIndex) << 32) | sampleIndex_;
    const uint64_t h = mix64(pixel_.key_ + counter * 0x9e3779b97f4a7c15ull);
    return vec2(toUnitFloat(uint32_t(h)), toUnitFloat(uint32_t(h >> 32)));
  }
  const PixelSampler::PairSeeds& seeds = pixel_.pairs_[pairIndex];
  uint32_t x, y;
  scrambled_sobol::pair(reversedSampleIndex_, seeds.shuffle, seeds.scrambleX, seeds.scrambleY, x, y);
  return vec2(toUnitFloat(x), toUnitFloat(y));
}

float Sampler::get1D() {
  const uint32_t d = dimension_++;
  const vec2 pair = pairAt(d / 2);
  return (d & 1u) ? pair.y : pair.x;
}

vec2 Sampler::get2D() {
  if (dimension_ & 1u) ++dimension_;  // keep pairs aligned so they stay stratified
  const uint32_t pairIndex = dimension_ / 2;
  dimension_ += 2;
  const uint32_t k = pairIndex - aheadFirst_;
  return k < aheadCount_ ? ahead_[k] : pairAt(pairIndex);
}

void Sampler::computeAhead(Sampler* const* samplers, int count, uint32_t pairs) {
  // Without vector registers get2D computes each pair as fast on its own.
  if (!scrambled_sobol::pairsRunInVectors()) return;
  constexpr int kMaxLanes = 64;  // a packet's 8 samplers x 3 pairs fit in one batch
  uint32_t reversedIndex[kMaxLanes], shuffle[kMaxLanes], seedX[kMaxLanes], seedY[kMaxLanes];
  vec2* target[kMaxLanes];
  pairs = std::min(pairs, kAheadPairs);
  for (int first = 0; first < count;) {
    int lanes = 0;
    for (; first < count && lanes + int(pairs) <= kMaxLanes; ++first) {
      Sampler& s = *samplers[first];
      s.aheadFirst_ = (s.dimension_ + 1) / 2;
      s.aheadCount_ = pairs;
      for (uint32_t j = 0; j < pairs; ++j) {
        const uint32_t pairIndex = s.aheadFirst_ + j;
        if (s.pixel_.kind_ == SamplerKind::Independent || pairIndex >= kSobolPairs) {
          s.ahead_[j] = s.pairAt(pairIndex);
          continue;
        }
        const PixelSampler::PairSeeds& seeds = s.pixel_.pairs_[pairIndex];
        reversedIndex[lanes] = s.reversedSampleIndex_;
        shuffle[lanes] = seeds.shuffle;
        seedX[lanes] = seeds.scrambleX;
        seedY[lanes] = seeds.scrambleY;
        target[lanes++] = &s.ahead_[j];
      }
    }
    uint32_t x[kMaxLanes], y[kMaxLanes];
    scrambled_sobol::pairs(reversedIndex, shuffle, seedX, seedY, lanes, x, y);
    for (int l = 0; l < lanes; ++l) *target[l] = vec2(toUnitFloat(x[l]), toUnitFloat(y[l]));
  }
}

float Sampler::value(SamplerKind kind, uint64_t seed, uint32_t pixelIndex, uint32_t sampleIndex,
                     uint32_t dimension) {
  const PixelSampler pixel(kind, seed, pixelIndex);
  const Sampler s(pixel, sampleIndex);
  const vec2 pair = s.pairAt(dimension / 2);
  return (dimension & 1u) ? pair.y : pair.x;
}

}  // namespace tessera
