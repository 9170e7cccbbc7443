// Embree's kernel choice (embree_device.h): pinned to AVX2 by default, so
// that machines of different generations trace the same bits; configurable
// with TESSERA_EMBREE_ISA; names Tessera does not know, or sets the CPU
// lacks, are refused rather than left to Embree's silent fallback to SSE2;
// and the choice is what the scene's rays are really traced with.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "render/embree_device.h"
#include "render/errors.h"
#include "render/render.h"
#include "lit_room.h"

namespace tessera {
namespace {

// Sets TESSERA_EMBREE_ISA (or unsets it) for one scope.
class ScopedIsa {
 public:
  explicit ScopedIsa(const char* value) {
    if (const char* old = std::getenv("TESSERA_EMBREE_ISA")) previous_ = old;
    if (value) setenv("TESSERA_EMBREE_ISA", value, 1);
    else unsetenv("TESSERA_EMBREE_ISA");
  }
  ~ScopedIsa() {
    if (previous_) setenv("TESSERA_EMBREE_ISA", previous_->c_str(), 1);
    else unsetenv("TESSERA_EMBREE_ISA");
  }

 private:
  std::optional<std::string> previous_;
};

// What Embree's AVX2 kernels need (x86-64-v3: AVX2, FMA, BMI1/2, LZCNT, F16C).
bool cpuHasAvx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v3");
}

TEST(EmbreeKernels, AreAvx2ByDefaultWhereTheCpuHasIt) {
  if (!cpuHasAvx2()) GTEST_SKIP() << "this CPU has no AVX2: the default is Embree's own choice";
  const ScopedIsa unset(nullptr);
  const EmbreeKernels k = embreeKernels();
  EXPECT_EQ(k.isa, "avx2");
  EXPECT_NE(k.config.find("isa=avx2"), std::string::npos) << k.config;
}

TEST(EmbreeKernels, NativeLeavesTheChoiceToEmbree) {
  const ScopedIsa native("native");
  const EmbreeKernels k = embreeKernels();
  EXPECT_EQ(k.isa, "native");
  EXPECT_EQ(k.config.find("isa="), std::string::npos) << k.config;
}

TEST(EmbreeKernels, UnknownNamesAreRefusedWithTheName) {
  for (const char* bad : {"bogus", "AVX2", "avx512skx", " avx2"}) {
    const ScopedIsa isa(bad);
    try {
      embreeKernels();
      ADD_FAILURE() << "accepted TESSERA_EMBREE_ISA='" << bad << "'";
    } catch (const ConfigurationError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("TESSERA_EMBREE_ISA=") + bad), std::string::npos) << e.what();
    }
  }
}

TEST(EmbreeKernels, ASetTheCpuLacksIsRefused) {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("x86-64-v4")) GTEST_SKIP() << "this CPU has AVX-512: every named set is available";
  const ScopedIsa isa("avx512");
  EXPECT_THROW(embreeKernels(), ConfigurationError);
}

// A small lit room, rendered to one tile's sums.
std::vector<double> renderSums() {
  const auto scene = litRoom();  // the Embree device is made here, with the kernels in force
  RenderSettings s;
  s.width = s.height = 24;
  return renderTile(*scene, cameraFor(*scene, s), s, TileRect{0, 0, 24, 24}, SampleRange{0, 4}).sum;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(EmbreeKernels, TheChosenKernelsAreTheOnesThatTrace) {
  if (!cpuHasAvx2()) GTEST_SKIP() << "this CPU has no AVX2";
  std::vector<double> byDefault, avx2, sse2;
  {
    const ScopedIsa unset(nullptr);
    byDefault = renderSums();
  }
  {
    const ScopedIsa isa("avx2");
    avx2 = renderSums();
  }
  {
    const ScopedIsa isa("sse2");
    sse2 = renderSums();
  }
  EXPECT_TRUE(sameBits(byDefault, avx2)) << "the default is not AVX2";
  // SSE2's kernels round differently from AVX2's on nearly every hit, so if
  // the setting reached Embree the sums differ somewhere.
  EXPECT_FALSE(sameBits(avx2, sse2)) << "TESSERA_EMBREE_ISA=sse2 changed nothing: it did not reach Embree";
}

}  // namespace
}  // namespace tessera
