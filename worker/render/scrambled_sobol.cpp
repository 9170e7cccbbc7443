#include "scrambled_sobol.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace tessera::scrambled_sobol {

uint32_t reverseBits(uint32_t x) {
  x = __builtin_bswap32(x);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  return ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
}

namespace {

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

#if defined(__x86_64__)
// Helpers inlined into the AVX2 function below only: no ABI crosses them.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// pair()'s arithmetic on eight lanes.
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

__attribute__((target("avx2"), always_inline)) inline __m256i load8(const uint32_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// Eight lanes from [0, 8) of each array.
__attribute__((target("avx2"))) void eightPairs(const uint32_t* reversedIndex, const uint32_t* shuffleSeed,
                                                const uint32_t* seedX, const uint32_t* seedY, uint32_t* x,
                                                uint32_t* y) {
  const __m256i shuffled = reverseBits8(laineKarrasPermutation8(load8(reversedIndex), load8(shuffleSeed)));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(x), reverseBits8(laineKarrasPermutation8(shuffled, load8(seedX))));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(y),
                      reverseBits8(laineKarrasPermutation8(reversedSobolDimension1_8(shuffled), load8(seedY))));
}
#pragma GCC diagnostic pop
#endif

}  // namespace

void pair(uint32_t reversedIndex, uint32_t shuffleSeed, uint32_t seedX, uint32_t seedY, uint32_t& x, uint32_t& y) {
  // Shuffle the sample index per (pixel, pair) so pairs are decorrelated,
  //   i' = NUS(i) = reverseBits(LK(reverseBits(i))),
  // then Owen-scramble (NUS) each coordinate with its own seed:
  //   x = NUS(reverseBits(i')) = reverseBits(LK(i')),
  //   y = NUS(sobol1(i'))      = reverseBits(LK(reversed sobol1(i'))).
  const uint32_t shuffled = reverseBits(laineKarrasPermutation(reversedIndex, shuffleSeed));
  x = reverseBits(laineKarrasPermutation(shuffled, seedX));
  y = reverseBits(laineKarrasPermutation(reversedSobolDimension1(shuffled), seedY));
}

void pairsOneByOne(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX,
                   const uint32_t* seedY, int lanes, uint32_t* x, uint32_t* y) {
  for (int l = 0; l < lanes; ++l) pair(reversedIndex[l], shuffleSeed[l], seedX[l], seedY[l], x[l], y[l]);
}

bool pairsRunInVectors() {
#if defined(__x86_64__)
  static const bool hasAvx2 = __builtin_cpu_supports("avx2");
  return hasAvx2;
#else
  return false;
#endif
}

bool pairsInVectors(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX,
                    const uint32_t* seedY, int lanes, uint32_t* x, uint32_t* y) {
#if defined(__x86_64__)
  if (!pairsRunInVectors()) return false;
  int l = 0;
  for (; l + 8 <= lanes; l += 8)
    eightPairs(reversedIndex + l, shuffleSeed + l, seedX + l, seedY + l, x + l, y + l);
  if (l < lanes) {
    // The last few lanes, padded to eight.
    uint32_t in[4][8] = {}, out[2][8];
    for (int k = 0; k < lanes - l; ++k) {
      in[0][k] = reversedIndex[l + k];
      in[1][k] = shuffleSeed[l + k];
      in[2][k] = seedX[l + k];
      in[3][k] = seedY[l + k];
    }
    eightPairs(in[0], in[1], in[2], in[3], out[0], out[1]);
    for (int k = 0; k < lanes - l; ++k) {
      x[l + k] = out[0][k];
      y[l + k] = out[1][k];
    }
  }
  return true;
#else
  (void)reversedIndex, (void)shuffleSeed, (void)seedX, (void)seedY, (void)lanes, (void)x, (void)y;
  return false;
#endif
}

void pairs(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX, const uint32_t* seedY,
           int lanes, uint32_t* x, uint32_t* y) {
  if (!pairsInVectors(reversedIndex, shuffleSeed, seedX, seedY, lanes, x, y))
    pairsOneByOne(reversedIndex, shuffleSeed, seedX, seedY, lanes, x, y);
}

}  // namespace tessera::scrambled_sobol
