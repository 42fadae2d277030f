#include "solver/cpu_dispatch.h"

namespace viab {

const char* DispatchedIsa() {
#if defined(VIAB_CPU_DISPATCH)
  // The order of the resolver GCC writes for target_clones("avx512f", "avx2", "default").
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return "avx512f";
  if (__builtin_cpu_supports("avx2")) return "avx2";
  return "baseline";
#else
  return "static";
#endif
}

}  // namespace viab
