#pragma once
// Which of Embree's kernels trace Tessera's rays. Embree ships kernels for
// several instruction sets, and they round differently: the same ray can get
// a hit a few bits apart under AVX-512 and under AVX2 (about a quarter of
// hits on random triangles, nearly all of them between AVX2 and SSE). A farm
// of mixed CPUs keeps CONTRACT's bit-identical EXR only if every worker uses
// the same kernels, so Tessera pins them instead of letting each machine
// pick its widest. (Even then, CPUs of different vendors can differ: the
// kernels refine approximate reciprocals, whose tables are the vendor's.)
//   TESSERA_EMBREE_ISA unset: AVX2 where the CPU has it (most x86-64 CPUs
//     since 2013-2015), otherwise Embree's own choice;
//   TESSERA_EMBREE_ISA=avx512|avx2|avx|sse4.2|sse2: that set, which the CPU
//     must have (pick the widest one every machine of the farm has);
//   TESSERA_EMBREE_ISA=native: Embree's own choice, the fastest here, bits
//     shared only with machines of the same kind.
#include <string>

namespace tessera {

struct EmbreeKernels {
  std::string isa;     // what the render uses: "avx2", ..., or "native"
  std::string config;  // the rtcNewDevice configuration string
};

// Reads TESSERA_EMBREE_ISA; throws ConfigurationError (errors.h) for a name
// it does not know or an instruction set this CPU lacks.
EmbreeKernels embreeKernels();

}  // namespace tessera
