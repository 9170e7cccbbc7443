#include "embree_device.h"

#include <cstdlib>

#include "errors.h"

namespace tessera {

namespace {

// Embree silently falls back to SSE2 for a name it does not know and for a
// set the CPU lacks, so both are checked here.
bool cpuHas(const std::string& isa) {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  const bool avx = __builtin_cpu_supports("avx");
  const bool avx2 = avx && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                    __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
  if (isa == "sse2") return __builtin_cpu_supports("sse2");
  if (isa == "sse4.2") return __builtin_cpu_supports("sse4.2");
  if (isa == "avx") return avx;
  if (isa == "avx2") return avx2;
  if (isa == "avx512")
    return avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vl");
#endif
  (void)isa;
  return false;
}

}  // namespace

EmbreeKernels embreeKernels() {
  const char* env = std::getenv("TESSERA_EMBREE_ISA");
  const std::string requested = env ? env : "";
  if (requested.empty()) {
    if (cpuHas("avx2")) return {"avx2", "verbose=0,isa=avx2"};
    return {"native", "verbose=0"};
  }
  if (requested == "native") return {"native", "verbose=0"};
  if (requested != "avx512" && requested != "avx2" && requested != "avx" && requested != "sse4.2" &&
      requested != "sse2")
    throw InstallationError("TESSERA_EMBREE_ISA=" + requested +
                            ": unknown; expected native, avx512, avx2, avx, sse4.2 or sse2");
  if (!cpuHas(requested))
    throw InstallationError("TESSERA_EMBREE_ISA=" + requested + ": this CPU does not have " + requested);
  return {requested, "verbose=0,isa=" + requested};
}

}  // namespace tessera
