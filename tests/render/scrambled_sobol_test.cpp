// The sampler's scrambles run in AVX2 registers where the CPU has them and in
// scalar code elsewhere: both must give every lane the same bits, whatever
// the number of lanes, and neither read nor write past the last one.
#include <gtest/gtest.h>

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "render/sampler.h"
#include "render/scrambled_sobol.h"

using namespace tessera;

namespace {

// An array of `count` values that ends where an unreadable page begins: a
// read past its end faults instead of going unnoticed.
class GuardedArray {
 public:
  explicit GuardedArray(size_t count) : count_(count) {
    page_ = size_t(sysconf(_SC_PAGESIZE));
    bytes_ = ((count * sizeof(uint32_t) + page_ - 1) / page_ + 1) * page_;
    base_ = static_cast<char*>(mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    if (base_ == MAP_FAILED) throw std::runtime_error("mmap failed");
    if (mprotect(base_ + bytes_ - page_, page_, PROT_NONE) != 0) throw std::runtime_error("mprotect failed");
  }
  ~GuardedArray() { munmap(base_, bytes_); }
  GuardedArray(const GuardedArray&) = delete;
  GuardedArray& operator=(const GuardedArray&) = delete;
  uint32_t* data() { return reinterpret_cast<uint32_t*>(base_ + bytes_ - page_) - count_; }
  uint32_t& operator[](size_t i) { return data()[i]; }

 private:
  size_t count_, page_ = 0, bytes_ = 0;
  char* base_ = nullptr;
};

struct Inputs {
  GuardedArray reversedIndex, shuffle, seedX, seedY;
  Inputs(int lanes, uint64_t seed)
      : reversedIndex(size_t(lanes)), shuffle(size_t(lanes)), seedX(size_t(lanes)), seedY(size_t(lanes)) {
    for (int l = 0; l < lanes; ++l) {
      const uint64_t a = mix64(seed + 2 * uint64_t(l)), b = mix64(seed + 2 * uint64_t(l) + 1);
      reversedIndex[size_t(l)] = scrambled_sobol::reverseBits(uint32_t(a));
      shuffle[size_t(l)] = uint32_t(a >> 32);
      seedX[size_t(l)] = uint32_t(b);
      seedY[size_t(l)] = uint32_t(b >> 32);
    }
  }
};

constexpr uint32_t kUntouched = 0xdeadbeefu;

}  // namespace

TEST(ScrambledSobol, VectorLanesAreTheScalarBits) {
  std::vector<uint32_t> x0(80), y0(80);
  bool vectorsRan = false;
  for (int lanes = 0; lanes <= 70; ++lanes) {
    Inputs in(lanes, 1000 + uint64_t(lanes));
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
