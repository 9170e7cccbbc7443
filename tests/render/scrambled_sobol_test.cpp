// The sampler's scrambles run in AVX2 registers where the CPU has them and in
// scalar code elsewhere: both must give every lane the same bits, whatever
// the number of lanes, and write nothing past the last one.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <vector>

#include "render/sampler.h"
#include "render/scrambled_sobol.h"

using namespace tessera;

namespace {

struct Inputs {
  std::vector<uint32_t> reversedIndex, shuffle, seedX, seedY;
  explicit Inputs(int lanes, uint64_t seed) {
    for (int l = 0; l < lanes; ++l) {
      const uint64_t a = mix64(seed + 2 * uint64_t(l)), b = mix64(seed + 2 * uint64_t(l) + 1);
      reversedIndex.push_back(scrambled_sobol::reverseBits(uint32_t(a)));
      shuffle.push_back(uint32_t(a >> 32));
      seedX.push_back(uint32_t(b));
      seedY.push_back(uint32_t(b >> 32));
    }
  }
};

constexpr uint32_t kUntouched = 0xdeadbeefu;

}  // namespace

TEST(ScrambledSobol, VectorLanesAreTheScalarBits) {
  std::vector<uint32_t> x0(80), y0(80);
  bool vectorsRan = false;
  for (int lanes = 0; lanes <= 70; ++lanes) {
    const Inputs in(lanes, 1000 + uint64_t(lanes));
    scrambled_sobol::pairsOneByOne(in.reversedIndex.data(), in.shuffle.data(), in.seedX.data(), in.seedY.data(),
                                   lanes, x0.data(), y0.data());
    for (int l = 0; l < lanes; ++l) {
      uint32_t x, y;
      scrambled_sobol::pair(in.reversedIndex[size_t(l)], in.shuffle[size_t(l)], in.seedX[size_t(l)],
                            in.seedY[size_t(l)], x, y);
      ASSERT_EQ(x, x0[size_t(l)]);
      ASSERT_EQ(y, y0[size_t(l)]);
    }
    for (const bool dispatched : {false, true}) {
      std::vector<uint32_t> x(80, kUntouched), y(80, kUntouched);
      if (dispatched)
        scrambled_sobol::pairs(in.reversedIndex.data(), in.shuffle.data(), in.seedX.data(), in.seedY.data(), lanes,
                               x.data(), y.data());
      else if (!scrambled_sobol::pairsInVectors(in.reversedIndex.data(), in.shuffle.data(), in.seedX.data(),
                                                in.seedY.data(), lanes, x.data(), y.data()))
        continue;
      else
        vectorsRan = true;
      for (int l = 0; l < lanes; ++l) {
        ASSERT_EQ(x[size_t(l)], x0[size_t(l)]) << lanes << " lanes, lane " << l << (dispatched ? ", dispatched" : "");
        ASSERT_EQ(y[size_t(l)], y0[size_t(l)]) << lanes << " lanes, lane " << l << (dispatched ? ", dispatched" : "");
      }
      for (size_t l = size_t(lanes); l < x.size(); ++l) {
        ASSERT_EQ(x[l], kUntouched) << "written past " << lanes << " lanes";
        ASSERT_EQ(y[l], kUntouched) << "written past " << lanes << " lanes";
      }
    }
  }
  if (!vectorsRan)
    std::printf("NOTE: this CPU has no AVX2 (or the build is not for x86-64): only the scalar scrambles were run\n");
}
