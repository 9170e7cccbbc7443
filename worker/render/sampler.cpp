#include "sampler.h"

namespace tessera {

uint64_t mix64(uint64_t x) {
  // splitmix64 finaliser: a bijection with full avalanche.
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}

float toUnitFloat(uint32_t bits) {
  // 24 high bits -> exactly representable floats in [0, 1).
  return float(bits >> 8) * (1.0f / 16777216.0f);
}

namespace {

uint32_t reverseBits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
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

uint32_t nestedUniformScramble(uint32_t x, uint32_t seed) {
  return reverseBits(laineKarrasPermutation(reverseBits(x), seed));
}

// Second Sobol dimension: direction numbers v_k = v_{k-1} ^ (v_{k-1} >> 1)
// (the Pascal matrix mod 2). The first dimension is the van der Corput
// sequence, i.e. reverseBits(index).
struct SobolSecondDimension {
  uint32_t v[32];
  SobolSecondDimension() {
    v[0] = 1u << 31;
    for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
  }
};
const SobolSecondDimension kSobol1;

uint32_t sobolDimension1(uint32_t index) {
  uint32_t result = 0;
  for (int k = 0; index; ++k, index >>= 1)
    if (index & 1u) result ^= kSobol1.v[k];
  return result;
}

uint32_t hash32(uint64_t key, uint32_t salt) { return uint32_t(mix64(key ^ mix64(salt + 0x9e3779b97f4a7c15ull)) >> 32); }

}  // namespace

uint64_t Sampler::pixelKey(uint64_t seed, uint32_t pixelIndex) {
  return mix64(mix64(seed) ^ (uint64_t(pixelIndex) * 0xd6e8feb86659fd93ull + 0x2545f4914f6cdd1dull));
}

vec2 Sampler::pairAt(uint32_t pairIndex) const {
  if (kind_ == SamplerKind::Independent) {
    const uint64_t h = mix64(key_ ^ mix64((uint64_t(sampleIndex_) << 32) | pairIndex));
    return vec2(toUnitFloat(uint32_t(h)), toUnitFloat(uint32_t(h >> 32)));
  }
  // Shuffle the sample index per (pixel, pair) so pairs are decorrelated, then
  // Owen-scramble each coordinate with its own seed.
  const uint32_t shuffled = nestedUniformScramble(sampleIndex_, hash32(key_, 4 * pairIndex + 0));
  const uint32_t x = nestedUniformScramble(reverseBits(shuffled), hash32(key_, 4 * pairIndex + 1));
  const uint32_t y = nestedUniformScramble(sobolDimension1(shuffled), hash32(key_, 4 * pairIndex + 2));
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
  Sampler s(kind, seed, pixelIndex, sampleIndex);
  const vec2 pair = s.pairAt(dimension / 2);
  return (dimension & 1u) ? pair.y : pair.x;
}

}  // namespace tessera
