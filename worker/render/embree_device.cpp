#include "embree_device.h"

#include <cstdlib>
#include <optional>

#include "errors.h"

namespace tessera {

namespace {

// Embree falls back to SSE2 without a word for a name it does not know, and
// refuses a set the CPU lacks only when the device is made: both are checked
// here. Returns nothing for a name Embree does not know, else whether the CPU
// has the features Embree 3.13 requires for that set.
std::optional<bool> cpuHas(const std::string& isa) {
  if (isa != "avx512" && isa != "avx2" && isa != "avx" && isa != "sse4.2" && isa != "sse2") return std::nullopt;
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  const bool sse42 = __builtin_cpu_supports("sse4.2") && __builtin_cpu_supports("popcnt");
  if (isa == "sse2") return __builtin_cpu_supports("sse2") != 0;
  if (isa == "sse4.2") return sse42;
  if (isa == "avx") return sse42 && __builtin_cpu_supports("avx");
  // x86-64-v3: AVX2, FMA, BMI1/2, LZCNT, F16C, MOVBE; v4 adds AVX-512 F, BW, CD, DQ, VL.
#if defined(__clang__) && __clang_major__ < 16
  // Clang before 16 knows no level names here (nor LZCNT, F16C, MOVBE, which
  // every CPU with AVX2, FMA and BMI2 has): the fuzz build's compiler.
  const bool v3 = sse42 && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                  __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
  if (isa == "avx2") return v3;
  return v3 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
#else
  if (isa == "avx2") return __builtin_cpu_supports("x86-64-v3") != 0;
  return __builtin_cpu_supports("x86-64-v4") != 0;
#endif
#else
  return false;
#endif
}

}  // namespace

EmbreeKernels embreeKernels() {
  const char* env = std::getenv("TESSERA_EMBREE_ISA");
  const std::string requested = env ? env : "";
  if (requested.empty()) {
    if (*cpuHas("avx2")) return {"avx2", "verbose=0,isa=avx2"};
    return {"native", "verbose=0"};
  }
  if (requested == "native") return {"native", "verbose=0"};
  const std::optional<bool> has = cpuHas(requested);
  if (!has)
    throw ConfigurationError("TESSERA_EMBREE_ISA=" + requested +
                             ": unknown; expected native, avx512, avx2, avx, sse4.2 or sse2");
  if (!*has) throw ConfigurationError("TESSERA_EMBREE_ISA=" + requested + ": this CPU does not have " + requested);
  return {requested, "verbose=0,isa=" + requested};
}

}  // namespace tessera
