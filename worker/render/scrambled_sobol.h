#pragma once
// The arithmetic behind the Sobol sampler (sampler.h): one 2D Sobol point,
// its index shuffled and both coordinates Owen-scrambled by hashing (Burley
// 2020), for one sample or for many at once. Pure integer functions of their
// inputs, so the vector code gives each lane the scalar code's bits.
#include <cstdint>

namespace tessera::scrambled_sobol {

uint32_t reverseBits(uint32_t x);

// The bits of one pair (x, y) for the sample whose bit-reversed index is
// given, under one pair's shuffle and scramble seeds.
void pair(uint32_t reversedIndex, uint32_t shuffleSeed, uint32_t seedX, uint32_t seedY, uint32_t& x, uint32_t& y);

// `lanes` independent pairs, eight at a time in AVX2 registers where the CPU
// has them.
void pairs(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX, const uint32_t* seedY,
           int lanes, uint32_t* x, uint32_t* y);

// Whether pairs() runs in vector registers on this CPU (otherwise working
// pairs out ahead buys nothing).
bool pairsRunInVectors();

// The two ways pairs() can go, for tests: one pair at a time, and in vector
// registers (false, and nothing written, where the CPU lacks AVX2 or the
// build is not for x86-64).
void pairsOneByOne(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX,
                   const uint32_t* seedY, int lanes, uint32_t* x, uint32_t* y);
bool pairsInVectors(const uint32_t* reversedIndex, const uint32_t* shuffleSeed, const uint32_t* seedX,
                    const uint32_t* seedY, int lanes, uint32_t* x, uint32_t* y);

}  // namespace tessera::scrambled_sobol
