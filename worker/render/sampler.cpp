#include "sampler.h"

#include <algorithm>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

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

// Second Sobol dimension, bit-reversed (the Owen scramble below works on
// reversed bits anyway). Its generator matrix, v_k = v_{k-1} ^ (v_{k-1} >> 1),
// is the Pascal matrix mod 2: the five-fold Kronecker power of [[1,0],[1,1]]
// (Lucas' theorem), so applying it to the index takes one shift-and-xor per
// level of bits, with no tables to gather from. (Checked against the direction
// numbers for all 2^32 indices when it replaced a table lookup.) The first
// dimension is the van der Corput sequence, reverseBits(index).
uint32_t reversedSobolDimension1(uint32_t index) {
  uint32_t x = index;
  x ^= (x >> 1) & 0x55555555u;
  x ^= (x >> 2) & 0x33333333u;
  x ^= (x >> 4) & 0x0f0f0f0fu;
  x ^= (x >> 8) & 0x00ff00ffu;
  x ^= (x >> 16) & 0x0000ffffu;
  return x;
}

// pairAt's scrambled Sobol pairs for `lanes` independent inputs.
void scrambledSobolPairsScalar(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX,
                               const uint32_t* seedY, int lanes, uint32_t* x, uint32_t* y) {
  for (int l = 0; l < lanes; ++l) {
    const uint32_t shuffled = reverseBits(laineKarrasPermutation(reversedIndex[l], shuffleSeed[l]));
    x[l] = reverseBits(laineKarrasPermutation(shuffled, seedX[l]));
    y[l] = reverseBits(laineKarrasPermutation(reversedSobolDimension1(shuffled), seedY[l]));
  }
}

#if defined(__x86_64__)
// Helpers inlined into the AVX2 function below only: no ABI crosses them.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// The same, eight lanes at a time in AVX2 registers. Integer arithmetic only,
// so each lane is the scalar code's bits. Lanes are read and written up to a
// multiple of eight.
__attribute__((target("avx2"), always_inline)) inline __m256i laineKarrasPermutation8(__m256i x, __m256i seed) {
  x = _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(0x3d20adea)));
  x = _mm256_add_epi32(x, seed);
  x = _mm256_mullo_epi32(x, _mm256_or_si256(_mm256_srli_epi32(seed, 16), _mm256_set1_epi32(1)));
  x = _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(0x05526c56)));
  return _mm256_xor_si256(x, _mm256_mullo_epi32(x, _mm256_set1_epi32(0x53a22864)));
}

__attribute__((target("avx2"), always_inline)) inline __m256i reverseBits8(__m256i x) {
  // Reverse the bits of each byte through nibble tables, then the bytes of each lane.
  const __m256i reversedNibble = _mm256_setr_epi8(0, 8, 4, 12, 2, 10, 6, 14, 1, 9, 5, 13, 3, 11, 7, 15,  //
                                                  0, 8, 4, 12, 2, 10, 6, 14, 1, 9, 5, 13, 3, 11, 7, 15);
  const __m256i reversedNibbleHigh = _mm256_slli_epi16(reversedNibble, 4);  // no carry: entries < 16
  const __m256i lowNibbles = _mm256_set1_epi8(0x0f);
  const __m256i lo = _mm256_and_si256(x, lowNibbles);
  const __m256i hi = _mm256_and_si256(_mm256_srli_epi16(x, 4), lowNibbles);
  const __m256i bytes = _mm256_or_si256(_mm256_shuffle_epi8(reversedNibbleHigh, lo), _mm256_shuffle_epi8(reversedNibble, hi));
  const __m256i byteOrder = _mm256_setr_epi8(3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12,  //
                                             3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12);
  return _mm256_shuffle_epi8(bytes, byteOrder);
}

__attribute__((target("avx2"), always_inline)) inline __m256i reversedSobolDimension1_8(__m256i x) {
  x = _mm256_xor_si256(x, _mm256_and_si256(_mm256_srli_epi32(x, 1), _mm256_set1_epi32(0x55555555)));
  x = _mm256_xor_si256(x, _mm256_and_si256(_mm256_srli_epi32(x, 2), _mm256_set1_epi32(0x33333333)));
  x = _mm256_xor_si256(x, _mm256_and_si256(_mm256_srli_epi32(x, 4), _mm256_set1_epi32(0x0f0f0f0f)));
  x = _mm256_xor_si256(x, _mm256_and_si256(_mm256_srli_epi32(x, 8), _mm256_set1_epi32(0x00ff00ff)));
  return _mm256_xor_si256(x, _mm256_and_si256(_mm256_srli_epi32(x, 16), _mm256_set1_epi32(0x0000ffff)));
}

__attribute__((target("avx2"))) void scrambledSobolPairsAvx2(const uint32_t* reversedIndex, const uint32_t* shuffleSeed,
                                                             const uint32_t* seedX, const uint32_t* seedY, int lanes,
                                                             uint32_t* x, uint32_t* y) {
  for (int l = 0; l < lanes; l += 8) {
    const __m256i shuffled = reverseBits8(laineKarrasPermutation8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(reversedIndex + l)), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(shuffleSeed + l))));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x + l), reverseBits8(laineKarrasPermutation8(shuffled, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(seedX + l)))));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(y + l),
                        reverseBits8(laineKarrasPermutation8(reversedSobolDimension1_8(shuffled), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(seedY + l)))));
  }
}
#pragma GCC diagnostic pop
#endif

// Lanes are read and written up to a multiple of eight.
void scrambledSobolPairs(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX,
                         const uint32_t* seedY, int lanes, uint32_t* x, uint32_t* y) {
#if defined(__x86_64__)
  static const bool hasAvx2 = __builtin_cpu_supports("avx2");
  if (hasAvx2) return scrambledSobolPairsAvx2(reversedIndex, shuffleSeed, seedX, seedY, lanes, x, y);
#endif
  scrambledSobolPairsScalar(reversedIndex, shuffleSeed, seedX, seedY, lanes, x, y);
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
  const uint32_t pairIndex = dimension_ / 2;
  dimension_ += 2;
  const uint32_t k = pairIndex - aheadFirst_;
  return k < aheadCount_ ? ahead_[k] : pairAt(pairIndex);
}

void Sampler::computeAhead(Sampler* const* samplers, int count, uint32_t pairs) {
  constexpr int kMaxLanes = 64;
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
    for (int l = lanes; l % 8 != 0; ++l) reversedIndex[l] = shuffle[l] = seedX[l] = seedY[l] = 0;
    uint32_t x[kMaxLanes], y[kMaxLanes];
    scrambledSobolPairs(reversedIndex, shuffle, seedX, seedY, lanes, x, y);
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
