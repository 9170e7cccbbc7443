#include "sampler.h"

namespace tessera {

namespace {

uint32_t reverseBits(uint32_t x) {
  x = __builtin_bswap32(x);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  return ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
}

// A hash in which each bit depends only on the bits below it: applied to
// bit-reversed values it is a nested uniform (Owen) scramble, because every
// output bit is flipped by a function of the more significant input bits.
uint32_t laineKarrasPermutation(uint32_t x, uint32_t seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return x;
}

// Second Sobol dimension: direction numbers v_k = v_{k-1} ^ (v_{k-1} >> 1)
// (the Pascal matrix mod 2); the first dimension is the van der Corput
// sequence, reverseBits(index). The generator matrix is applied a byte at a
// time from tables, and stored bit-reversed because the Owen scramble below
// works on reversed bits anyway (reversal is linear over XOR).
struct SobolSecondDimensionTables {
  uint32_t reversed[4][256];
  SobolSecondDimensionTables() {
    uint32_t v[32];
    v[0] = 1u << 31;
    for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
    for (int byte = 0; byte < 4; ++byte)
      for (uint32_t b = 0; b < 256; ++b) {
        uint32_t x = 0;
        for (int bit = 0; bit < 8; ++bit)
          if (b & (1u << bit)) x ^= v[8 * byte + bit];
        reversed[byte][b] = reverseBits(x);
      }
  }
};
const SobolSecondDimensionTables kSobol1;

uint32_t reversedSobolDimension1(uint32_t index) {
  return kSobol1.reversed[0][index & 0xffu] ^ kSobol1.reversed[1][(index >> 8) & 0xffu] ^
         kSobol1.reversed[2][(index >> 16) & 0xffu] ^ kSobol1.reversed[3][index >> 24];
}

}  // namespace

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
    : pixel_(pixel), sampleIndex_(sampleIndex), reversedSampleIndex_(reverseBits(sampleIndex)) {}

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
  // Shuffle the sample index per (pixel, pair) so pairs are decorrelated,
  //   i' = NUS(i) = reverseBits(LK(reverseBits(i))),
  // then Owen-scramble (NUS) each coordinate with its own seed:
  //   x = NUS(reverseBits(i')) = reverseBits(LK(i')),
  //   y = NUS(sobol1(i'))      = reverseBits(LK(reversed sobol1(i'))).
  const PixelSampler::PairSeeds& seeds = pixel_.pairs_[pairIndex];
  const uint32_t shuffled = reverseBits(laineKarrasPermutation(reversedSampleIndex_, seeds.shuffle));
  const uint32_t x = reverseBits(laineKarrasPermutation(shuffled, seeds.scrambleX));
  const uint32_t y = reverseBits(laineKarrasPermutation(reversedSobolDimension1(shuffled), seeds.scrambleY));
  return vec2(toUnitFloat(x), toUnitFloat(y));
}

float Sampler::get1D() {
  const uint32_t d = dimension_++;
  const vec2 pair = pairAt(d / 2);
  return (d & 1u) ? pair.y : pair.x;
}

vec2 Sampler::get2D() {
  if (dimension_ & 1u) ++dimension_;  // keep pairs aligned so they stay stratified
  const vec2 pair = pairAt(dimension_ / 2);
  dimension_ += 2;
  return pair;
}

float Sampler::value(SamplerKind kind, uint64_t seed, uint32_t pixelIndex, uint32_t sampleIndex,
                     uint32_t dimension) {
  const PixelSampler pixel(kind, seed, pixelIndex);
  const Sampler s(pixel, sampleIndex);
  const vec2 pair = s.pairAt(dimension / 2);
  return (dimension & 1u) ? pair.y : pair.x;
}

}  // namespace tessera
